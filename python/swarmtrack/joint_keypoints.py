"""BlazePose's landmarks as 2D keypoints of our joints, for the likelihood's keypoint term.

The silhouette and edge terms cannot see a limb that the masks miss (a standing leg that a temporal
background takes for background) or place a limb folded inside the body's silhouette. A 2D detector
sees both. Of BlazePose's 33 landmarks (swarmtrack.pose_detector) the twelve that are joints of our model
as they are (hips, knees, ankles, shoulders, elbows, wrists; swarmtrack.landmarks) become keypoints: per
frame and view the rows (joint index, u, v, confidence) of those found with at least min_confidence,
after `fix_left_right` undid a view's mirrored labelling of legs or arms. `Sequence.keypoints` hands them
to each frame's Observation (`set_keypoints`), and the likelihood's keypoint term (LikelihoodOptions
keypoint_weight, keypoint_sigma_px) charges a pose for its joints' distance to them.
"""
from __future__ import annotations

import numpy as np

from swarmtrack.body import JOINT_NAMES
from swarmtrack.landmarks import PEER_JOINTS
from swarmtrack.triangulation import fix_left_right

# our joint -> its BlazePose landmark: the peer joints that are one landmark and one of our joints
LIMB_JOINTS = {name: landmarks[0] for name, (landmarks, ours) in PEER_JOINTS.items()
               if len(landmarks) == 1 and ours == {name: 1.0}}


class JointKeypoints:
    """keypoints(t) -> list over views of (k, 4) float arrays (joint index, u, v, confidence), from a
    detect_keypoints result (swarmtrack.pose_detector.Keypoints2D) in the cameras' pixels."""

    def __init__(self, detected, cameras, min_confidence=0.5):
        uv, confidence, self.swapped = fix_left_right(cameras, detected.uv, detected.confidence, min_confidence)
        joints = np.array([JOINT_NAMES.index(name) for name in LIMB_JOINTS], dtype=float)
        landmarks = list(LIMB_JOINTS.values())
        V, T = confidence.shape[:2]
        self._rows = []
        for t in range(T):
            views = []
            for v in range(V):
                c = confidence[v, t, landmarks]
                p = uv[v, t, landmarks]
                keep = (c >= min_confidence) & np.isfinite(p).all(axis=1)
                views.append(np.column_stack([joints[keep], p[keep], np.minimum(c[keep], 1.0)]))
            self._rows.append(views)

    def __len__(self):
        return len(self._rows)

    def __call__(self, t):
        return self._rows[t]

    def summary(self) -> dict:
        """For result.json: the detector, the joints, the share of (frame, view, joint) with a keypoint and
        the frames in which a view's legs or arms were relabelled."""
        found = sum(len(rows) for views in self._rows for rows in views)
        slots = len(self._rows) * (len(self._rows[0]) if self._rows else 0) * len(LIMB_JOINTS)
        return {"detector": "MediaPipe BlazePose", "joints": list(LIMB_JOINTS),
                "found_share": round(found / max(slots, 1), 3),
                "left_right_swaps": int(np.asarray(self.swapped).any(-1).sum())}


def summary_line(summary, turned_off=False) -> str:
    """The line `swarmtrack track` and `check` print for a video project: the found share of `summary`
    (JointKeypoints.summary), or why there are no keypoints."""
    if summary:
        return f"keypoints: BlazePose's joints in {summary['found_share']:.0%} of the views' frames"
    why = "--no-keypoints" if turned_off else "needs `swarmtrack fetch-models` and pip install 'swarmtrack[models]'"
    return f"keypoints: none ({why}; docs/real-video.md)"
