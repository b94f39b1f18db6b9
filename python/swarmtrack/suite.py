"""The accuracy suite: many kinds of frames, every tracker, many seeds, one table (issue #24).

Each suite sequence is generated once and written in the Brown/PARSEC layout (`export_brown`), then read
back from that folder, so every tracker (and PARSEC bodytrack, through bench/bodytrack_peer.py) sees the
same frames, the same foreground masks and the same prior: PoseParameters.txt holds the standard deviation
of the sequence's training motion, and nothing else about the motion reaches a tracker, as with real data.
The masks are made by differencing against the empty room (threshold 30 grey levels), so clothing close to
the background leaves holes and shadows come in, as in masks made that way from real video.

A cell (sequence, tracker, seed) is written atomically as cells/<sequence>/<tracker>-s<seed>.json holding
its configuration; an interrupted run resumes and skips finished cells, and a cell of another configuration
is refused. The errors are the 15-marker errors (mm) of the pose each tracker outputs (the weighted mean),
frame 0 (the given start pose) excluded.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from swarmtrack.textfiles import write_atomically

LOST_MM = 100.0          # a frame over this error counts as off the subject
LOST_RUN = 10            # this many such frames in a row: the tracker lost the subject
START_SLACK = 30         # frames a sequence may skip at its start to begin at a valid true pose
SUITE_VERSION = 1


def _clip(name):
    import pybullet_data
    root = Path(pybullet_data.getDataPath()) / "data" / "motions"
    path = root / name
    if not path.is_file():
        path = root / "walker" / name
    if not path.is_file():
        raise ValueError(f"motion clip {name!r}: not found in pybullet_data ({root})")
    return str(path)


@dataclass(frozen=True)
class SuiteSequence:
    name: str
    description: str
    motion: str = "walk-circle"     # "walk-circle" or a DeepMimic clip shipped with pybullet_data
    seed: int = 0
    noise: float = 1.0
    subject_variation: float = 1.0
    n_cameras: int = 4
    rig: dict = field(default_factory=dict)    # default_rig arguments (distance, target, size)

    def make(self, frames):
        from swarmtrack.synth import make_sequence
        from swarmtrack.synth.rig import default_rig
        width, height = self.rig.get("width", 644), self.rig.get("height", 488)
        rig = {k: v for k, v in self.rig.items() if k not in ("width", "height")}
        cameras = default_rig(self.n_cameras, width, height, **rig)
        motion = self.motion if self.motion == "walk-circle" else _clip(self.motion)
        return make_sequence(frames=frames, seed=self.seed, motion=motion, noise=self.noise, cameras=cameras,
                             subject_variation=self.subject_variation, name=self.name)


SEQUENCES = (
    SuiteSequence("walk", "the built-in walk in a circle, hard nuisances (the project's own frames)"),
    SuiteSequence("walk-camouflage", "another subject whose clothing nearly matches the room: masks with large "
                  "holes, strong clutter, sensor noise and flicker", seed=11, noise=1.6, subject_variation=2.0),
    SuiteSequence("walk-3cams", "three cameras, farther and higher, another subject", seed=5, noise=0.8,
                  n_cameras=3, rig={"distance": 5200.0, "target": (0.0, 0.0, 700.0)}),
    SuiteSequence("dm-walk", "DeepMimic walk (motion capture), retargeted", motion="humanoid3d_walk.txt",
                  seed=3, noise=0.8),
    SuiteSequence("dm-turn", "DeepMimic turn to the left", motion="turn_left0.txt", seed=4, noise=0.8),
    SuiteSequence("dm-run", "DeepMimic run: fast motion", motion="humanoid3d_run.txt", seed=77, noise=0.6),
    SuiteSequence("dm-jump", "DeepMimic jump", motion="humanoid3d_jump.txt", seed=8, noise=0.6),
    SuiteSequence("dm-kick", "DeepMimic kick", motion="humanoid3d_kick.txt", seed=9, noise=0.6),
)
BY_NAME = {s.name: s for s in SEQUENCES}
TRACKERS = ("pf", "apf", "psopf", "apsopf")


def sequence_named(name) -> SuiteSequence:
    if name not in BY_NAME:
        raise ValueError(f"suite sequence {name!r}: expected one of {', '.join(BY_NAME)}")
    return BY_NAME[name]


def prepare(spec: SuiteSequence, root, frames) -> Path:
    """The sequence's Brown folder under root (made once; a folder of another frame count is remade)."""
    import shutil

    from swarmtrack.body import BodyModel
    from swarmtrack.datasets.brown import export_brown
    folder = Path(root) / spec.name
    stamp = {"suite_version": SUITE_VERSION, "frames": int(frames), "spec": repr(spec)}
    stamp_file = folder / "suite.json"
    if stamp_file.is_file() and json.loads(stamp_file.read_text()) == stamp:
        return folder
    seq, start = spec.make(frames), 0
    if not seq.body.is_valid(np.ascontiguousarray(seq.ground_truth.poses[:1]))[0]:
        # The tracker starts from the first frame's true pose, so begin at the first frame whose true pose
        # passes the hard prior (a generated motion may begin with limbs touching).
        seq = spec.make(frames + START_SLACK)
        valid = np.flatnonzero(seq.body.is_valid(np.ascontiguousarray(seq.ground_truth.poses[:START_SLACK + 1])))
        if not len(valid):
            raise ValueError(f"suite sequence {spec.name}: no valid true pose in its first {START_SLACK + 1} frames")
        start = int(valid[0])
    seq.initial_pose = seq.ground_truth.poses[start].copy()
    # PoseParameters.txt carries the training motion's std: the only motion prior a tracker gets.
    b = seq.body
    seq.body = BodyModel(b.limbs, b.lengths, seq.motion_prior.std, b.lower, b.upper)
    tmp = folder.with_name(folder.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    export_brown(seq, tmp, frames=range(start, start + frames))
    write_atomically(tmp / "suite.json", json.dumps(stamp) + "\n")
    shutil.rmtree(folder, ignore_errors=True)
    tmp.rename(folder)
    return folder


def lost_run(errors, bound=LOST_MM) -> int:
    """The longest run of consecutive frames over bound."""
    best = run = 0
    for e in errors:
        run = run + 1 if e > bound else 0
        best = max(best, run)
    return best


def cell_stats(errors) -> dict:
    e = np.asarray(errors, dtype=float)
    return {"mean_mm": float(np.mean(e)), "over_100mm": float(np.mean(e > LOST_MM)), "lost_run": lost_run(e)}


def track_cell(seq, observations, algorithm, seed, budget, options, preset="default", likelihood=None) -> dict:
    """One tracker run over cached observations: the output pose's 15-marker error per frame (frame 0 out)."""
    import swarmtrack as st
    from swarmtrack.evaluation import marker_error
    from swarmtrack.presets import preset_likelihood, with_floor
    likelihood_options = with_floor(preset_likelihood(preset, likelihood), seq.body, seq.initial_pose)
    lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions(**likelihood_options))
    tracker = st.make_tracker(algorithm, lik, seq.motion_prior, preset=preset, seed=int(seed), budget=int(budget),
                              **options)
    tracker.initialise(np.ascontiguousarray(seq.initial_pose, dtype=float)[None, :])
    poses, seconds = [], 0.0
    for obs in observations[1:]:
        est = tracker.step(obs)
        poses.append(np.asarray(est.mean_pose))
        seconds += est.seconds
    poses = np.ascontiguousarray(poses)
    errors = marker_error(seq.body.markers(poses), seq.ground_truth.markers[1:len(observations)])
    return {"errors_mm": np.round(errors, 3).tolist(), "tracker_seconds": seconds, **cell_stats(errors)}


