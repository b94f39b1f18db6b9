"""Start from nothing: the scaled body, the height from hull tops, the heading search on a rendered frame,
and the frame store that feeds them."""
import numpy as np
import pytest

import swarmtrack as st
from swarmtrack import subject_init
from swarmtrack.datasets.frame_store import FrameStore
from swarmtrack.synth.generate import make_sequence


def test_scaled_body_stands_as_tall_as_asked(body):
    tall = subject_init.scaled_body(body, 1870.0)
    pose = subject_init.standing_pose(tall, (100.0, -50.0), 0.3)
    joints = tall.joint_centres(pose)
    assert abs(joints[15, 2] - 1870.0) < 1.0                      # head top
    assert abs(joints[4, 2] - 81.0 * 1.1) < 1.0                   # ankles over the floor, scaled
    np.testing.assert_allclose(joints[0, :2], (100.0, -50.0))
    assert tall.is_valid(pose)


def test_height_from_tops_is_robust_and_says_what_to_do():
    assert subject_init.height_from_tops([1700, 1750, np.nan, 2600, 1725]) == 1737.5
    with pytest.raises(ValueError, match="--shape FILE"):
        subject_init.height_from_tops([np.nan, np.nan])


def test_search_finds_the_subject_and_turned_away_the_other_way():
    seq = make_sequence(frames=1, seed=4, noise=0, backgrounds=0, true_masks=True, width=320, height=240)
    truth = seq.ground_truth.poses[0]
    lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions())
    lik.set_observation(seq.observation(0))
    xy = truth[3:5] + (60.0, -40.0)                              # the hull's centroid is not the pelvis
    candidates, details = subject_init.search_initial_pose(lik, seq.body, xy, seed=1)
    ll, pose = candidates[0]
    assert ll >= max(c[0] for c in candidates) and details["headings_tried"] == 12
    markers = seq.body.markers(np.stack([pose, truth]))
    assert np.linalg.norm(markers[0] - markers[1], axis=1).mean() < 120
    other = subject_init.turned_away(candidates)
    if other is not None:
        assert abs(np.angle(np.exp(1j * (other[1][2] - pose[2])))) > np.pi / 2
    again, _ = subject_init.search_initial_pose(lik, seq.body, xy, seed=1)
    np.testing.assert_array_equal(again[0][1], pose)             # a seed fixes the result


class _Counting:
    """A frame source that counts decodes and behaves like VideoFile (next_index, seeks)."""

    def __init__(self, n):
        self.n, self.next_index, self.decoded, self.seeks = n, 0, [], 0

    def frame(self, i):
        if i != self.next_index:
            self.seeks += 1
        self.decoded.append(i)
        self.next_index = i + 1
        return np.full((8, 10, 3), i, dtype=np.uint8)


def test_frame_store_reads_forward_and_keeps_frames_within_its_budget():
    src = [_Counting(20), _Counting(20)]
    store = FrameStore(src, [(5, 4), (5, 4)], 20, cache_bytes=2 * 5 * 4 * 3 * 6)   # room for 6 frames
    assert store(5)[0].shape == (4, 5, 3) and store(5)[1][0, 0, 0] == 5
    assert src[0].decoded == [0, 1, 2, 3, 4, 5] and src[0].seeks == 0                # read forward, no seek
    store(3)
    assert src[0].decoded == [0, 1, 2, 3, 4, 5]                                        # kept
    store(10)
    assert src[0].decoded[6:] == [6, 7, 8, 9, 10]                                      # beyond the budget: decoded
    store(8)
    assert src[0].decoded[-1] == 8 and src[0].seeks == 1                               # not kept: decoded again
    with pytest.raises(ValueError):
        store(0)[0][0, 0, 0] = 1                                                       # kept frames are read-only
