"""How far the particles a tracker carries to the next frame lie from its output, in 15-marker mm: the
hypotheses it keeps. APF keeps a spread of them; the swarms gather on one pose within each frame.

  python bench/swarm_spread.py FOLDER [FOLDER...] [--frames 40] [--seeds 3] [--trackers apf,apsopf]

FOLDER: a Brown-layout folder (e.g. suite-out/data/walk from bench/accuracy_suite.py).
"""
from __future__ import annotations

import argparse

import numpy as np


def spread(folder, algorithm, frames, seeds, preset="default"):
    """(unweighted, weighted) mean distance of the carried particles from the output pose, mm."""
    import swarmtrack as st
    from swarmtrack.datasets import brown
    seq = brown.load(folder)
    obs = [seq.observation(t) for t in range(min(frames, len(seq)))]
    rows = []
    for seed in range(1, seeds + 1):
        lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions())
        tracker = st.make_tracker(algorithm, lik, seq.motion_prior, preset=preset, seed=seed, budget=1000)
        tracker.initialise(np.ascontiguousarray(seq.initial_pose, dtype=float)[None, :])
        for o in obs[1:]:
            est = tracker.step(o)
            out = seq.body.markers(np.asarray(est.mean_pose)[None])[0]
            d = np.linalg.norm(seq.body.markers(np.asarray(est.particles)) - out[None], axis=2).mean(axis=1)
            rows.append((d.mean(), float(np.asarray(est.weights) @ d)))
    return tuple(np.mean(rows, axis=0))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", metavar="FOLDER")
    p.add_argument("--frames", type=int, default=40)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--trackers", default="apf,apsopf")
    p.add_argument("--preset", default="default")
    a = p.parse_args(argv)
    print("| sequence | tracker | spread (mm) | weighted (mm) |\n|---|---|---:|---:|")
    for folder in a.folders:
        for algorithm in a.trackers.split(","):
            u, w = spread(folder, algorithm, a.frames, a.seeds, a.preset)
            print(f"| {folder} | {algorithm} | {u:.1f} | {w:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
