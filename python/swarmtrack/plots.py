"""The figures (matplotlib, Agg): error curves (paper Fig. 3), mean errors with confidence intervals (Fig. 4),
poses over camera views (Fig. 5), likelihood of the truth against the best pose found (Fig. 2), and the
sweep curves (error against noise level or evaluations per frame). Each function writes one PNG atomically.
"""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from swarmtrack.overlay import COLOURS  # noqa: E402


def colour(label):
    rgb = COLOURS.get(str(label).split()[0].lower())
    return None if rgb is None else tuple(v / 255 for v in rgb)


def _save(fig, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def error_curves(path, frames, curves, title="3D error per frame", bands=None, ylabel="error (mm)"):
    """curves: {label: (T,) errors}; bands: {label: ((T,) low, (T,) high)} shaded (e.g. min/max over seeds)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, y in curves.items():
        c = colour(label)
        ax.plot(frames, y, label=label, color=c, lw=1.5)
        if bands and label in bands:
            lo, hi = bands[label]
            ax.fill_between(frames, lo, hi, color=c, alpha=0.15, lw=0)
    ax.set_xlabel("frame")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def mean_error_bars(path, rows, title="Average tracking error", ylabel="mean error (mm)"):
    """rows: [(label, mean, ci_half_width, per-seed values)]: bars with the interval and the seeds as dots."""
    fig, ax = plt.subplots(figsize=(6, 4))
    x = np.arange(len(rows))
    for i, (label, mean, ci, values) in enumerate(rows):
        ax.bar(i, mean, yerr=ci, color=colour(label), capsize=6, alpha=0.85)
        v = np.asarray(values, dtype=float)
        ax.plot(np.full(len(v), i) + np.linspace(-0.15, 0.15, len(v)), v, "k.", ms=4)
        ax.text(i, mean + (ci if np.isfinite(ci) else 0), f"{mean:.1f}", ha="center", va="bottom", fontsize=9)
    ax.set_xticks(x, [r[0] for r in rows])
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)


def likelihood_curves(path, frames, results, title="Log-likelihood of the ground truth and of the best pose found"):
    """results: {label: result dict}; the truth's curve is drawn once (it is the same for every strategy)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    truth_drawn = False
    for label, result in results.items():
        recs = result["frames"]
        best = np.array([np.nan if r["loglik_best"] is None else r["loglik_best"] for r in recs])
        ax.plot(frames, best, label=f"best pose found ({label})", color=colour(label), lw=1.2)
        if not truth_drawn and any(r.get("loglik_truth") is not None for r in recs):
            truth = np.array([np.nan if r.get("loglik_truth") is None else r["loglik_truth"] for r in recs])
            ax.plot(frames, truth, label="ground truth", color="k", lw=1.8, ls="--")
            truth_drawn = True
    ax.set_xlabel("frame")
    ax.set_ylabel("log-likelihood  (-sum over cameras of w_e + w_s)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def sweep_curves(path, x, curves, xlabel, title, logx=False):
    """curves: {label: ((k,) mean, (k,) ci half-width)} over the sweep values x."""
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for label, (mean, ci) in curves.items():
        ax.errorbar(x, mean, yerr=ci, label=label, color=colour(label), marker="o", capsize=4, lw=1.5)
    if logx:
        ax.set_xscale("log", base=2)
        ax.set_xticks(x, [str(v) for v in x])
    ax.set_xlabel(xlabel)
    ax.set_ylabel("mean error, Eq. 9 (mm)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def image_grid(path, images, row_labels, col_labels, title=None):
    """A grid of RGB images (rows x columns) with labels, e.g. Fig. 5's strategies x frames."""
    n_rows, n_cols = len(images), len(images[0])
    h, w = images[0][0].shape[:2]
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(2.2 * n_cols * w / h, 2.2 * n_rows), squeeze=False)
    for i in range(n_rows):
        for j in range(n_cols):
            ax = axes[i][j]
            ax.imshow(images[i][j])
            ax.set_xticks([])
            ax.set_yticks([])
            if j == 0:
                ax.set_ylabel(row_labels[i], color=colour(row_labels[i]) or "k", fontsize=10)
            if i == 0:
                ax.set_title(col_labels[j], fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(wspace=0.02, hspace=0.04)
    return _save(fig, path)
