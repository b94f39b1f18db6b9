"""`load(path)`: open any supported data set layout as a Sequence."""
from __future__ import annotations

import importlib
from pathlib import Path

from swarmtrack.errors import FormatError

# Layout modules, tried in order; each has `detect(path) -> bool` and `load(path, **options) -> Sequence`.
LAYOUTS = ("swarmtrack.datasets.ours", "swarmtrack.datasets.brown", "swarmtrack.datasets.humaneva",
           "swarmtrack.datasets.pose2sim")


def _layout_modules():
    for name in LAYOUTS:
        try:
            yield importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise


def load(path, **options):
    """Load a sequence from a folder in any supported layout (ours, Brown/PARSEC, HumanEva, Pose2Sim)."""
    path = Path(path)
    if not path.exists():
        raise FormatError(path, "data set path does not exist")
    for module in _layout_modules():
        if module.detect(path):
            return module.load(path, **options)
    raise FormatError(path, "not a recognised data set layout (expected a swarmtrack sequence, "
                            "a Brown/PARSEC folder with CAM1.. and CALIB/, a HumanEva root, or a Pose2Sim "
                            "project with calibration/ and videos/)")
