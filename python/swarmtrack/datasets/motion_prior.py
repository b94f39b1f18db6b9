"""The motion prior learned from training poses (paper section 3 and 4.3).

max_abs_diff: per-DOF maximum absolute inter-frame difference, the diagonal of P_0 ("the maximum
expected movement of each parameter over one time step") and the basis of the velocity clamp.
std: per-DOF standard deviation of the inter-frame difference.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmtrack.errors import FormatError
from swarmtrack.textfiles import write_atomically


@dataclass(frozen=True)
class MotionPrior:
    max_abs_diff: np.ndarray  # (31,)
    std: np.ndarray           # (31,)
    n_frames: int = 0         # how many training frames it was learned from

    def __post_init__(self):
        for name in ("max_abs_diff", "std"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (31,) or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ValueError(f"motion prior {name}: expected 31 finite non-negative numbers")
            object.__setattr__(self, name, v)

    @classmethod
    def from_poses(cls, poses, floor=1e-4) -> "MotionPrior":
        """Learn from training poses (T, 31), T >= 2; floor keeps every DOF searchable."""
        poses = np.asarray(poses, dtype=float)
        if poses.ndim != 2 or poses.shape[1] != 31 or len(poses) < 2:
            raise ValueError(f"training poses: expected shape (T >= 2, 31), got {poses.shape}")
        d = np.diff(poses, axis=0)
        return cls(np.maximum(np.abs(d).max(axis=0), floor), np.maximum(d.std(axis=0), floor), len(poses))

    @classmethod
    def from_std(cls, motion_std, max_over_std=3.0) -> "MotionPrior":
        """From per-frame standard deviations alone (PoseParameters.txt): max taken as 3 std."""
        s = np.asarray(motion_std, dtype=float)
        return cls(max_over_std * s, s, 0)

    def save(self, path) -> None:
        write_atomically(path, json.dumps({"max_abs_diff": self.max_abs_diff.tolist(), "std": self.std.tolist(),
                                           "n_frames": self.n_frames}, indent=1) + "\n")

    @classmethod
    def load(cls, path) -> "MotionPrior":
        try:
            d = json.loads(Path(path).read_text())
            return cls(np.array(d["max_abs_diff"]), np.array(d["std"]), int(d.get("n_frames", 0)))
        except FileNotFoundError:
            raise FormatError(path, "file not found") from None
        except (ValueError, KeyError, TypeError) as exc:
            raise FormatError(path, f"not a motion prior: {exc}") from None
