"""bench/local_refinement.py's hill-climb: it only ever moves to a valid pose of higher likelihood."""
import importlib.util
from pathlib import Path

import numpy as np

import swarmtrack as st
from swarmtrack.synth import make_sequence

_PATH = Path(__file__).resolve().parents[1] / "bench" / "local_refinement.py"
_spec = importlib.util.spec_from_file_location("local_refinement", _PATH)
refinement = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(refinement)


def test_the_climb_raises_the_likelihood_and_stays_valid():
    seq = make_sequence(frames=3, seed=2, noise="clean", backgrounds=4)
    lik = st.Likelihood(seq.body, seq.cameras)
    lik.set_observation(seq.observation(2))
    step = 0.3 * np.asarray(seq.motion_prior.max_abs_diff)
    start = seq.ground_truth.poses[2] + step  # off the truth: there is something to climb
    end = refinement.hill_climb(lik, seq.body, start, step, 6, 20, np.random.default_rng(0))
    before, after = np.asarray(lik.evaluate(np.stack([start, end])))
    assert after > before and seq.body.is_valid(end[None])[0]
