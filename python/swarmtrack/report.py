"""The comparison report: figures, the Markdown table, the overlay video and the motion exports.

Written into the report folder (next to `cells/`):
    report.md            tables: per strategy the mean error over seeds (Eq. 9, the paper's measure, and the
                         mean pose's), its standard deviation and 95% confidence interval over seeds, average
                         iterations, evaluations per frame and frames per second; the sweeps when run
    summary.json         the same numbers, machine-readable
    error_curves.png     per-frame error of the four strategies, mean over seeds, min-max band (paper Fig. 3)
    mean_error.png       mean error with 95% confidence intervals over seeds (Fig. 4)
    poses.png            tracked poses over one camera view around the hardest frames (Fig. 5)
    likelihood.png       log-likelihood of the ground truth against the best pose found (Fig. 2)
    overlay.mp4          the tracked model on the four views, every frame
    exports/             BVH and marker CSV/NPZ of each strategy's first seed
    robustness.png, budget_curve.png   when those sweeps ran
"""
from __future__ import annotations

import json
import math
import platform
from pathlib import Path

import numpy as np

from swarmtrack import plots
from swarmtrack.textfiles import write_atomically
from swarmtrack.tracking import ALGORITHMS, errors_of, poses_of

# The paper's Fig. 4 (Brown walking sequence, 1000 evaluations per frame, 4 views), mm.
PAPER_MEAN_ERROR_MM = {"apsopf": 40.0069, "apf": 49.3169, "psopf": 52.5961, "pf": 56.6869}


def _stats(values):
    """(mean, std over seeds, 95% CI half-width by Student's t) of per-seed values."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return float("nan"), float("nan"), float("nan")
    if len(v) == 1:
        return float(v[0]), float("nan"), float("nan")
    from scipy.stats import t
    std = float(v.std(ddof=1))
    return float(v.mean()), std, float(t.ppf(0.975, len(v) - 1) * std / math.sqrt(len(v)))


def _by_algorithm(results):
    """{algorithm: [result, ...] in seed order}, strategies in the paper's order."""
    groups = {}
    for cell, r in sorted(results.items(), key=lambda kv: (ALGORITHMS.index(kv[0].algorithm), kv[0].seed)):
        groups.setdefault(cell.algorithm, []).append(r)
    return groups


def strategy_table(results) -> list:
    """One row per strategy: the numbers of the report's main table."""
    rows = []
    for alg, rs in _by_algorithm(results).items():
        w_mean, w_std, w_ci = _stats([r["mean_error_weighted_mm"] for r in rs])
        m_mean, m_std, m_ci = _stats([r["mean_error_mm"] for r in rs])
        fps = [r["tracker_fps"] for r in rs if r.get("tracker_fps")]
        frames = sum(r["n_frames"] for r in rs)
        feature_s = sum(r["feature_seconds"] for r in rs)
        rows.append({"algorithm": alg, "seeds": [r["seed"] for r in rs], "n_seeds": len(rs),
                     "frames": rs[0]["n_frames"],
                     "error_weighted_mm": w_mean, "error_weighted_std_mm": w_std, "error_weighted_ci95_mm": w_ci,
                     "error_weighted_per_seed_mm": [r["mean_error_weighted_mm"] for r in rs],
                     "error_mm": m_mean, "error_std_mm": m_std, "error_ci95_mm": m_ci,
                     "error_per_seed_mm": [r["mean_error_mm"] for r in rs],
                     "iterations": float(np.mean([r["mean_iterations"] for r in rs])),
                     "evaluations": float(np.mean([r["mean_evaluations"] for r in rs])),
                     "fps": float(np.mean(fps)) if fps else float("nan"),
                     "feature_ms_per_frame": 1000 * feature_s / frames if frames else float("nan"),
                     "best_below_truth_fraction": _best_below_truth(rs),
                     "paper_mm": PAPER_MEAN_ERROR_MM.get(alg)})
    return rows


def _best_below_truth(results):
    """Fraction of frames whose best pose found scores below the ground truth's likelihood: there the error
    comes from the search falling short, not from a likelihood whose optimum lies away from the truth."""
    pairs = [(f["loglik_best"], f.get("loglik_truth")) for r in results for f in r["frames"]]
    pairs = [(b, t) for b, t in pairs if b is not None and t is not None]
    return sum(b < t for b, t in pairs) / len(pairs) if pairs else float("nan")