def cell_config(spec, frames, algorithm, seed, budget, preset, options, likelihood=None) -> dict:
    """What determines a cell's result: the sequence, the run, and the tracker's and the likelihood's
    resolved options."""
    from swarmtrack.presets import preset_likelihood, preset_options
    resolved = {**preset_options(preset, algorithm), **options}
    return {"sequence": spec.name, "spec": repr(spec), "frames": int(frames), "algorithm": algorithm, "seed": seed,
            "budget": int(budget), "preset": preset, "options": {k: repr(v) for k, v in sorted(resolved.items())},
            "likelihood": {k: repr(v) for k, v in sorted(preset_likelihood(preset, likelihood).items())},
            "suite_version": SUITE_VERSION}


def run_suite(out_dir, sequences=None, trackers=TRACKERS, seeds=5, frames=100, budget=1000, options=None,
              preset="default", data_dir=None, progress=print, held_out=0, likelihood=None, first_seed=1) -> dict:
    """Run every (sequence, tracker, seed) cell not yet written; return {"cells": ..., "table": ...}.

    preset: the trackers' settings (swarmtrack.presets); options: {tracker: {option: value}} on top;
    likelihood: st.LikelihoodOptions fields for every tracker, on top of the preset's;
    seeds: how many tracker seeds, first_seed .. first_seed + seeds - 1;
    held_out: when not 0, every sequence is made again with its seed plus held_out (another subject, room,
    motion variation and noise: frames no setting was chosen on), named e.g. "walk+1000"."""
    from swarmtrack.datasets import brown
    out = Path(out_dir)
    data = Path(data_dir) if data_dir is not None else out / "data"
    specs = [sequence_named(n) for n in sequences] if sequences else list(SEQUENCES)
    if held_out:
        specs = [replace(s, seed=s.seed + int(held_out), name=f"{s.name}+{int(held_out)}") for s in specs]
    options = options or {}
    cells = {}
    for spec in specs:
        folder = prepare(spec, data, frames)
        seq, observations = None, None
        for algorithm in trackers:
            opts = dict(options.get(algorithm, {}))
            for seed in range(int(first_seed), int(first_seed) + int(seeds)):
                path = out / "cells" / spec.name / f"{algorithm}-s{seed}.json"
                config = cell_config(spec, frames, algorithm, seed, budget, preset, opts, likelihood)
                if path.is_file():
                    cell = json.loads(path.read_text())
                    if cell.get("config") != config:
                        raise ValueError(f"{path}: a cell of another configuration; use another --out folder")
                    cells[(spec.name, algorithm, seed)] = cell
                    continue
                if seq is None:
                    seq = brown.load(folder, name=spec.name)
                    t0 = time.perf_counter()
                    observations = [seq.observation(t) for t in range(len(seq))]
                    progress(f"{spec.name}: {len(seq)} frames read in {time.perf_counter() - t0:.1f} s")
                cell = {"config": config,
                        **track_cell(seq, observations, algorithm, seed, budget, opts, preset, likelihood)}
                write_atomically(path, json.dumps(cell) + "\n")
                cells[(spec.name, algorithm, seed)] = cell
                progress(f"{spec.name} {algorithm} seed {seed}: {cell['mean_mm']:.1f} mm, "
                         f"{100 * cell['over_100mm']:.0f}% frames > 100 mm, lost run {cell['lost_run']}")
    return {"cells": cells, "table": summarise(cells)}


