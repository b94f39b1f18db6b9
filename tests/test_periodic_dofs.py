"""Periodic DOFs (angles that turn freely): which DOFs are periodic, limits not tested, and the trackers'
means, first-order shifts and PSO attractions taken the short way round, against the NumPy reference."""
import numpy as np
import pytest

import swarmtrack as st
from conftest import tracker_scene
from swarmtrack.body import BodyModel
from swarmtrack.evaluation import pose_differences
from swarmtrack.reference import periodic as P
from swarmtrack.reference import trackers as ref
from swarmtrack.reference.likelihood import log_likelihood

TURN = 2 * np.pi
TOL = 1e-7   # as in test_trackers_reference: the same random numbers, float64 rounding apart


def test_differences_go_the_short_way_and_keep_their_bits_inside_half_a_turn():
    d = np.array([0.0, -0.0, 0.3, -3.0, np.pi, -np.pi, np.pi + 0.1, -np.pi - 0.1, 5 * TURN + 0.2, -7.0])
    wrapped = P.shortest_turn(d)
    inside = np.abs(d) <= np.pi
    assert wrapped[inside].view(np.uint64).tolist() == d[inside].view(np.uint64).tolist()
    np.testing.assert_allclose(wrapped[~inside], [0.1 - np.pi, np.pi - 0.1, 0.2, TURN - 7.0], atol=1e-12)
    assert np.all(np.abs(wrapped) <= np.pi)
    np.testing.assert_allclose(P.near_turn([3.0, -3.0, 10.0], 3.1), [3.0, TURN - 3.0, 10.0 - TURN])


def test_a_mean_of_179_and_minus_179_degrees_is_180():
    q = np.zeros((2, 31))
    q[:, 2] = np.radians([179.0, -179.0])
    for w in ([0.5, 0.5], [0.6, 0.4], [0.4, 0.6]):
        mean = P.weighted_mean(q, np.array(w), periodic=[2])
        assert abs(P.shortest_turn(mean[2] - np.pi)) < np.radians(1.0) + 1e-12
        assert P.weighted_mean(q, np.array(w))[2] == pytest.approx(np.radians(179 * (w[0] - w[1])))  # not periodic
    np.testing.assert_allclose(np.degrees(P.weighted_mean(q, np.array([0.6, 0.4]), [2])[2]), 179.8)  # 0.6 179 + 0.4 181


def test_which_dofs_are_periodic(body):
    assert list(body.periodic_dofs) == [2] and body.periodic.tolist() == [d == 2 for d in range(31)]
    lower, upper = body.lower.copy(), body.upper.copy()
    lower[2], upper[2] = -np.pi, np.pi            # bodytrack's files: a whole turn
    assert list(BodyModel(body.limbs, body.lengths, body.motion_std, lower, upper).periodic_dofs) == [2]
    lower[2] = -3.0                               # less than a whole turn: a real limit
    assert list(BodyModel(body.limbs, body.lengths, body.motion_std, lower, upper).periodic_dofs) == []
    marked = body.with_periodic_dofs([1, 2])
    assert list(marked.periodic_dofs) == [1, 2] and "periodic DOFs [1, 2]" in repr(marked)
    assert list(marked.with_self_intersection_tolerance(5).periodic_dofs) == [1, 2]
    np.testing.assert_array_equal(marked.lower, body.lower)          # limits kept, for the files
    with pytest.raises(ValueError, match="periodic DOF 31 is not a DOF"):
        body.with_periodic_dofs([31])


def test_limits_of_a_periodic_dof_are_not_tested(body):
    q = body.default_pose()
    q[2] = 40 * TURN + 1.0                        # beyond the built-in model's limits (16 pi)
    assert body.within_limits(q) and body.hard_prior_failure(q) == ""
    held = body.with_periodic_dofs([])
    assert not held.within_limits(q) and "DOF 2" in held.hard_prior_failure(q)
    q[1] = np.pi + 0.3                            # q1's limits are -pi..pi
    assert not body.within_limits(q) and body.with_periodic_dofs([1, 2]).within_limits(q)
    q[1] = np.nan
    with pytest.raises(ValueError, match="NaN"):                    # never valid: refused at the boundary
        body.with_periodic_dofs([1, 2]).within_limits(q)


