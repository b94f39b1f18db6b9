"""A keypoint peer: 2D joints from MediaPipe's BlazePose per view, triangulated over the views, compared with ours.

The peer needs no ground truth: BlazePose (weights from `swarmtrack fetch-models`, see swarmtrack.models) finds
33 body landmarks per view (swarmtrack.pose_detector, `detect_keypoints`); `triangulate` turns them into 3D
points with a confidence-weighted DLT over the calibrated views, after `fix_left_right` undid a view's mirrored
labelling of legs or arms (swarmtrack.triangulation); `peer_distance` here is the mean 3D distance of our
tracked joints to the peer's on the 13 joints both define (hips, knees, ankles, shoulders, elbows, wrists,
head; swarmtrack.landmarks). The names of those modules are re-exported here. docs/evidence.md has the
measured detection rate, errors and costs on a real recording.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarmtrack import models
from swarmtrack.landmarks import HEAD_EARS, LANDMARK_NAMES, N_LANDMARKS, PEER_JOINT_NAMES, PEER_JOINTS
from swarmtrack.pose_detector import Detection, Keypoints2D, Landmarks, PoseDetector, detect_keypoints
from swarmtrack.triangulation import fix_left_right, triangulate

__all__ = ["HEAD_EARS", "LANDMARK_NAMES", "N_LANDMARKS", "PEER_JOINT_NAMES", "PEER_JOINTS", "Detection", "Keypoints2D",
           "Landmarks", "PoseDetector", "detect_keypoints", "fix_left_right", "triangulate", "MAX_ERROR",
           "peer_points", "model_points", "PeerDistance", "peer_distance", "BONES", "bone_lengths",
           "triangulate_keypoints", "keypoint_peer"]

MAX_ERROR = 0.02               # keypoint_peer: a view farther than 2% of the image height is an outlier


def peer_points(points) -> np.ndarray:
    """BlazePose's triangulated landmarks (..., 33, 3) -> the 13 PEER_JOINTS (..., 13, 3)."""
    p = np.asarray(points, dtype=float)
    if p.shape[-2:] != (N_LANDMARKS, 3):
        raise ValueError(f"peer_points: expected (..., 33, 3) landmarks, got {p.shape}")
    return np.stack([p[..., list(lm), :].mean(-2) for lm, _ in PEER_JOINTS.values()], axis=-2)


def model_points(body, poses) -> np.ndarray:
    """Our body model's joint centres for the 13 PEER_JOINTS, (T, 31) poses -> (T, 13, 3) mm."""
    from swarmtrack.body import JOINT_NAMES
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    j = np.asarray(body.joint_centres(np.ascontiguousarray(poses)))
    return np.stack([sum(w * j[:, JOINT_NAMES.index(n)] for n, w in ours.items()) for _, ours in PEER_JOINTS.values()],
                    axis=1)


@dataclass
class PeerDistance:
    """3D distance (mm) of our joints to the keypoint peer's: mean and median over all (frame, joint) pairs,
    mean per joint and per frame (NaN where the peer has no point), and how many pairs were compared."""
    mean_mm: float
    median_mm: float
    per_joint_mm: dict
    per_frame_mm: np.ndarray
    compared: int

    def to_dict(self):
        nan = lambda x: None if not np.isfinite(x) else round(float(x), 1)   # noqa: E731 - JSON has no NaN
        return {"mean_mm": nan(self.mean_mm), "median_mm": nan(self.median_mm),
                "per_joint_mm": {k: nan(v) for k, v in self.per_joint_mm.items()},
                "per_frame_mm": [nan(x) for x in self.per_frame_mm], "compared": int(self.compared)}


def peer_distance(body, poses, peer_landmarks) -> PeerDistance:
    """Our poses (T, 31) against the triangulated landmarks (T, 33, 3) on the 13 joints both define."""
    ours = model_points(body, poses)
    theirs = peer_points(peer_landmarks)
    if ours.shape != theirs.shape:
        raise ValueError(f"peer_distance: {len(ours)} poses for {len(theirs)} frames of landmarks")
    d = np.linalg.norm(ours - theirs, axis=-1)                        # (T, 13), NaN where the peer has none
    seen = np.isfinite(d)
    with np.errstate(invalid="ignore"):
        per_frame = np.where(seen.any(1), np.nansum(d, 1) / np.maximum(seen.sum(1), 1), np.nan)
        per_joint = {n: float(np.nanmean(d[:, k])) if seen[:, k].any() else float("nan")
                     for k, n in enumerate(PEER_JOINT_NAMES)}
    mean = float(d[seen].mean()) if seen.any() else float("nan")
    median = float(np.median(d[seen])) if seen.any() else float("nan")
    return PeerDistance(mean, median, per_joint, per_frame, int(seen.sum()))


