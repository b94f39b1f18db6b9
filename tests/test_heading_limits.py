"""A Brown folder whose heading limits are -pi..pi (as bodytrack's files give them), with a subject who turns
past pi: the heading is read as periodic (its limits kept, not tested), and the tracked heading follows the
subject past pi."""
import numpy as np

import swarmtrack as st
from swarmtrack.body import BodyModel
from swarmtrack.datasets import brown
from swarmtrack.synth import make_sequence

FRAMES = 30


def _track_heading(seq, body):
    lik = st.Likelihood(body, seq.cameras)
    tracker = st.make_tracker("apf", lik, seq.motion_prior, seed=1)
    tracker.initialise(seq.initial_pose)
    return np.array([tracker.step(seq.observation(t)).mean_pose[2] for t in range(1, FRAMES)])


def test_a_whole_turn_of_heading_limits_means_periodic(tmp_path):
    seq = make_sequence(frames=FRAMES, seed=9, noise="clean", backgrounds=4)
    heading = seq.ground_truth.poses[:, 2]
    assert heading[0] < np.pi < heading[-1]  # the subject turns past pi
    export = seq.body
    lower, upper = export.lower.copy(), export.upper.copy()
    lower[2], upper[2] = -np.pi, np.pi
    brown.export_brown(seq, tmp_path)
    BodyModel(export.limbs, export.lengths, seq.motion_prior.std, lower, upper).write_brown_files(tmp_path)

    loaded = brown.load(tmp_path)
    assert list(loaded.body.periodic_dofs) == [2]
    np.testing.assert_array_equal(loaded.body.upper, upper)  # the limits as written (bodytrack reads them back)
    np.testing.assert_array_equal(loaded.body.lower, lower)
    followed = _track_heading(loaded, loaded.body)
    assert followed[-1] > np.pi + 0.5 * (heading[-1] - np.pi), (followed[-1], heading[-1])
    assert np.abs(followed - heading[1:]).max() < 0.2

    # Held at -pi..pi (not periodic), the same tracker cannot follow: the heading stops at pi.
    held = _track_heading(loaded, loaded.body.with_periodic_dofs([]))
    assert held.max() <= np.pi
