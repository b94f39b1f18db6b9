"""2D keypoints of our joints in the likelihood: BlazePose's landmarks turned into keypoint rows, handed to
each frame's Observation by every reading path, and a track drawn to them (the video loader's side:
tests/test_video_layout.py)."""
import dataclasses

import numpy as np
import pytest

from swarmtrack import keypoints as kp
from swarmtrack.body import JOINT_NAMES
from swarmtrack.datasets import brown
from swarmtrack.joint_keypoints import LIMB_JOINTS, JointKeypoints
from swarmtrack.synth.generate import make_sequence
from swarmtrack.tracking import track_sequence

JOINTS = [JOINT_NAMES.index(n) for n in LIMB_JOINTS]


@pytest.fixture(scope="module")
def walk():
    return make_sequence(frames=12, seed=3, noise=0.5, width=322, height=244)


def _true_keypoints(seq):
    """keypoints(t): our limb joints of the true pose, projected into every view."""
    def keypoints(t):
        joints = np.asarray(seq.body.joint_centres(seq.ground_truth.poses[t][None]))[0][JOINTS]
        return [np.column_stack([JOINTS, cam.project(joints)[0], np.full(len(JOINTS), 0.9)]) for cam in seq.cameras]
    return keypoints


def test_landmarks_become_rows_of_our_joints(walk):
    T, V = 3, len(walk.cameras)
    uv = np.full((V, T, 33, 2), np.nan)
    conf = np.zeros((V, T, 33))
    for t in range(T):
        rows = _true_keypoints(walk)(t)
        for v in range(V):
            uv[v, t, list(LIMB_JOINTS.values())] = rows[v][:, 1:3]
            conf[v, t, list(LIMB_JOINTS.values())] = 0.8
    conf[1, 2, LIMB_JOINTS["left_knee"]] = 0.3                       # below min_confidence: left out
    joints = JointKeypoints(kp.Keypoints2D(uv, conf, np.ones((V, T)), np.zeros((V, T), bool)), walk.cameras)
    assert len(joints) == T
    rows = joints(2)
    assert [len(r) for r in rows] == [12, 11] + [12] * (V - 2)
    assert JOINT_NAMES.index("left_knee") not in rows[1][:, 0]
    np.testing.assert_allclose(rows[0][:, 1:3], _true_keypoints(walk)(2)[0][:, 1:3])
    assert np.all(rows[0][:, 3] == 0.8)
    summary = joints.summary()
    assert summary["found_share"] == pytest.approx(1 - 1 / (T * V * 12), abs=1e-3) and summary["left_right_swaps"] == 0


def _median_error(seq, seeds=(1, 2, 3)):
    return float(np.median([track_sequence(seq, "apsopf", seed=s, progress=False, plots=False, exports=False,
                                           likelihood_options={"keypoint_sigma_px": 3.0})["mean_error_weighted_mm"]
                            for s in seeds]))


def test_keypoints_reach_every_reading_path_and_draw_the_track(walk, tmp_path):
    with_keypoints = dataclasses.replace(walk, keypoints=_true_keypoints(walk))
    obs = with_keypoints.observation(4)
    np.testing.assert_array_equal(obs.keypoints[0], _true_keypoints(walk)(4)[0])
    plain, drawn = _median_error(walk), _median_error(with_keypoints)
    assert drawn < 15 and drawn < 0.6 * plain, (plain, drawn)
    # A Brown folder goes through the core's file reader (swarmtrack.read_ahead): the same keypoints arrive.
    brown.export_brown(walk, tmp_path / "brown")
    disk = brown.load(tmp_path / "brown")
    assert disk.frame_files is not None
    on_disk = dataclasses.replace(disk, keypoints=_true_keypoints(walk))
    assert on_disk.observation(4).keypoints is not None
    plain, drawn = _median_error(disk, seeds=(1,)), _median_error(on_disk, seeds=(1,))
    assert drawn < 0.5 * plain, (plain, drawn)
