"""Accuracy checks on the built-in synthetic walk (hard nuisances unless --noise says otherwise), each row
a change from the paper's settings (preset "paper"; the accuracy suite, bench/accuracy_suite.py, measures
the presets on frames of many kinds):

  budget     APSOPF at 1000 evaluations per frame against APF at 20 times that budget (issue 6's aim)
  occlusion  the likelihood with and without self-occlusion handling, for APF and APSOPF
  fig2       the paper's Fig. 2: log-likelihood of the ground truth against the best pose a long search
             (APSOPF, 20000 evaluations, started at the truth) finds, frame by frame
  onestep    one frame's search started at the previous frame's truth (every 3rd frame, seeds 0-1):
             mean-pose and best-pose errors, and how far the best pose's log-likelihood lies above the truth's

  python bench/accuracy.py [--frames 100] [--seeds 3] [--sequence-seed 0] [--noise hard] \
[--checks budget,occlusion,fig2,onestep] [--out DIR]

Writes DIR/accuracy.json, DIR/fig2.png and prints Markdown tables. Mean errors are Eq. 9 (mm) over the
tracked frames, averaged over seeds (± standard deviation over seeds).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

PRESET = "paper"  # the rows below name what they change from the paper's settings

def _track(seq, algorithm, seed, budget, likelihood_options=None, **options):
    from swarmtrack.tracking import track_sequence
    t = time.perf_counter()
    r = track_sequence(seq, algorithm, seed=seed, budget=budget, progress=False, plots=False, exports=False,
                       preset=PRESET, likelihood_options=likelihood_options, **options)
    return r["mean_error_weighted_mm"] if "mean_error_weighted_mm" in r else r["mean_error_mm"], time.perf_counter() - t


def _track_both(seq, algorithm, seed, budget, **options):
    """(Eq. 9 error, error of the weighted-mean pose, seconds) of one run."""
    from swarmtrack.tracking import track_sequence
    t = time.perf_counter()
    r = track_sequence(seq, algorithm, seed=seed, budget=budget, threads=1, progress=False, plots=False, preset=PRESET,
                       exports=False, **options)
    return r["mean_error_weighted_mm"], r["mean_error_mm"], time.perf_counter() - t


def _row(values):
    v = np.asarray(values, dtype=float)
    return {"mean_mm": float(v.mean()), "std_mm": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
            "per_seed_mm": v.round(2).tolist()}


BUDGET_ROWS = (("APSOPF, 1000 evaluations", "apsopf", 1000, {}),
               ("APSOPF, 1000 evaluations, no early stop", "apsopf", 1000, {"early_stop": False}),
               ("APSOPF, 1000 evaluations, no early stop, p0_scale=1.5, clamp_fraction=1", "apsopf", 1000,
                {"early_stop": False, "p0_scale": 1.5, "clamp_fraction": 1.0}),
               ("APF, 1000 evaluations", "apf", 1000, {}),
               ("APF, 20000 evaluations", "apf", 20000, {}))


def budget_check(seq, seeds):
    """Eq. 9 error (the table's main column) and the weighted-mean pose's error of every row."""
    rows = {}
    for label, algorithm, budget, options in BUDGET_ROWS:
        eq9, mean_pose, seconds = zip(*[_track_both(seq, algorithm, s, budget, **options) for s in seeds])
        rows[label] = {**_row(eq9), "mean_pose": _row(mean_pose), "seconds_per_run": float(np.mean(seconds))}
    return rows


def occlusion_check(seq, seeds):
    rows = {}
    for algorithm in ("apf", "apsopf"):
        for occlusion in (False, True):
            errors, seconds = zip(*[_track(seq, algorithm, s, 1000, {"self_occlusion": occlusion}) for s in seeds])
            rows[f"{algorithm.upper()}, self_occlusion={occlusion}"] = {**_row(errors),
                                                                      "seconds_per_run": float(np.mean(seconds))}
    return rows


def fig2_check(seq, out_dir, every=5, budget=20000):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import swarmtrack as st

    lik = st.Likelihood(seq.body, seq.cameras)
    frames, truth, best, best_error, skipped = [], [], [], [], []
    for t in range(0, len(seq), every):
        if not seq.body.is_valid(seq.ground_truth.poses[t]):  # the search cannot start at a pose the prior forbids
            skipped.append(t)
            continue
        obs = seq.observation(t)
        tracker = st.APSOPF(lik, seq.motion_prior, st.ApsoOptions(seed=t, budget=budget, particles=100,
                                                                  early_stop=False))
        tracker.initialise(seq.ground_truth.poses[t])
        est = tracker.step(obs)
        lik.set_observation(obs)
        frames.append(t)
        truth.append(float(lik.evaluate(seq.ground_truth.poses[t][None])[0]))
        best.append(est.best_log_likelihood)
        best_error.append(float(np.linalg.norm(seq.body.markers(est.best_pose) - seq.ground_truth.markers[t],
                                               axis=1).mean()))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(frames, truth, "k.-", label="ground truth")
    ax.plot(frames, best, "r.-", label=f"best found ({budget} evaluations from the truth)")
    ax.set_xlabel("frame")
    ax.set_ylabel("log-likelihood")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out_dir / "fig2.png", dpi=120)
    plt.close(fig)
    truth, best = np.array(truth), np.array(best)
    return {"frames": frames, "skipped_invalid_truth": skipped, "truth": truth.round(4).tolist(),
            "best": best.round(4).tolist(),
            "best_error_mm": np.round(best_error, 1).tolist(),
            "fraction_best_above_truth": float(np.mean(best > truth)),
            "mean_gap": float(np.mean(best - truth)), "mean_best_error_mm": float(np.mean(best_error))}


ONESTEP_ROWS = (("APF, 1000 evaluations", "apf", {"budget": 1000}),
                ("APF, 20000 evaluations", "apf", {"budget": 20000}),
                ("APSOPF, 1000 evaluations, no early stop", "apsopf", {"budget": 1000, "early_stop": False}),
                ("APSOPF, 20000 evaluations, no early stop", "apsopf", {"budget": 20000, "early_stop": False}))


def onestep_check(seq, seeds=(0, 1), every=3):
    """Search quality without accumulated error: each tracker starts at the truth of frame t-1 and
    searches frame t once."""
    import swarmtrack as st

    body, gt = seq.body, seq.ground_truth
    valid = body.is_valid(np.ascontiguousarray(gt.poses))
    frames = [t for t in range(1, len(seq), every) if valid[t - 1]]
    observations = {t: seq.observation(t) for t in frames}
    lik = st.Likelihood(body, seq.cameras, st.LikelihoodOptions(threads=1))
    rows = {}
    for label, algorithm, options in ONESTEP_ROWS:
        mean_err, best_err, gap = [], [], []
        for s in seeds:
            for t in frames:
                tracker = st.make_tracker(algorithm, lik, seq.motion_prior, preset=PRESET, seed=1000 * s + t,
                                          **options)
                tracker.initialise(np.ascontiguousarray(gt.poses[t - 1][None]))
                est = tracker.step(observations[t])
                pair = body.markers(np.ascontiguousarray(np.stack([est.mean_pose, est.best_pose])))
                m, b = np.linalg.norm(pair - gt.markers[t], axis=-1).mean(-1)
                truth = float(lik.evaluate(np.ascontiguousarray(gt.poses[t][None]))[0])
                mean_err.append(m), best_err.append(b), gap.append(est.best_log_likelihood - truth)
        rows[label] = {"mean_pose_mm": float(np.mean(mean_err)), "best_pose_mm": float(np.mean(best_err)),
                       "best_minus_truth_loglik": float(np.mean(gap)),
                       "fraction_best_above_truth": float(np.mean(np.array(gap) > 0)), "searches": len(gap)}
    return rows


def onestep_markdown(rows):
    lines = ["| one step from the truth | mean-pose error (mm) | best-pose error (mm) | best - truth log-lik "
             "| best above truth |",
             "|---|---:|---:|---:|---:|"]
    for label, r in rows.items():
        lines.append(f"| {label} | {r['mean_pose_mm']:.1f} | {r['best_pose_mm']:.1f} | "
                     f"{r['best_minus_truth_loglik']:+.3f} | {100 * r['fraction_best_above_truth']:.0f}% |")
    return "\n".join(lines)


def markdown(rows):
    lines = ["| configuration | mean error (mm) | std over seeds | per seed | mean-pose error (mm) | seconds per run |",
             "|---|---:|---:|---|---:|---:|"]
    for label, r in rows.items():
        mp = f"{r['mean_pose']['mean_mm']:.1f}" if "mean_pose" in r else ""
        lines.append(f"| {label} | {r['mean_mm']:.1f} | {r['std_mm']:.1f} | "
                     f"{', '.join(f'{x:.1f}' for x in r['per_seed_mm'])}"
                     f" | {mp} | {r['seconds_per_run']:.1f} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--checks", default="budget,occlusion,fig2")
    ap.add_argument("--out", default="bench-accuracy")
    ap.add_argument("--sequence-seed", type=int, default=0, help="seed of the synthetic sequence (default 0)")
    ap.add_argument("--noise", default="hard", help="image nuisances: 0 (clean) .. 1 (hard) .. 2, or a level name")
    args = ap.parse_args()
    from swarmtrack.synth.generate import default_sequence

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seq = default_sequence(frames=args.frames, seed=args.sequence_seed, noise=args.noise)
    seeds = list(range(args.seeds))
    result = {"sequence": seq.name, "sequence_seed": args.sequence_seed, "noise": args.noise, "frames": args.frames,
              "seeds": seeds}
    checks = args.checks.split(",")
    if "budget" in checks:
        result["budget"] = budget_check(seq, seeds)
        print("## APSOPF at 1000 evaluations against APF at 20000\n\n" + markdown(result["budget"]) + "\n")
    if "occlusion" in checks:
        result["occlusion"] = occlusion_check(seq, seeds)
        print("## Self-occlusion handling in the likelihood\n\n" + markdown(result["occlusion"]) + "\n")
    if "fig2" in checks:
        f = result["fig2"] = fig2_check(seq, out)
        print(f"## Fig. 2\n\nbest pose found scores above the ground truth in "
              f"{100 * f['fraction_best_above_truth']:.0f}% "
              f"of {len(f['frames'])} frames (mean gap {f['mean_gap']:+.3f}); those poses are "
              f"{f['mean_best_error_mm']:.1f} mm from the truth on average. Plot: {out / 'fig2.png'}\n")
    if "onestep" in checks:
        result["onestep"] = onestep_check(seq)
        print("## One search step from the truth\n\n" + onestep_markdown(result["onestep"]) + "\n")
    (out / "accuracy.json").write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
