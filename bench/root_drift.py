"""Where a tracker's error comes from on a suite sequence: the likelihood around the true pose when the
whole body moves along x, y or z, the tracked pelvis position's error per axis, and the error of one
search step started at the previous frame's true pose (what each frame adds before errors accumulate).

  python bench/root_drift.py FOLDER [--tracker apf] [--seeds 3] [--preset default]

FOLDER is a Brown-layout folder with ground truth (e.g. suite-out/data/walk from bench/accuracy_suite.py).
The profile is log w(truth + offset) - log w(truth), averaged over every 10th frame: a flat side means the
images do not hold the body there, and the search drifts that way.
"""
from __future__ import annotations

import argparse

import numpy as np


def profile(seq, lik, offsets, every=10):
    """{axis: mean log-likelihood change per offset} over frames 10, 20, ..."""
    out = {}
    for d, axis in ((3, "x"), (4, "y"), (5, "z")):
        rows = []
        for t in range(every, len(seq), every):
            lik.set_observation(seq.observation(t))
            poses = np.repeat(seq.ground_truth.poses[t][None], len(offsets), 0)
            poses[:, d] += offsets
            ll = np.asarray(lik.evaluate(np.ascontiguousarray(poses)))
            rows.append(ll - ll[len(offsets) // 2])
        out[axis] = np.mean(rows, axis=0)
    return out


def pelvis_errors(seq, lik, tracker, seeds, preset):
    """(frames x seeds, 3) tracked minus true pelvis position (q3-q5), mm, frame 0 left out."""
    import swarmtrack as st
    observations = [seq.observation(t) for t in range(len(seq))]
    errors = []
    for seed in range(1, seeds + 1):
        tr = st.make_tracker(tracker, lik, seq.motion_prior, preset=preset, seed=seed, budget=1000)
        tr.initialise(np.ascontiguousarray(seq.initial_pose)[None])
        for t in range(1, len(seq)):
            errors.append(np.asarray(tr.step(observations[t]).mean_pose)[3:6] - seq.ground_truth.poses[t][3:6])
    return np.array(errors)


def one_step_errors(seq, lik, tracker, preset, every=3):
    """(15-marker error of one frame's search from the previous true pose, error of that previous pose) per
    frame t = 2, 2 + every, ..., skipping frames whose previous true pose fails the hard prior."""
    import swarmtrack as st
    from swarmtrack.evaluation import marker_error
    gt, out = seq.ground_truth, []
    for t in range(2, len(seq), every):
        tr = st.make_tracker(tracker, lik, seq.motion_prior, preset=preset, seed=t, budget=1000)
        try:
            tr.initialise(np.ascontiguousarray(gt.poses[t - 1])[None])
        except ValueError:
            continue
        poses = np.ascontiguousarray([tr.step(seq.observation(t)).mean_pose, gt.poses[t - 1]])
        out.append(marker_error(seq.body.markers(poses), gt.markers[t]))
    return np.array(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder")
    ap.add_argument("--tracker", default="apf")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--preset", default="default")
    args = ap.parse_args(argv)
    import swarmtrack as st
    from swarmtrack.datasets import brown
    seq = brown.load(args.folder)
    lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions())
    offsets = np.arange(-60.0, 61.0, 20.0)
    print("| axis | " + " | ".join(f"{o:+.0f} mm" for o in offsets) + " |")
    print("|---|" + "---:|" * len(offsets))
    for axis, change in profile(seq, lik, offsets).items():
        print(f"| {axis} | " + " | ".join(f"{c:+.2f}" for c in change) + " |")
    e = pelvis_errors(seq, lik, args.tracker, args.seeds, args.preset)
    print(f"\n{args.tracker.upper()} ({args.preset}, {args.seeds} seeds): pelvis error mean (x, y, z) "
          f"{np.round(e.mean(0), 1).tolist()} mm, mean |error| {np.round(np.abs(e).mean(0), 1).tolist()} mm")
    one = one_step_errors(seq, lik, args.tracker, args.preset)
    print(f"one step from the previous true pose: {one[:, 0].mean():.1f} mm (the previous pose itself: "
          f"{one[:, 1].mean():.1f} mm), {len(one)} frames")


if __name__ == "__main__":
    main()
