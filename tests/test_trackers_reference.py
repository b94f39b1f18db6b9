"""One C++ frame step of APSOPF and of APF against the NumPy reference with the same random streams."""
import numpy as np
import pytest

import swarmtrack as st
from conftest import tracker_scene
from swarmtrack.reference import trackers as ref
from swarmtrack.reference.likelihood import log_likelihood


def test_philox_known_answers():
    # Random123's known-answer tests for philox4x32-10.
    assert st._core.philox4x32_10([0, 0, 0, 0], 0, 0) == [0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8]
    assert st._core.philox4x32_10([0xFFFFFFFF] * 4, 0xFFFFFFFF, 0xFFFFFFFF) == [0x408F276D, 0x41C83B0E, 0xA20BC7C6,
                                                                                 0x6D5451FD]
    ctr = [0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344]
    expect = [0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1]
    assert st._core.philox4x32_10(ctr, 0xA4093822, 0x299F31D0) == expect
    assert ref.philox4x32_10(np.array([ctr]), (0xA4093822, 0x299F31D0))[0].tolist() == expect


def test_normals_agree_to_the_bit():
    # The core's vectorised Box-Muller (any ISA clone) and the reference's NumPy version of it.
    streams = ref.Streams(0x1234_5678_9ABC)
    word = (ref.STREAM["velocity"] << 24) | (2 << 16)
    for particle in (0, 7, 49):
        core = np.array(st._core.philox_normals([5, particle, 3, word], *streams.key, 24))
        mine = streams.normals(5, [particle], 3, "velocity", 2, 96)[0]
        assert core.view(np.uint64).tolist() == mine.view(np.uint64).tolist()
    assert abs(core.mean()) < 0.5 and 0.5 < core.std() < 1.5  # normals, not noise around a constant
    with pytest.raises(ValueError, match="blocks"):
        st._core.philox_normals([0, 0, 0, 0], 0, 0, 33)


@pytest.fixture(scope="module")
def setup(body):
    s = tracker_scene(body)
    return dict(s, lik=st.Likelihood(body, s["scene"].cameras), valid=body.is_valid,
                loglik=lambda q: log_likelihood(q, body, s["scene"].cameras, *s["maps"]))


# Tolerance: the two sides share every random number (to the bit) and decision; they differ only by
# float64 rounding in the likelihood and the sums, about 1e-15 relative, amplified by 20 iterations.
TOL = 1e-7


def test_apsopf_frame_step_matches_reference(setup):
    s = setup
    tracker = st.APSOPF(s["lik"], s["prior"], st.ApsoOptions(seed=11))
    tracker.initialise(s["start"])
    est = tracker.step(s["obs"])
    pbest0 = np.tile(s["start"], (50, 1))
    r = ref.apsopf_step(pbest0, np.zeros(31), 1, 11, s["prior"].max_abs_diff, s["loglik"], s["valid"])
    assert est.iterations == r["iterations"] and est.evaluations == r["evaluations"]
    np.testing.assert_allclose(est.particles, r["particles"], atol=TOL)
    np.testing.assert_allclose(est.weights, r["weights"], atol=TOL)
    np.testing.assert_allclose(est.log_likelihoods, r["log_likelihoods"], atol=TOL)
    np.testing.assert_allclose(est.mean_pose, r["mean_pose"], atol=TOL)
    np.testing.assert_allclose(est.best_per_iteration, r["best_per_iteration"], atol=TOL)
    assert r["best_per_iteration"][-1] > r["best_per_iteration"][0]  # the swarm improved on its start
    # Frame 2 uses first-order dynamics: the shift is the change of the mean over frame 1.
    est2 = tracker.step(s["obs"])
    shift = np.clip(est.mean_pose - s["start"], -s["prior"].max_abs_diff, s["prior"].max_abs_diff)
    r2 = ref.apsopf_step(r["particles"], shift, 2, 11, s["prior"].max_abs_diff, s["loglik"], s["valid"])
    np.testing.assert_allclose(est2.particles, r2["particles"], atol=TOL)
    np.testing.assert_allclose(est2.mean_pose, r2["mean_pose"], atol=TOL)


@pytest.mark.parametrize("options", [{"crossover_rate": 0.8}, {"neighbours": 2},
                                     {"part_spread_rate": 0.4, "part_spread_scale": 3.0}])
def test_swarm_variants_match_reference(setup, options):
    # Crossover of body parts after each move, the ring topology and the re-spread of limbs at the
    # start (SwarmOptions), against the reference; without them the same seed gives another result, so
    # the variant did act.
    s = setup
    tracker = st.APSOPF(s["lik"], s["prior"], st.ApsoOptions(seed=11, **options))
    tracker.initialise(s["start"])
    est = tracker.step(s["obs"])
    pbest0 = np.tile(s["start"], (50, 1))
    r = ref.apsopf_step(pbest0, np.zeros(31), 1, 11, s["prior"].max_abs_diff, s["loglik"], s["valid"], **options)
    plain = ref.apsopf_step(pbest0, np.zeros(31), 1, 11, s["prior"].max_abs_diff, s["loglik"], s["valid"])
    assert est.iterations == r["iterations"]
    np.testing.assert_allclose(est.particles, r["particles"], atol=TOL)
    np.testing.assert_allclose(est.mean_pose, r["mean_pose"], atol=TOL)
    assert np.abs(r["particles"] - plain["particles"]).max() > 1e-3