BONES = {"left_thigh": ("left_hip", "left_knee"), "right_thigh": ("right_hip", "right_knee"),
         "left_shin": ("left_knee", "left_ankle"), "right_shin": ("right_knee", "right_ankle"),
         "left_upper_arm": ("left_shoulder", "left_elbow"), "right_upper_arm": ("right_shoulder", "right_elbow"),
         "left_forearm": ("left_elbow", "left_wrist"), "right_forearm": ("right_elbow", "right_wrist"),
         "hip_width": ("left_hip", "right_hip"), "shoulder_width": ("left_shoulder", "right_shoulder")}


def bone_lengths(points) -> dict:
    """The peer's segment lengths over the frames, from triangulated landmarks (T, 33, 3): {bone: (median,
    standard deviation) mm}. A rigid bone's spread measures the peer's own noise; the medians are a
    measurement of the subject's size (e.g. to start a shape estimate)."""
    p = peer_points(points)
    out = {}
    for bone, (a, b) in BONES.items():
        d = np.linalg.norm(p[:, PEER_JOINT_NAMES.index(a)] - p[:, PEER_JOINT_NAMES.index(b)], axis=-1)
        d = d[np.isfinite(d)]
        out[bone] = (float(np.median(d)), float(np.std(d))) if len(d) else (float("nan"), float("nan"))
    return out


def triangulate_keypoints(cameras, keypoints, min_confidence=0.5, max_error=MAX_ERROR):
    """detect_keypoints' result -> (landmarks (T, 33, 3) mm, reprojection error (V, T, 33) px, left/right
    swaps undone (V, T, 2)): fix_left_right, then triangulate dropping views farther than max_error x
    the image height."""
    height = float(np.median([c.height for c in cameras]))
    uv, conf, swapped = fix_left_right(cameras, keypoints.uv, keypoints.confidence, min_confidence)
    X, err, _ = triangulate(cameras, uv, conf, min_confidence, max_error_px=max_error * height)
    return X, err, swapped


def keypoint_peer(frames, cameras, body, poses, n_frames=None, min_confidence=0.5, max_error=MAX_ERROR,
                  keypoints=None, **detect_options) -> dict:
    """Everything the report needs in one call: detection per view, triangulation and the distance to ours.

    max_error: views reprojecting farther than this fraction of the image height are dropped from a point
    (triangulate's max_error_px). keypoints: a detect_keypoints result to reuse (e.g. the one that gave the
    masks) instead of detecting again.

    Returns a JSON-ready dict: per-view detection rate, reprojection error (median and mean px), left/right
    swaps undone per view, the peer's bone lengths (median and spread), the distance to ours
    (PeerDistance.to_dict()), cost (seconds, per view-frame), the runtime used and the models.
    """
    kp = keypoints or detect_keypoints(frames, cameras, n_frames=n_frames, **detect_options)
    X, err, swapped = triangulate_keypoints(cameras, kp, min_confidence, max_error)
    dist = peer_distance(body, poses, X)
    idx = sorted({i for lm, _ in PEER_JOINTS.values() for i in lm})
    e = err[:, :, idx]
    V, T = kp.score.shape
    fin = lambda x: None if not np.isfinite(x) else round(float(x), 2)    # noqa: E731
    return {
        "detector": "MediaPipe BlazePose (pose_detection + pose_landmark_full, " + models.WHEEL_PACKAGE + ")",
        "runtime": kp.runtime,
        "detection_rate": [round(float(r), 3) for r in kp.detection_rate(min_confidence)],
        "reprojection_px": {"median": fin(np.nanmedian(e)) if np.isfinite(e).any() else None,
                            "mean": fin(np.nanmean(e)) if np.isfinite(e).any() else None,
                            "per_view_median": [fin(np.nanmedian(x)) if np.isfinite(x).any() else None
                                                for x in e]},
        "triangulated_fraction": round(float(np.isfinite(peer_points(X)).all(-1).mean()), 3),
        "left_right_swaps": [int(x) for x in swapped.any(-1).sum(-1)],
        "bone_length_mm": {b: {"median": fin(m), "std": fin(sd)} for b, (m, sd) in bone_lengths(X).items()},
        "distance": dist.to_dict(),
        "seconds": round(kp.seconds, 2),
        "ms_per_view_frame": round(1000 * kp.seconds / max(V * T, 1), 1),
    }
