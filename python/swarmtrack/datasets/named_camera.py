"""A calibrated camera as a calibration file names it, with the image size the file gives."""
from __future__ import annotations

from dataclasses import dataclass

from swarmtrack.camera import Camera


@dataclass
class NamedCamera:
    """A camera with its name (a Qualisys serial, a Pose2Sim table name) and its image size (width, height)."""
    name: str
    camera: Camera
    size: tuple
