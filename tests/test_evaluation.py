"""Error measures: the 15-marker error, the official HumanEva pair rule, the relative variant, Eq. 8-9."""
import numpy as np
import pytest

from conftest import random_valid_poses
from swarmtrack import evaluation as ev
from swarmtrack.datasets import GroundTruth


def test_body_endpoints_give_the_body_markers(body):
    q = random_valid_poses(body, 40, np.random.default_rng(1))
    e = ev.body_endpoints(body, q)
    assert e.shape == (40, 20, 3)
    np.testing.assert_allclose(ev.markers_from_endpoints(e), body.markers(q), atol=1e-9)
    # Elbow and knee pairs coincide in a tree model; the neck pair (torso top, head base) does not in general.
    i = {n: k for k, n in enumerate(ev.ENDPOINT_NAMES)}
    np.testing.assert_allclose(e[:, i["upperLArmDistal"]], e[:, i["lowerLArmProximal"]], atol=1e-9)
    np.testing.assert_allclose(e[:, i["upperRLegDistal"]], e[:, i["lowerRLegProximal"]], atol=1e-9)
    assert np.linalg.norm(e[:, i["torsoProximal"]] - e[:, i["headProximal"]], axis=1).max() > 1.0
    np.testing.assert_allclose(ev.body_endpoints(body, q[3]), e[3])


def test_marker_error_is_the_mean_distance(body):
    m = body.markers(body.default_pose())
    assert ev.marker_error(m, m) == 0.0
    assert ev.marker_error(m + [3.0, 4.0, 0.0], m) == pytest.approx(5.0)
    shifted = m.copy()
    shifted[14] += [0, 0, 30.0]                        # one marker 30 mm off: mean 2 mm
    assert ev.marker_error(shifted, m) == pytest.approx(2.0)


def test_relative_error_ignores_translation(body):
    m = body.markers(body.default_pose())
    assert ev.marker_error(m + [100.0, -50.0, 7.0], m, relative=True) == pytest.approx(0.0, abs=1e-9)
    bent = m.copy()
    bent[4] += [0, 28.0, 0]                            # a wrist: 28 mm over the 14 non-pelvis markers
    assert ev.marker_error(bent + 500.0, m, relative=True) == pytest.approx(2.0)


def test_official_rule_scores_pairs_by_the_mean_of_two_point_errors(body):
    e = ev.body_endpoints(body, body.default_pose())
    i = {n: k for k, n in enumerate(ev.ENDPOINT_NAMES)}
    p = e.copy()
    p[i["upperLArmDistal"]] += [15.0, 0, 0]
    p[i["lowerLArmProximal"]] -= [15.0, 0, 0]
    # The midpoint did not move, but both points are 15 mm off: the elbow term is 15, the mean 1 mm.
    assert ev.marker_error(ev.markers_from_endpoints(p), ev.markers_from_endpoints(e)) == pytest.approx(0.0)
    assert ev.official_error(p, e) == pytest.approx(1.0)
    q = e.copy()
    q[i["headDistal"]] += [0, 0, 45.0]                 # a single marker: 45 / 15
    assert ev.official_error(q, e) == pytest.approx(3.0)
    assert ev.official_error(q + 1000.0, e + 0.0, relative=True) == pytest.approx(45.0 / 14)


def test_missing_truth_is_flagged_not_scored(body):
    q = random_valid_poses(body, 6, np.random.default_rng(2))
    truth = body.markers(q)
    truth[2, 5] = np.nan                               # one marker of frame 2 missing
    gt = GroundTruth(markers=truth, poses=None)
    assert list(gt.valid) == [True, True, False, True, True, True]
    pred = q.copy()
    pred[:, 5] += 20.0                                 # 2 cm higher everywhere
    s = ev.score_poses(body, pred, gt)
    assert np.isnan(s.per_frame[2]) and not s.valid[2] and s.n_missing == 1
    assert np.all(np.isfinite(s.per_frame[s.valid]))
    assert s.mean == pytest.approx(20.0)
    ends = ev.body_endpoints(body, q)
    ends[4] = np.nan
    s2 = ev.score_poses(body, pred, GroundTruth(markers=ev.markers_from_endpoints(ends), endpoints=ends),
                        rule="official")
    assert list(s2.valid) == [True, True, True, True, False, True] and s2.mean == pytest.approx(20.0)
    with pytest.raises(ValueError, match="needs ground-truth endpoints"):
        ev.score_poses(body, pred, gt, rule="official")


def test_particle_and_weighted_errors(body):
    rng = np.random.default_rng(3)
    particles = random_valid_poses(body, 30, rng)
    truth = body.markers(particles[0])
    deltas = ev.particle_errors(body, particles, truth)
    expected = [np.linalg.norm(body.markers(p) - truth, axis=1).mean() for p in particles]
    np.testing.assert_allclose(deltas, expected, rtol=1e-12)
    assert deltas[0] == 0.0
    w = rng.uniform(0, 1, 30)
    assert ev.weighted_error(w, deltas) == pytest.approx(np.sum(w / w.sum() * deltas))
    assert ev.weighted_particle_error(body, particles, np.eye(30)[0], truth) == 0.0
    with pytest.raises(ValueError, match="non-negative"):
        ev.weighted_error(-w, deltas)