def _fmt(x, digits=1):
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def markdown_table(rows) -> str:
    lines = ["| strategy | mean error, Eq. 9 (mm) | std over seeds | 95% CI | mean-pose error (mm) | "
             "avg iterations | evaluations / frame | frames / s (tracker) | paper (mm) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['algorithm'].upper()} | {_fmt(r['error_weighted_mm'])} | "
                     f"{_fmt(r['error_weighted_std_mm'])} | ±{_fmt(r['error_weighted_ci95_mm'])} | "
                     f"{_fmt(r['error_mm'])} ± {_fmt(r['error_std_mm'])} | {_fmt(r['iterations'])} | "
                     f"{_fmt(r['evaluations'], 0)} | {_fmt(r['fps'])} | {_fmt(r['paper_mm'])} |")
    return "\n".join(lines)


def _ordering(rows, key="error_weighted_mm"):
    ranked = sorted(rows, key=lambda r: r[key])
    text = " < ".join(f"{r['algorithm'].upper()} {_fmt(r[key])}" for r in ranked)
    return text


def _separations(rows):
    """Welch's t-test between every pair of strategies over their per-seed Eq. 9 means."""
    from scipy.stats import ttest_ind
    out = []
    for i in range(len(rows)):
        for j in range(i + 1, len(rows)):
            a, b = rows[i], rows[j]
            x, y = a["error_weighted_per_seed_mm"], b["error_weighted_per_seed_mm"]
            if len(x) < 2 or len(y) < 2:
                continue
            p = float(ttest_ind(x, y, equal_var=False).pvalue)
            out.append((a["algorithm"], b["algorithm"], a["error_weighted_mm"] - b["error_weighted_mm"], p))
    return out


def sweep_table(results, key) -> tuple:
    """(sweep values, {algorithm: (means, std, ci)}) of a robustness or budget sweep."""
    values = sorted({c.sweep[key] for c in results})
    table = {}
    for alg in [a for a in ALGORITHMS if any(c.algorithm == a for c in results)]:
        stats = [_stats([r["mean_error_weighted_mm"] for c, r in results.items()
                         if c.algorithm == alg and c.sweep[key] == v]) for v in values]
        table[alg] = tuple(np.array(s) for s in zip(*stats))
    return values, table


