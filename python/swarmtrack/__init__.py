"""swarmtrack: markerless 3D human motion capture from calibrated multi-camera video.

The C++ core (`swarmtrack._core`) does the numeric work; this package is a thin layer over it.
"""
from swarmtrack import datasets
from swarmtrack._core import FeatureExtractor, FeatureOptions, Likelihood, LikelihoodOptions, Observation
from swarmtrack.body import BodyModel
from swarmtrack.camera import Camera
from swarmtrack.errors import FormatError
from swarmtrack.trackers import (
    APF,
    APSOPF,
    PF,
    PSOPF,
    ApfOptions,
    ApsoOptions,
    Estimate,
    PfOptions,
    PsoOptions,
    Tracker,
    make_tracker,
)

try:  # one version source: pyproject.toml, through the installed package's metadata
    from importlib.metadata import PackageNotFoundError, version
    __version__ = version("swarmtrack")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"
__all__ = ["APF", "APSOPF", "ApfOptions", "ApsoOptions", "BodyModel", "Camera", "Estimate", "FeatureExtractor",
           "FeatureOptions", "FormatError", "Likelihood", "LikelihoodOptions", "Observation", "PF", "PSOPF",
           "PfOptions", "PsoOptions", "Tracker", "datasets", "make_tracker", "__version__"]
