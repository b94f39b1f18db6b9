"""Error measures (docs/data-formats.md#the-15-markers; the paper's Eq. 8-9; HumanEva's error.m), vectorised NumPy.

Two point sets are used:
- the 15 virtual markers (..., 15, 3) in the HumanEva order of `swarmtrack.body.MARKER_NAMES`;
- the 20 limb endpoints (..., 20, 3) of the official HumanEva `body_pose` (`ENDPOINT_NAMES`), from which
  the 15 markers follow: markers 1, 4, 7, 10, 13 (neck, elbows, knees) are *pairs* of two endpoints (e.g.
  upper arm distal and forearm proximal), the others are single endpoints.

Missing ground truth (NaN anywhere in a frame's truth points) gives NaN for that frame and a False entry in
the mask that the `score_*` functions return; such frames are never averaged in.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ENDPOINT_NAMES = (
    "torsoProximal", "torsoDistal",
    "upperLArmProximal", "upperLArmDistal", "lowerLArmProximal", "lowerLArmDistal",
    "upperRArmProximal", "upperRArmDistal", "lowerRArmProximal", "lowerRArmDistal",
    "upperLLegProximal", "upperLLegDistal", "lowerLLegProximal", "lowerLLegDistal",
    "upperRLegProximal", "upperRLegDistal", "lowerRLegProximal", "lowerRLegDistal",
    "headProximal", "headDistal",
)
_E = {name: i for i, name in enumerate(ENDPOINT_NAMES)}

# For each of the 15 markers, the endpoints it is made of (error.m): one, or a pair scored by the mean.
MARKER_ENDPOINTS = (
    ("torsoProximal", "headProximal"),              # 1 neck / thorax (pair)
    ("torsoDistal",),                                # 2 pelvis
    ("upperLArmProximal",),                          # 3 L shoulder
    ("upperLArmDistal", "lowerLArmProximal"),        # 4 L elbow (pair)
    ("lowerLArmDistal",),                            # 5 L wrist
    ("upperRArmProximal",),                          # 6 R shoulder
    ("upperRArmDistal", "lowerRArmProximal"),        # 7 R elbow (pair)
    ("lowerRArmDistal",),                            # 8 R wrist
    ("upperLLegProximal",),                          # 9 L hip
    ("upperLLegDistal", "lowerLLegProximal"),        # 10 L knee (pair)
    ("lowerLLegDistal",),                            # 11 L ankle
    ("upperRLegProximal",),                          # 12 R hip
    ("upperRLegDistal", "lowerRLegProximal"),        # 13 R knee (pair)
    ("lowerRLegDistal",),                            # 14 R ankle
    ("headDistal",),                                 # 15 head top
)
PAIR_MARKERS = tuple(i for i, m in enumerate(MARKER_ENDPOINTS) if len(m) == 2)   # 0-based: 0, 3, 6, 9, 12
PELVIS = 1                                   # marker index of the pelvis
PELVIS_ENDPOINT = _E["torsoDistal"]
# Endpoint indices per marker, both columns equal for single markers (the mean of a point with itself).
_PAIR_INDEX = np.array([[_E[m[0]], _E[m[-1]]] for m in MARKER_ENDPOINTS])

# Our body model's endpoints: (limb index in limb_frames, which length, sign) for proximal (z = 0) and distal.
# Arm cones extend along local -z (docs/design.md#shape-parameters), hence the sign.
_LIMB_OF_SEGMENT = {"torso": (0, 0, 1), "head": (9, 17, 1),
                    "upperLArm": (5, 10, -1), "lowerLArm": (6, 11, -1),
                    "upperRArm": (7, 14, -1), "lowerRArm": (8, 15, -1),
                    "upperLLeg": (1, 2, 1), "lowerLLeg": (2, 3, 1),
                    "upperRLeg": (3, 6, 1), "lowerRLeg": (4, 7, 1)}


def body_endpoints(body, poses) -> np.ndarray:
    """The 20 HumanEva endpoints of our body model, (n, 31) -> (n, 20, 3) mm (one pose (31,) -> (20, 3)).

    Proximal = the limb frame's origin, distal = its axis end (z = +-length), except the torso, whose
    official "proximal" end is its top and "distal" end the pelvis.
    """
    poses = np.asarray(poses, dtype=float)
    single = poses.ndim == 1
    frames = np.asarray(body.limb_frames(np.ascontiguousarray(np.atleast_2d(poses))))  # (n, 10, 4, 4)
    lengths = np.asarray(body.lengths)
    out = np.empty((len(frames), 20, 3))
    for seg, (limb, li, sign) in _LIMB_OF_SEGMENT.items():
        origin = frames[:, limb, :3, 3]
        end = origin + frames[:, limb, :3, 2] * (sign * lengths[li])
        near, far = (end, origin) if seg == "torso" else (origin, end)
        out[:, _E[seg + "Proximal"]] = near
        out[:, _E[seg + "Distal"]] = far
    return out[0] if single else out


def markers_from_endpoints(endpoints) -> np.ndarray:
    """(..., 20, 3) endpoints -> (..., 15, 3) markers (a pair marker is the midpoint of its two endpoints)."""
    e = np.asarray(endpoints, dtype=float)
    return 0.5 * (e[..., _PAIR_INDEX[:, 0], :] + e[..., _PAIR_INDEX[:, 1], :])


def _check(points, n, what):
    points = np.asarray(points, dtype=float)
    if points.ndim < 2 or points.shape[-2:] != (n, 3):
        raise ValueError(f"{what}: expected shape (..., {n}, 3), got {points.shape}")
    return points


def marker_distances(pred_markers, true_markers, relative=False) -> np.ndarray:
    """Per-marker Euclidean distances (..., 15), mm; NaN where the truth is missing. Shapes broadcast, so
    (n, 15, 3) particles against one (15, 3) truth works. relative: subtract each set's pelvis first."""
    p, t = _check(pred_markers, 15, "predicted markers"), _check(true_markers, 15, "true markers")
    if relative:
        p = p - p[..., PELVIS:PELVIS + 1, :]
        t = t - t[..., PELVIS:PELVIS + 1, :]
    return np.linalg.norm(p - t, axis=-1)