def _sweep_markdown(values, table, label, results, key):
    head = f"| {label} | " + " | ".join(a.upper() for a in table) + " |"
    lines = [head, "|---:|" + "---:|" * len(table)]
    for i, v in enumerate(values):
        cells = []
        for alg, (mean, std, ci) in table.items():
            evals = [r["mean_evaluations"] for c, r in results.items() if c.algorithm == alg and c.sweep[key] == v]
            iters = [r["mean_iterations"] for c, r in results.items() if c.algorithm == alg and c.sweep[key] == v]
            cells.append(f"{_fmt(mean[i])} ± {_fmt(std[i])} ({_fmt(np.mean(evals), 0)} ev, {_fmt(np.mean(iters))} it)")
        lines.append(f"| {v:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def hardest_frames(results, n_around=6, step=4):
    """The frame of the largest error (mean over strategies and seeds) and frames around it, as Fig. 5."""
    first = next(iter(results.values()))
    frames = np.array([r["frame"] for r in first["frames"]])
    errs = np.nanmean(np.stack([errors_of(r) for r in results.values()]), axis=0)
    if not np.isfinite(errs).any():
        centre = int(frames[len(frames) // 2])
    else:
        centre = int(frames[int(np.nanargmax(errs))])
    offsets = (np.arange(n_around) - (n_around // 2 - 1)) * step
    chosen = np.clip(centre + offsets, frames[0], frames[-1])
    return centre, [int(t) for t in dict.fromkeys(chosen.tolist())]


def write_report(out_dir, seq, results, robustness=None, budget_curve=None, video=True, video_algorithms=None,
                 progress=True, settings=None) -> Path:
    """Everything listed in the module's notes; returns the path of report.md."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not results:
        raise ValueError("write_report: no results")
    groups = _by_algorithm(results)
    rows = strategy_table(results)
    first = {alg: rs[0] for alg, rs in groups.items()}             # each strategy's first seed
    frames = [r["frame"] for r in next(iter(first.values()))["frames"]]

    # Fig. 3: mean over seeds per frame, min-max band.
    curves, bands = {}, {}
    for alg, rs in groups.items():
        e = np.stack([errors_of(r) for r in rs])
        curves[alg.upper()] = np.nanmean(e, axis=0)
        bands[alg.upper()] = (np.nanmin(e, axis=0), np.nanmax(e, axis=0))
    n_seeds = max(len(rs) for rs in groups.values())
    plots.error_curves(out / "error_curves.png", frames, curves, bands=bands,
                       title=f"Tracking error per frame (Eq. 9), mean over {n_seeds} seeds, band: min-max")
    # Fig. 4.
    plots.mean_error_bars(out / "mean_error.png",
                          [(r["algorithm"].upper(), r["error_weighted_mm"],
                            r["error_weighted_ci95_mm"] if math.isfinite(r["error_weighted_ci95_mm"]) else 0.0,
                            r["error_weighted_per_seed_mm"]) for r in rows],
                          title=f"Average tracking error (Eq. 9), 95% CI over {n_seeds} seeds")
    # Fig. 2.
    plots.likelihood_curves(out / "likelihood.png", frames, {alg.upper(): r for alg, r in first.items()})
    # Fig. 5: every strategy's first seed over the second camera (as the paper), around the hardest frame.
    from swarmtrack import overlay
    centre, shown = hardest_frames({(a, i): r for a, rs in groups.items() for i, r in enumerate(rs)})
    cam = 1 if len(seq.cameras) > 1 else 0
    index = {t: k for k, t in enumerate(frames)}
    images = []
    for alg, r in first.items():
        poses = poses_of(r)
        images.append([_crop_to_subject(seq, t, cam,
                                        overlay.view(seq, t, cam, [(poses[index[t]], overlay.COLOURS[alg])]),
                                        poses[index[t]]) for t in shown])
    plots.image_grid(out / "poses.png", images, [a.upper() for a in first], [f"frame {t}" for t in shown],
                     title=f"Tracked poses (colour) and ground truth (black), camera {cam + 1}, around frame {centre}")
    # Video and exports of the first seeds.
    video_algorithms = [a for a in (video_algorithms or ["apsopf"]) if a in first] or [next(iter(first))]
    video_path = None
    if video:
        bar = None
        if progress:
            import sys

            from tqdm import tqdm
            bar = tqdm(total=len(frames), desc="video", unit="frame", file=sys.stderr, leave=False)
        video_path = out / "overlay.mp4"
        overlay.write_video(video_path, seq, frames, {a: poses_of(first[a]) for a in video_algorithms},
                            progress=(lambda: bar.update(1)) if bar else None)
        if bar:
            bar.close()
    from swarmtrack import export
    for alg, r in first.items():
        export.write_bvh(out / "exports" / f"{alg}-seed{r['seed']}.bvh", seq.body, poses_of(r), fps=seq.fps)
        export.write_markers(out / "exports" / f"{alg}-seed{r['seed']}-markers", seq.body, poses_of(r),
                             frames=frames, truth=seq.ground_truth)

    summary = {"settings": settings or {}, "sequence": seq.name, "frames": [frames[0], frames[-1] + 1],
               "n_cameras": len(seq.cameras), "strategies": rows, "hardest_frame": centre,
               "machine": {"platform": platform.platform(), "python": platform.python_version()}}
    md = [f"# swarmtrack comparison: {seq.name}", "",
          f"{len(frames)} frames ({frames[0]}..{frames[-1]}), {len(seq.cameras)} views, "
          f"{_fmt(rows[0]['evaluations'], 0)} likelihood evaluations per frame, seeds "
          f"{', '.join(str(s) for s in rows[0]['seeds'])}. Error: mean 3D distance of the 15 markers; "
          "Eq. 9 weights every particle's error by its normalised likelihood (the paper's measure); the mean-pose "
          "error scores the weighted-mean pose. Confidence intervals: Student's t over the per-seed means. "
          "Frames per second: the tracker's step alone (getting the frame, i.e. reading or rendering its images, "
          f"and extracting its features: {_fmt(np.mean([r['feature_ms_per_frame'] for r in rows]))} ms per frame, "
          "excluded).", "",
          markdown_table(rows), "",
          f"Ordering by Eq. 9: {_ordering(rows)}. The paper (Brown data): APSOPF 40.0 < APF 49.3 < PSOPF 52.6 "
          "< PF 56.7 mm.", ""]
    if any(math.isfinite(r["best_below_truth_fraction"]) for r in rows):
        md += ["Frames where the best pose found has a lower likelihood than the ground truth (the search fell "
               "short; the paper's Fig. 2 shows the opposite case, an optimum away from the truth): " +
               ", ".join(f"{r['algorithm'].upper()} {100 * r['best_below_truth_fraction']:.0f}%" for r in rows) +
               ".", ""]
    seps = _separations(rows)
    if seps:
        md += ["Differences between strategies (Welch's t-test over seeds, Eq. 9):", ""]
        md += [f"- {a.upper()} - {b.upper()}: {d:+.1f} mm, p = {p:.3g}" for a, b, d, p in seps]
        md += [""]
    md += ["![error per frame](error_curves.png)", "", "![mean error](mean_error.png)", "",
           "![poses around the hardest frames](poses.png)", "", "![likelihood](likelihood.png)", ""]
    if video_path is not None:
        md += [f"Overlay video: [overlay.mp4](overlay.mp4) ({', '.join(a.upper() for a in video_algorithms)}, "
               "first seed; ground truth in black).", ""]
    md += ["Exports (first seed of each strategy): `exports/*.bvh` (BVH, y up, cm), `exports/*-markers.csv|npz`.", ""]
    for title, sweep, key, label, fname, logx in (
            ("Robustness to image noise", robustness, "noise", "noise level", "robustness.png", False),
            ("Budget curve", budget_curve, "budget", "evaluations / frame", "budget_curve.png", True)):
        if not sweep:
            continue
        values, table = sweep_table(sweep, key)
        plots.sweep_curves(out / fname, values, {a.upper(): (m, np.nan_to_num(ci)) for a, (m, s, ci) in table.items()},
                           xlabel=label, title=f"{title}: mean error (Eq. 9), 95% CI over seeds", logx=logx)
        md += [f"## {title}", "", "Mean error, Eq. 9 (mm) ± std over seeds (evaluations per frame, iterations):", "",
               _sweep_markdown(values, table, label, sweep, key), "", f"![{title}]({fname})", ""]
        summary[key + "_sweep"] = {"values": values,
                                   "mean_error_weighted_mm": {a: m.tolist() for a, (m, s, ci) in table.items()},
                                   "std_mm": {a: s.tolist() for a, (m, s, ci) in table.items()}}
    write_atomically(out / "summary.json", json.dumps(summary, indent=1, default=float) + "\n")
    write_atomically(out / "report.md", "\n".join(md))
    return out / "report.md"


def _crop_to_subject(seq, t, c, img, pose, margin=60):
    """The part of the image around the subject (truth and estimate), so Fig. 5's tiles show the body."""
    cam = seq.cameras[c]
    pts = [np.asarray(seq.body.joint_centres(np.asarray(pose)))]
    gt = seq.ground_truth
    if gt is not None and gt.poses is not None:
        pts.append(np.asarray(seq.body.joint_centres(gt.poses[t])))
    uv, front = cam.project(np.ascontiguousarray(np.concatenate(pts)))
    uv = uv[front]
    if len(uv) == 0:
        return img
    h, w = img.shape[:2]
    x0, y0 = np.clip(uv.min(axis=0) - margin, 0, [w - 1, h - 1]).astype(int)
    x1, y1 = np.clip(uv.max(axis=0) + margin, 1, [w, h]).astype(int)
    # A fixed aspect (3:4, portrait) so the grid's tiles line up.
    cx, cy, half_h = (x0 + x1) / 2, (y0 + y1) / 2, max(y1 - y0, (x1 - x0) * 4 / 3) / 2
    half_w = half_h * 3 / 4
    x0, x1 = int(max(0, cx - half_w)), int(min(w, cx + half_w))
    y0, y1 = int(max(0, cy - half_h)), int(min(h, cy + half_h))
    import cv2
    return cv2.resize(img[y0:y1, x0:x1], (180, 240), interpolation=cv2.INTER_AREA)