def summarise(cells, extra_rows=None) -> list:
    """One row per (sequence, tracker): mean and std over seeds of the run means, frames over 100 mm, the
    longest run of frames over 100 mm and how many seeds lost the subject (such a run of LOST_RUN frames).
    extra_rows: more cells {(sequence, name, seed): cell} (e.g. bodytrack)."""
    groups = {}
    for (name, algorithm, seed), cell in {**cells, **(extra_rows or {})}.items():
        groups.setdefault((name, algorithm), []).append(cell)
    rows = []
    for (name, algorithm), group in groups.items():
        means = np.array([c["mean_mm"] for c in group])
        rows.append({"sequence": name, "tracker": algorithm, "seeds": len(group), "mean_mm": float(means.mean()),
                     "std_mm": float(means.std(ddof=1)) if len(means) > 1 else 0.0,
                     "over_100mm": float(np.mean([c["over_100mm"] for c in group])),
                     "lost_run": int(max(c["lost_run"] for c in group)),
                     "seeds_lost": int(sum(c["lost_run"] >= LOST_RUN for c in group)),
                     "fps": float(np.mean([len(c["errors_mm"]) / c["tracker_seconds"] for c in group
                                           if c.get("tracker_seconds")] or [np.nan]))})
    return rows


def markdown(rows) -> str:
    """The table: one line per sequence, one column per tracker (mean ± std mm over seeds, % frames > 100 mm)."""
    sequences = list(dict.fromkeys(r["sequence"] for r in rows))
    trackers = list(dict.fromkeys(r["tracker"] for r in rows))
    at = {(r["sequence"], r["tracker"]): r for r in rows}
    lines = ["| sequence | " + " | ".join(t.upper() if t in TRACKERS else t for t in trackers) + " |",
             "|---|" + "---:|" * len(trackers)]
    for s in sequences:
        cells = []
        for t in trackers:
            r = at.get((s, t))
            spread = f" ± {r['std_mm']:.1f}" if r is not None and r["seeds"] > 1 else ""  # bodytrack: one run
            cells.append("" if r is None else f"{r['mean_mm']:.1f}{spread} ({100 * r['over_100mm']:.0f}%)")
        lines.append(f"| {s} | " + " | ".join(cells) + " |")
    means = []
    for t in trackers:
        v = [at[(s, t)]["mean_mm"] for s in sequences if (s, t) in at]
        means.append(f"{np.mean(v):.1f}" if len(v) == len(sequences) else "")
    lines.append("| **mean** | " + " | ".join(means) + " |")
    return "\n".join(lines) + "\n"


def plot(rows, path) -> None:
    """Grouped bars: mean error per sequence and tracker, std over seeds as error bars."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sequences = list(dict.fromkeys(r["sequence"] for r in rows))
    trackers = list(dict.fromkeys(r["tracker"] for r in rows))
    at = {(r["sequence"], r["tracker"]): r for r in rows}
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(sequences)), 4.0))
    width = 0.8 / len(trackers)
    for k, t in enumerate(trackers):
        x = np.arange(len(sequences)) + (k - (len(trackers) - 1) / 2) * width
        m = [at[(s, t)]["mean_mm"] if (s, t) in at else np.nan for s in sequences]
        e = [at[(s, t)]["std_mm"] if (s, t) in at else 0 for s in sequences]
        ax.bar(x, m, width, yerr=e, capsize=2, label=t.upper() if t in TRACKERS else t)
    ax.set_xticks(np.arange(len(sequences)), sequences, rotation=20, ha="right")
    ax.set_ylabel("mean 15-marker error (mm)")
    ax.axhline(LOST_MM, color="grey", lw=0.8, ls="--")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