def _mean_over_markers(d, relative):
    # Relative: the pelvis is 0 by construction, so (as in error_rel.m) the mean runs over the other 14.
    if relative:
        d = np.delete(d, PELVIS, axis=-1)
    return d.mean(axis=-1)   # NaN when any truth marker of the frame is missing


def marker_error(pred_markers, true_markers, relative=False) -> np.ndarray:
    """Mean 3D distance over the 15 markers (...,) in mm; NaN for frames with missing truth."""
    return _mean_over_markers(marker_distances(pred_markers, true_markers, relative), relative)


def official_error(pred_endpoints, true_endpoints, relative=False) -> np.ndarray:
    """HumanEva's error.m on (..., 20, 3) endpoints: 15 terms, a pair term being the mean of its two point
    errors; (...,) mm, NaN for frames with missing truth. relative: torsoDistal (pelvis) subtracted from
    every point of each set, the pelvis term dropped (14 terms)."""
    p, t = _check(pred_endpoints, 20, "predicted endpoints"), _check(true_endpoints, 20, "true endpoints")
    if relative:
        p = p - p[..., PELVIS_ENDPOINT:PELVIS_ENDPOINT + 1, :]
        t = t - t[..., PELVIS_ENDPOINT:PELVIS_ENDPOINT + 1, :]
    d = np.linalg.norm(p - t, axis=-1)                           # (..., 20)
    per_marker = 0.5 * (d[..., _PAIR_INDEX[:, 0]] + d[..., _PAIR_INDEX[:, 1]])
    return _mean_over_markers(per_marker, relative)


