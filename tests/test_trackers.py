"""The four trackers end to end on a clean synthetic walk: accuracy, recovery, determinism, bad input."""
import numpy as np
import pytest

import swarmtrack as st
from swarmtrack.synth.generate import make_sequence

FRAMES = 30


@pytest.fixture(scope="module")
def walk():
    seq = make_sequence(frames=FRAMES, seed=1, noise="clean", backgrounds=8)
    return seq, [seq.observation(t) for t in range(FRAMES)]


def run(seq, observations, name, start=None, threads=0, **options):
    lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions(threads=threads))
    tracker = st.make_tracker(name, lik, seq.motion_prior, **options)
    tracker.initialise(seq.initial_pose if start is None else start)
    errors, estimates = [], []
    for t in range(1, len(observations)):
        est = tracker.step(observations[t])
        estimates.append(est)
        errors.append(np.linalg.norm(seq.body.markers(est.mean_pose) - seq.ground_truth.markers[t], axis=1).mean())
    return np.array(errors), estimates


# Measured on this sequence (seed 1, 30 frames, clean), median over tracker seeds 0-2, paper preset: APF,
# PSOPF and APSOPF about 25-35 mm (a single seed can lose an arm for a while: up to about 55 mm); PF, whose
# weights exp(log w) are nearly flat at this likelihood's scale, 55-74 mm over seeds 0-5 (median 65). The
# default preset is as good or better here (PF 34-46 mm, median 39, with its weights sharpened to a survival
# rate of 0.1; the accuracy suite measures the presets on harder frames).
LIMITS_MM = {"apf": 50.0, "psopf": 60.0, "apsopf": 50.0, "pf": 100.0}


@pytest.mark.parametrize("preset", ["default", "paper"])
@pytest.mark.parametrize("name", ["pf", "apf", "psopf", "apsopf"])
def test_tracks_a_clean_walk(walk, name, preset):
    seq, obs = walk
    runs = [run(seq, obs, name, seed=seed, preset=preset) for seed in range(3)]
    means = [errors.mean() for errors, _ in runs]
    assert np.median(means) < LIMITS_MM[name], np.round(means, 1)
    for errors, _ in runs:
        assert np.all(np.isfinite(errors))
        assert errors[-10:].mean() < 3 * LIMITS_MM[name]  # no unbounded growth
    estimates = runs[0][1]
    for est in estimates:
        assert est.evaluations <= 1000
        assert 0 < est.computed_evaluations <= est.evaluations  # PSO copies of valid particles are not recomputed
        assert abs(est.weights.sum() - 1) < 1e-9 and np.all(est.weights >= 0)
        assert seq.body.is_valid(est.particles).all()  # the hard prior holds for every particle
    if name == "apf":
        rate = 0.5 if preset == "paper" else 0.3
        assert all(len(e.betas) == 5 and np.allclose(e.survival_rates, rate, atol=1e-6) for e in estimates)
    if name == "pf":  # the paper's fixed beta 1, or the beta of the default's survival rate
        betas = np.concatenate([e.betas for e in estimates])
        if preset == "paper":
            assert np.all(betas == 1.0)
        else:
            assert len(betas) == len(estimates) and np.allclose([e.survival_rates for e in estimates], 0.1, atol=1e-6)
    if name in ("pf", "apf"):
        assert all(e.evaluations == e.computed_evaluations == 1000 for e in estimates)
    if name == "apsopf":
        iterations = [e.iterations for e in estimates]
        if preset == "paper":  # early stop: fewer than the 20 iterations on average, never fewer than 5
            assert 5 <= min(iterations) and np.mean(iterations) < 20
        else:
            assert iterations == [20] * len(iterations)
        assert all(e.evaluations == 50 * e.iterations for e in estimates)


@pytest.mark.parametrize("name", ["apf", "psopf", "apsopf"])
def test_recovers_from_a_perturbed_start(walk, name):
    seq, obs = walk
    start = seq.initial_pose.copy()
    start[3:6] += [50.0, 0.0, 40.0]  # 6.4 cm off
    start_error = np.linalg.norm(seq.body.markers(start) - seq.ground_truth.markers[0], axis=1).mean()
    errors, _ = run(seq, obs, name, start=start, seed=0)
    assert start_error > 60
    # Within a few frames the offset is gone (later frames test tracking, covered above).
    assert errors[2:10].mean() < 0.6 * start_error, errors.round(1)


@pytest.mark.parametrize("name", ["pf", "apf", "psopf", "apsopf"])
def test_same_seed_same_result_for_any_thread_count(walk, name):
    seq, obs = walk
    short = obs[:6]
    _, a = run(seq, short, name, threads=1, seed=3)
    _, b = run(seq, short, name, threads=2, seed=3)
    _, c = run(seq, short, name, threads=2, seed=4)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.particles, y.particles)
        np.testing.assert_array_equal(x.weights, y.weights)
    assert not np.array_equal(a[-1].particles, c[-1].particles)