def test_part_spread_widens_one_limb_of_some_particles():
    # Rate 0.4 over 2000 particles: about 40% get one limb (a leg or an arm) 3 times wider, every other
    # DOF (the root, the thorax and the head) as it was, and each limb about equally often.
    wide = ref._part_spread_scales(2000, 0.4, 3.0, ref.Streams(7), 1)
    spread = wide.max(axis=1) == 3.0
    assert 0.35 < spread.mean() < 0.45
    assert np.all(wide[:, :6] == 1) and np.all(wide[:, 26:] == 1)
    counts = [np.all(wide[:, a:b] == 3.0, axis=1).sum() for a, b in ref.BODY_PARTS[:4]]
    assert sum(counts) == spread.sum() and min(counts) > 0.8 * spread.sum() / 4


@pytest.mark.parametrize("dynamics, moved", [("first_order_position", slice(3, 6)),
                                             ("first_order_horizontal", slice(3, 5))])
def test_position_dynamics_shift_only_the_global_position(setup, dynamics, moved):
    # Frame 2's shift is the mean's change over frame 1 on q3-q5 (position) or q3-q4 (horizontal) only.
    s = setup
    tracker = st.APSOPF(s["lik"], s["prior"], st.ApsoOptions(seed=11, dynamics=dynamics))
    tracker.initialise(s["start"])
    est = tracker.step(s["obs"])
    est2 = tracker.step(s["obs"])
    shift = np.zeros(31)
    shift[moved] = np.clip(est.mean_pose - s["start"], -s["prior"].max_abs_diff, s["prior"].max_abs_diff)[moved]
    np.testing.assert_allclose(est2.shift, shift, atol=TOL)
    assert np.abs(shift).max() > 0  # the position did change over frame 1
    r2 = ref.apsopf_step(est.particles, shift, 2, 11, s["prior"].max_abs_diff, s["loglik"], s["valid"])
    np.testing.assert_allclose(est2.particles, r2["particles"], atol=TOL)
    np.testing.assert_allclose(est2.mean_pose, r2["mean_pose"], atol=TOL)


def test_apf_frame_step_matches_reference(setup):
    s = setup
    tracker = st.APF(s["lik"], s["prior"], st.ApfOptions(seed=5, budget=500))
    tracker.initialise(s["start"])
    est = tracker.step(s["obs"])
    r = ref.apf_step(np.tile(s["start"], (100, 1)), np.full(100, 0.01), np.zeros(31), 1, 5, s["prior"].max_abs_diff,
                     s["loglik"], s["valid"], budget=500)
    assert est.evaluations == r["evaluations"] == 500
    np.testing.assert_allclose(est.betas, r["betas"], rtol=1e-6)
    np.testing.assert_allclose(est.survival_rates, 0.5, atol=1e-6)
    np.testing.assert_allclose(est.particles, r["particles"], atol=TOL)
    np.testing.assert_allclose(est.weights, r["weights"], atol=TOL)
    np.testing.assert_allclose(est.mean_pose, r["mean_pose"], atol=TOL)


def test_beta_for_survival_matches_reference():
    rng = np.random.default_rng(0)
    for _ in range(5):
        l = rng.normal(-2, 0.3, size=200)
        b = st._core.apf_beta_for_survival(l, 0.5)
        assert b == pytest.approx(ref.beta_for_survival(l, 0.5), rel=1e-9)
        w = np.exp(b * (l - l.max()))
        assert w.sum() ** 2 / (200 * (w * w).sum()) == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("name", ["apsopf", "psopf"])
def test_root_first_search_keeps_the_limbs_until_its_second_stage(setup, name):
    # root_first covers every iteration here (3 of 3): the start spreads and the moves change only the
    # global pose and the thorax, so every personal best keeps the start's limbs exactly.
    s = setup
    root = np.r_[0:6, 26:28]
    limbs = np.setdiff1d(np.arange(31), root)
    for root_first, frozen in ((0.9, True), (0.0, False)):
        tracker = st.make_tracker(name, s["lik"], s["prior"], preset="paper", seed=2, budget=150,
                                  root_first=root_first)
        tracker.initialise(s["start"])
        est = tracker.step(s["obs"])
        kept = np.all(est.particles[:, limbs] == s["start"][limbs])
        assert kept == frozen
        assert np.ptp(est.particles[:, root], axis=0).max() > 0  # the root did search
