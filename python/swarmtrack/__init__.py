"""swarmtrack: markerless 3D human motion capture from calibrated multi-camera video.

The C++ core (`swarmtrack._core`) does the numeric work; this package is a thin layer over it.
"""
from swarmtrack.body import BodyModel
from swarmtrack.camera import Camera
from swarmtrack.errors import FormatError

__version__ = "0.1.0"
__all__ = ["BodyModel", "Camera", "FormatError", "__version__"]
