"""Data sets: synthetic sequences, the Brown/PARSEC layout and HumanEva-I/II, all as `Sequence`."""
from swarmtrack.datasets.motion_prior import MotionPrior
from swarmtrack.datasets.sequence import GroundTruth, Sequence

__all__ = ["GroundTruth", "MotionPrior", "Sequence"]
from swarmtrack.datasets.load import load  # noqa: E402

__all__ += ["load"]