def test_bad_input(walk):
    seq, obs = walk
    lik = st.Likelihood(seq.body, seq.cameras)
    tracker = st.APSOPF(lik, seq.motion_prior, st.ApsoOptions())
    bad = seq.initial_pose.copy()
    bad[9] = 1.0  # knee bent forwards
    with pytest.raises(ValueError, match="DOF 9 \\(left knee\\) = 1 is outside its limits"):
        tracker.initialise(bad)
    with pytest.raises(ValueError, match="call initialise"):
        tracker.step(obs[1])
    with pytest.raises(ValueError, match="budget must be at least 1"):
        st.ApsoOptions(budget=0)
    with pytest.raises(ValueError, match="budget must be at least 1 evaluation per frame, got -5"):
        st.ApfOptions(budget=-5)
    with pytest.raises(ValueError, match="particles must be at most 65535, got 70000"):
        st.PsoOptions(particles=70000, budget=140000)
    with pytest.raises(ValueError, match="alpha0 must be in \\(0, 1\\)"):
        st.ApsoOptions(alpha0=1.5)
    with pytest.raises(ValueError, match="survival_rate"):
        st.ApfOptions(survival_rate=1.0)
    with pytest.raises(ValueError, match="crossover_rate must be in \\[0, 1\\]"):
        st.PfOptions(crossover_rate=1.5)
    with pytest.raises(ValueError, match="survival_rate must be 0 \\(use beta\\) or in \\(0, 1\\)"):
        st.PfOptions(survival_rate=-0.1)
    with pytest.raises(ValueError, match="part_spread_rate must be in \\[0, 1\\]"):
        st.ApsoOptions(part_spread_rate=1.5)
    with pytest.raises(ValueError, match="part_spread_scale must be > 0"):
        st.PsoOptions(part_spread_scale=0)
    with pytest.raises(ValueError, match="dynamics must be"):
        st.PfOptions(dynamics="second_order")
    with pytest.raises(TypeError, match="unknown option 'alpha'"):
        st.ApsoOptions(alpha=0.5)
    with pytest.raises(ValueError, match="unknown algorithm 'bogus'"):
        st.make_tracker("bogus", lik, seq.motion_prior)
    with pytest.raises(ValueError, match="preset 'fast': expected one of default, paper"):
        st.make_tracker("apf", lik, seq.motion_prior, preset="fast")
    assert "alpha0=0.8" in repr(st.ApsoOptions()) and "budget=1000" in repr(st.ApsoOptions())


@pytest.mark.parametrize("name, on, off", [("apf", {"crossover": True, "crossover_rate": 0.8}, {"crossover": False}),
                                          ("pf", {"crossover_rate": 0.5}, {"crossover_rate": 0.0})])
def test_crossover_keeps_particles_valid(walk, name, on, off):
    seq, obs = walk
    errors, estimates = run(seq, obs[:8], name, seed=0, **on)
    assert np.all(np.isfinite(errors)) and errors.mean() < 2 * LIMITS_MM[name]
    for est in estimates:
        assert seq.body.is_valid(est.particles).all()
    plain, _ = run(seq, obs[:8], name, seed=0, **off)
    assert not np.array_equal(errors, plain)  # the option changes the search


def test_a_run_configuration_holds_the_presets_resolved_options(walk):
    from swarmtrack.tracking import make_config
    seq, _ = walk
    default = make_config(seq, "apf", 0, 1000, None)["options"]
    assert default["crossover"] is True and default["dynamics"] == "first_order_horizontal"
    assert make_config(seq, "apf", 0, 1000, None, {"layers": 4}, preset="paper")["options"] == {"layers": 4}


def test_the_floor_term_is_set_from_the_start_pose(walk):
    from swarmtrack.presets import FLOOR_TOLERANCE_MM, preset_likelihood, with_floor
    from swarmtrack.tracking import make_config
    seq, _ = walk
    ankles = np.asarray(seq.body.joint_centres(seq.initial_pose))[[4, 7], 2]
    likelihood = make_config(seq, "apsopf", 0, 1000, None)["likelihood_options"]
    assert likelihood["floor_weight"] > 0
    assert likelihood["floor_z"] == pytest.approx(ankles.min() - FLOOR_TOLERANCE_MM)
    assert "floor_z" not in make_config(seq, "apsopf", 0, 1000, None, preset="paper")["likelihood_options"]
    given = with_floor(preset_likelihood("default", {"floor_z": 5.0}), seq.body, seq.initial_pose)
    assert given["floor_z"] == 5.0
    assert with_floor(preset_likelihood("default"), seq.body, None)["floor_weight"] == 0.0  # no start pose



@pytest.mark.parametrize("name", ["pf", "apf"])
def test_reflect_at_limits_keeps_draws_past_a_limit(walk, name):
    # The walk's start has joints at their limits (a straight knee): with no redraws, a draw past a limit
    # keeps its parent unless it is mirrored back inside (APF with one layer, so that the parent is the start).
    seq, obs = walk
    kept, extra = {}, ({"noise_scale": 3.0} if name == "pf" else {"layers": 1})
    for reflect in (False, True):
        lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions())
        tracker = st.make_tracker(name, lik, seq.motion_prior, preset="paper", seed=3, budget=400, max_redraws=0,
                                  reflect_at_limits=reflect, **extra)
        tracker.initialise(seq.initial_pose)
        est = tracker.step(obs[1])
        assert seq.body.is_valid(est.particles).all()
        kept[reflect] = np.mean(np.all(est.particles == seq.initial_pose, axis=1))
    assert kept[True] < 0.5 * kept[False], kept