def test_brown_files_keep_the_limits_and_the_heading_periodic(body, tmp_path):
    lower, upper = body.lower.copy(), body.upper.copy()
    lower[2], upper[2] = -np.pi, np.pi
    BodyModel(body.limbs, body.lengths, body.motion_std, lower, upper).write_brown_files(tmp_path)
    back = BodyModel.from_brown_files(tmp_path / "BodyShapeParameters.txt", tmp_path / "PoseParameters.txt")
    assert list(back.periodic_dofs) == [2] and back.upper[2] == np.pi
    again = BodyModel.from_brown_files(tmp_path / "BodyShapeParameters.txt", tmp_path / "PoseParameters.txt",
                                       periodic_dofs=[2, 28])
    assert list(again.periodic_dofs) == [2, 28]


def test_pose_differences_go_the_short_way_on_periodic_dofs(body):
    a, b = body.default_pose(), body.default_pose()
    a[2], b[2] = np.radians(179.0), np.radians(-179.0)
    a[3], b[3] = 1000.0, 990.0
    d = pose_differences(body, a, b)
    assert d[2] == pytest.approx(np.radians(-2.0)) and d[3] == 10.0
    assert pose_differences(body.with_periodic_dofs([]), a, b)[2] == pytest.approx(np.radians(358.0))
    many = pose_differences(body, np.stack([a, b]), b)
    assert many.shape == (2, 31) and many[1, 2] == 0


# ------------------------------------------------------------------------------------- the trackers

@pytest.fixture(scope="module")
def setup(body):
    return tracker_scene(body)


def _written_a_turn_apart(pose, n, dofs=(2,)):
    """n copies of pose, every other one with the DOFs a whole turn up: the same orientation, written twice."""
    q = np.tile(pose, (n, 1))
    for d in dofs:
        q[1::2, d] += TURN
    return q


@pytest.mark.parametrize("dofs", [(2,), (1, 2)])
def test_apsopf_step_across_the_wrap_matches_the_reference(setup, body, dofs):
    s = setup
    model = body.with_periodic_dofs(dofs)
    lik = st.Likelihood(model, s["scene"].cameras)
    start = _written_a_turn_apart(s["start"], 50, dofs)
    tracker = st.APSOPF(lik, s["prior"], st.ApsoOptions(seed=11))
    tracker.initialise(start)
    est = tracker.step(s["obs"])
    r = ref.apsopf_step(start, np.zeros(31), 1, 11, s["prior"].max_abs_diff,
                        lambda q: log_likelihood(q, model, s["scene"].cameras, *s["maps"]), model.is_valid,
                        periodic=dofs)
    assert est.iterations == r["iterations"]
    np.testing.assert_allclose(est.particles, r["particles"], atol=TOL)
    np.testing.assert_allclose(est.mean_pose, r["mean_pose"], atol=TOL)
    for d in dofs:   # both writings survive, yet the mean is the orientation, not half a turn off it
        assert np.ptp(est.particles[:, d]) > np.pi
        assert abs(P.shortest_turn(est.mean_pose[d] - s["start"][d])) < 0.1
    # Without periodic DOFs the attractions pull the two writings together the long way round.
    plain = ref.apsopf_step(start, np.zeros(31), 1, 11, s["prior"].max_abs_diff,
                            lambda q: log_likelihood(q, model, s["scene"].cameras, *s["maps"]), model.is_valid)
    assert not np.allclose(plain["particles"], r["particles"])


