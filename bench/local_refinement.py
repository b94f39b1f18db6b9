"""Would a short local refinement of the output help? After each frame's search, a hill-climb on the
likelihood from the output pose (the weighted mean) and from the best particle, scored on the 15 markers
against the pose it started from.

  python bench/local_refinement.py FOLDER [FOLDER ...] [--tracker apf] [--seeds 3] [--rounds 5]
                                   [--candidates 20] [--step 0.15]

FOLDER is a Brown-layout folder with ground truth (e.g. suite-out/data/walk from bench/accuracy_suite.py).
Each round draws --candidates poses about the current one (normal, --step times the learned maximum
inter-frame difference per DOF), keeps the best valid one if its likelihood is higher and otherwise halves
the step: rounds x candidates extra evaluations a frame, on top of the tracker's 1000. The tracker itself
runs as always (preset default, seeds 1..S): the refined poses are scored, never fed back.
"""
from __future__ import annotations

import argparse

import numpy as np


def hill_climb(lik, body, start, step, rounds, candidates, rng):
    """The pose that a stochastic hill-climb of `rounds` rounds reaches from `start`."""
    x = np.array(start, dtype=float)
    fx = float(lik.evaluate(x[None])[0])
    step = np.array(step, dtype=float)
    for _ in range(rounds):
        cand = x + rng.normal(size=(candidates, x.size)) * step
        ok = np.asarray(body.is_valid(cand))
        best = -np.inf
        if ok.any():
            f = np.asarray(lik.evaluate(np.ascontiguousarray(cand[ok])))
            j = int(np.argmax(f))
            best, pose = float(f[j]), cand[ok][j]
        if best > fx:
            x, fx = pose, best
        else:
            step *= 0.5
    return x


def refinement_errors(seq, tracker, seeds, rounds, candidates, step_scale) -> dict:
    """Mean 15-marker error (mm) per seed of the output, the best particle and each refined from."""
    import swarmtrack as st
    from swarmtrack.evaluation import marker_error
    from swarmtrack.presets import preset_likelihood, with_floor
    observations = [seq.observation(t) for t in range(len(seq))]
    options = st.LikelihoodOptions(**with_floor(preset_likelihood("default"), seq.body, seq.initial_pose))
    step = step_scale * np.asarray(seq.motion_prior.max_abs_diff)
    truth = seq.ground_truth.markers[1:len(observations)]
    out = {"output": [], "best": [], "output refined": [], "best refined": []}
    for seed in range(1, seeds + 1):
        lik = st.Likelihood(seq.body, seq.cameras, options)
        tr = st.make_tracker(tracker, lik, seq.motion_prior, seed=seed)
        tr.initialise(np.ascontiguousarray(seq.initial_pose)[None])
        rng = np.random.default_rng(seed)
        poses = {k: [] for k in out}
        for obs in observations[1:]:
            est = tr.step(obs)  # leaves obs set in lik for the climbs
            for name, start in (("output", est.mean_pose), ("best", est.best_pose)):
                poses[name].append(np.asarray(start))
                poses[name + " refined"].append(hill_climb(lik, seq.body, start, step, rounds, candidates, rng))
        for k, v in poses.items():
            out[k].append(float(marker_error(seq.body.markers(np.array(v)), truth).mean()))
    return out


def main() -> None:
    from swarmtrack.datasets import brown
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--tracker", default="apf", choices=("pf", "apf", "psopf", "apsopf"))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--candidates", type=int, default=20)
    ap.add_argument("--step", type=float, default=0.15, help="start step, times the max inter-frame difference")
    args = ap.parse_args()
    print(f"| sequence | {args.tracker} output | refined | best particle | refined |")
    print("|---|---:|---:|---:|---:|")
    for folder in args.folders:
        seq = brown.load(folder)
        e = refinement_errors(seq, args.tracker, args.seeds, args.rounds, args.candidates, args.step)
        cells = " | ".join(f"{np.mean(e[k]):.1f}" for k in ("output", "output refined", "best", "best refined"))
        print(f"| {seq.name} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
