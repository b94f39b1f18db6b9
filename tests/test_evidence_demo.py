"""Optional: the keypoint peer and the pose masks on the real Pose2Sim demo (issue #23).

Runs when $SWARMTRACK_POSE2SIM_DEMO names the unzipped Demo_SinglePerson folder (`pip download --no-deps
pose2sim`, unzip the wheel), the models are fetched (`swarmtrack fetch-models`), ai-edge-litert is installed
and swarmtrack can load that folder; skips with the reason otherwise. 30 frames x 4 views: 47 s with a
reader that reopens the video for every frame (most of it decoding), a few seconds of network time.
"""
import os

import numpy as np
import pytest

from swarmtrack import keypoints, models, segmentation
from swarmtrack.errors import FormatError

DEMO = os.environ.get("SWARMTRACK_POSE2SIM_DEMO")
FRAMES = 30

pytestmark = [
    pytest.mark.skipif(not DEMO, reason="set SWARMTRACK_POSE2SIM_DEMO to the Pose2Sim Demo_SinglePerson folder"),
    pytest.mark.skipif(not models.available(), reason=f"models not in {models.cache_dir()}: swarmtrack fetch-models"),
    pytest.mark.skipif(models.backend() != "litert", reason="pip install 'swarmtrack[models]' (ai-edge-litert)"),
]


@pytest.fixture(scope="module")
def demo():
    from swarmtrack import datasets
    try:
        seq = datasets.load(DEMO)
    except (FormatError, ValueError) as exc:
        pytest.skip(f"swarmtrack cannot load the demo folder here: {exc}")
    return seq, keypoints.detect_keypoints(seq.images, seq.cameras, n_frames=min(FRAMES, len(seq)))


def test_the_subject_is_found_in_every_view_and_the_views_agree(demo):
    seq, kp = demo
    assert (kp.detection_rate() >= 0.95).all(), kp.detection_rate()
    X, err, _ = keypoints.triangulate_keypoints(seq.cameras, kp)
    assert np.isfinite(keypoints.peer_points(X)).all(-1).mean() >= 0.95
    height = np.median([c.height for c in seq.cameras])
    # Measured 11.7 px of 1920 (0.6%) over the 100 frames; 1.2% leaves room for another resolution.
    assert np.nanmedian(err) < 0.012 * height
    lengths = keypoints.bone_lengths(X)
    assert 300 < lengths["left_thigh"][0] < 480 and lengths["left_thigh"][1] < 40


def test_pose_masks_hold_the_subjects_joints(demo):
    seq, kp = demo
    masks = segmentation.PersonMasks.from_keypoints(kp, seq.cameras)
    for t in (0, len(kp.score[0]) - 1):
        for v, m in enumerate(masks(t)):
            assert m.shape == (seq.cameras[v].height, seq.cameras[v].width)
            sure = kp.confidence[v, t] > 0.9
            u, w = np.round(kp.uv[v, t, sure]).astype(int).T
            ok = (u >= 0) & (u < m.shape[1]) & (w >= 0) & (w < m.shape[0])
            assert (m[w[ok], u[ok]] > 0).mean() > 0.8
            assert 0.01 < m.mean() / 255 < 0.2                      # one person, not the room