def test_apf_step_across_the_wrap_matches_the_reference(setup, body):
    s = setup
    lik = st.Likelihood(body, s["scene"].cameras)
    start = _written_a_turn_apart(s["start"], 100)
    tracker = st.APF(lik, s["prior"], st.ApfOptions(seed=5, budget=500))
    tracker.initialise(start)
    est = tracker.step(s["obs"])
    r = ref.apf_step(start, np.full(100, 0.01), np.zeros(31), 1, 5, s["prior"].max_abs_diff,
                     lambda q: log_likelihood(q, body, s["scene"].cameras, *s["maps"]), body.is_valid, budget=500,
                     periodic=[2])
    np.testing.assert_allclose(est.particles, r["particles"], atol=TOL)
    np.testing.assert_allclose(est.mean_pose, r["mean_pose"], atol=TOL)
    assert abs(P.shortest_turn(est.mean_pose[2] - s["start"][2])) < 0.1


@pytest.mark.parametrize("name", ["pf", "apf", "psopf", "apsopf"])
def test_every_tracker_keeps_its_estimate_and_its_dynamics_across_the_wrap(setup, body, name):
    # Particles of one orientation written a turn apart: the weighted mean sits with the heaviest
    # writing, which may change from frame to frame. The estimate is the orientation every frame, and
    # the first-order shift is the small change it really made, never a turn (clamped to its maximum).
    s = setup
    lik = st.Likelihood(body, s["scene"].cameras)
    tracker = st.make_tracker(name, lik, s["prior"], preset="paper", seed=3, budget=500)
    start = _written_a_turn_apart(s["start"], tracker.particle_count)
    tracker.initialise(start)
    means, shifts = [], []
    for _ in range(6):
        est = tracker.step(s["obs"])
        means.append(est.mean_pose[2])
        shifts.append(est.shift[2])
    means, shifts = np.array(means), np.array(shifts)
    assert np.all(np.abs(P.shortest_turn(means - s["start"][2])) < 0.5), means          # not half a turn off
    if name != "apf":    # APF's annealed resampling soon keeps one writing only
        assert np.abs(np.diff(means)).max() > np.pi                  # the writing did change on the way
    limit = s["prior"].max_abs_diff[2]
    changes = P.shortest_turn(np.diff(np.r_[s["start"][2], means]))     # the start's mean is the start
    np.testing.assert_allclose(shifts[1:], changes[:-1].clip(-limit, limit), atol=1e-12)
    assert shifts[0] == 0


def test_first_order_shift_reference():
    last, previous = np.zeros(31), np.zeros(31)
    last[2], previous[2] = -3.1, 3.1
    last[3], previous[3] = 5.0, 0.0
    shift = P.first_order_shift(last, previous, np.full(31, 1.0), periodic=[2])
    assert shift[2] == pytest.approx(TURN - 6.2) and shift[3] == 1.0
    assert P.first_order_shift(last, previous, np.full(31, 1.0))[2] == -1.0


def test_fix_initial_leaves_a_periodic_heading_where_it_is(body):
    from swarmtrack.hard_prior import fix_pose
    q = body.default_pose()
    q[2] = 20 * TURN + 0.5          # beyond the built-in limits of 16 pi: no limit on a periodic DOF
    q[9] = 0.3                      # the knee bent the wrong way: clamped
    fixed, report = fix_pose(body, q)
    assert fixed[2] == q[2] and report["dofs_clamped"] == [9]


def test_track_marks_periodic_dofs_and_says_so_in_its_configuration(capsys, tmp_path):
    from swarmtrack.cli import main
    from swarmtrack.tracking import load_result
    spec = "synthetic:backgrounds=4,frames=3,height=244,width=322"
    out = tmp_path / "r"
    assert main(["track", spec, "-a", "apsopf", "--budget", "100", "--periodic-dofs", "2,1", "--out", str(out),
                 "--no-plots", "--quiet"]) == 0
    assert load_result(out)["config"]["periodic_dofs"] == [1, 2]
    assert main(["track", spec, "-a", "apsopf", "--budget", "100", "--periodic-dofs", "40", "--out",
                 str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--periodic-dofs: 40 is not a DOF" in err[0]
    assert not (tmp_path / "bad").exists()