def particle_errors(body, particles, true_markers, relative=False) -> np.ndarray:
    """Eq. 8: delta(p_i) for every particle, (n, 31) poses against one frame's (15, 3) truth -> (n,) mm."""
    markers = body.markers(np.ascontiguousarray(particles, dtype=float))
    if relative:
        return marker_error(markers, true_markers, relative)
    # marker_error's operations in place: the tracking loop scores every frame's particles (1000 for PF),
    # and each fresh (n, 15, 3) temporary costs more than the arithmetic on it. The same values, bit for bit.
    markers -= _check(true_markers, 15, "true markers")
    np.multiply(markers, markers, out=markers)
    return np.sqrt(markers.sum(axis=-1)).mean(axis=-1)


def pose_differences(body, poses, truth) -> np.ndarray:
    """(..., 31) poses - truth per DOF (radians, mm), the short way round on the body's periodic DOFs (a
    heading of 179 degrees against -179 is 2 degrees off, not 358). The marker errors above need no such
    care: a whole turn moves no marker."""
    d = np.asarray(poses, dtype=float) - np.asarray(truth, dtype=float)
    periodic = np.asarray(body.periodic, dtype=bool)
    d[..., periodic] -= 2 * np.pi * np.round(d[..., periodic] / (2 * np.pi))
    return d


def weighted_error(weights, deltas) -> float:
    """Eq. 9: Delta_w = sum_i pi_i delta(p_i); weights are normalised here (they must be >= 0, not all 0)."""
    w = np.asarray(weights, dtype=float)
    d = np.asarray(deltas, dtype=float)
    if w.shape != d.shape or w.ndim != 1:
        raise ValueError(f"weights {w.shape} and errors {d.shape} must be equal-length vectors")
    if np.any(w < 0) or not np.isfinite(w).all() or w.sum() <= 0:
        raise ValueError("weights must be finite, non-negative and not all zero")
    return float(np.dot(w / w.sum(), d))


def weighted_particle_error(body, particles, weights, true_markers, relative=False) -> float:
    """Delta_w of one frame's particle set (NaN when the frame's truth is missing)."""
    return weighted_error(weights, particle_errors(body, particles, true_markers, relative))


@dataclass
class Scores:
    """Per-frame errors with the mask of frames that could be scored."""
    per_frame: np.ndarray     # (T,) mm, NaN where the truth is missing
    valid: np.ndarray         # (T,) bool

    @property
    def mean(self) -> float:
        """Mean over the scored frames (NaN if none)."""
        return float(self.per_frame[self.valid].mean()) if self.valid.any() else float("nan")

    @property
    def n_missing(self) -> int:
        return int((~self.valid).sum())


def _scores(per_frame, truth_valid=None):
    valid = np.isfinite(per_frame)
    if truth_valid is not None:
        valid &= np.asarray(truth_valid, dtype=bool)
        per_frame = np.where(valid, per_frame, np.nan)
    return Scores(per_frame, valid)


def score_poses(body, poses, ground_truth, rule="markers", relative=False) -> Scores:
    """Score a pose track (T, 31) against a GroundTruth.

    rule "markers": mean distance of the 15 markers (body.markers against ground_truth.markers);
    rule "official": HumanEva's pair rule on endpoints (needs ground_truth.endpoints)."""
    poses = np.ascontiguousarray(poses, dtype=float)
    if len(poses) != len(ground_truth.markers):
        raise ValueError(f"{len(poses)} poses against {len(ground_truth.markers)} ground-truth frames")
    if rule == "markers":
        err = marker_error(body.markers(poses), ground_truth.markers, relative)
    elif rule == "official":
        if getattr(ground_truth, "endpoints", None) is None:
            raise ValueError("the official rule needs ground-truth endpoints (T, 20, 3); this ground truth has none")
        err = official_error(body_endpoints(body, poses), ground_truth.endpoints, relative)
    else:
        raise ValueError(f"unknown rule {rule!r} (expected 'markers' or 'official')")
    return _scores(err, ground_truth.valid)
