"""Track one sequence with one search strategy, score every frame, and write the result directory.

Result directory (docs/data-formats.md#result-folders):

    result.json      {"format": "swarmtrack-result", "algorithm", "seed", "budget", "config", "frames": [...],
                      "mean_error_mm", "mean_error_weighted_mm", ...}; written last, atomically
    poses.txt        the weighted-mean pose of every tracked frame, Brown layout (31 numbers a line)
    best_poses.txt   the best particle of every frame
    progress.jsonl   the run's configuration, then one line per finished frame (the resume log)
    error.png, likelihood.png, markers.csv, markers.npz, motion.bvh   (see swarmtrack.report / .export)

Per frame: `error_mm` is the 15-marker error of the weighted-mean pose, `error_weighted_mm` the paper's
Eq. 9 (errors of all particles weighted by their normalised likelihoods), `error_best_mm` that of the best
particle; all NaN (null in JSON) with `has_truth: false` where the frame has no ground truth.

Resuming. The trackers are stochastic, but their random numbers are keyed by (seed, frame, particle,
iteration, draw), so a run is a deterministic function of its configuration. The tracker's internal state
between frames (particles, personal bests, velocities) is not exported, so an interrupted run resumes by
replaying: the finished frames are tracked again from the start with the same seed and checked against the
log (a mismatch is an error rather than a silently different result), then the run continues and appends.
What resuming saves is the log and everything already written; what it guarantees is that the completed
result equals an uninterrupted run's. A folder whose log holds another configuration is refused.
"""
from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from swarmtrack.read_ahead import ObservationPipeline
from swarmtrack.textfiles import write_atomically

ALGORITHMS = ("pf", "apf", "psopf", "apsopf")
RESULT_FORMAT = "swarmtrack-result"
RESULT_VERSION = 1
PROGRESS_FILE = "progress.jsonl"
RESULT_FILE = "result.json"
# Replayed frames must reproduce the logged mean pose to this (radians / mm); the core is deterministic,
# the slack only absorbs the JSON round trip.
REPLAY_ATOL = 1e-9


class ConfigMismatch(ValueError):
    """A results folder holds a run of another configuration."""


def check_algorithm(name) -> str:
    key = str(name).lower()
    if key not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r} (expected one of {', '.join(ALGORITHMS)})")
    return key


def frame_range(seq, frames):
    """frames: None (all), N (the first N) or (start, stop) -> (start, stop) within the sequence."""
    n = len(seq)
    if frames is None:
        start, stop = 0, n
    elif isinstance(frames, (int, np.integer)):
        start, stop = 0, int(frames)
    else:
        start, stop = (int(x) for x in frames)
    if not 0 <= start < stop <= n:
        raise ValueError(f"frames: asked for {start}..{stop - 1}, the sequence has frames 0..{n - 1}")
    return start, stop


def given_start_pose(seq, start):
    """The start pose when the sequence gives one (its initial pose, or the ground truth), else None."""
    if start == 0 and seq.initial_pose is not None:
        return np.asarray(seq.initial_pose, dtype=float)
    gt = seq.ground_truth
    return np.asarray(gt.poses[start], dtype=float) if gt is not None and gt.poses is not None else None


def initial_pose(seq, start):
    """The start pose: the sequence's initial pose for frame 0, else the ground-truth pose of the first frame,
    else one the sequence finds in that frame (a video project's global search)."""
    given = given_start_pose(seq, start)
    if given is not None:
        return given
    if seq.find_pose is not None:
        return np.asarray(seq.find_pose(start), dtype=float)
    raise ValueError(f"sequence {seq.name!r}: no initial pose for frame {start} (need InitialPose.txt or "
                     "ground-truth poses)")


def _jsonable(value):
    """Options and settings as JSON-comparable values."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if value is None or isinstance(value, (bool, int, str)):
        return value
    return repr(value)


def make_config(seq, algorithm, seed, budget, frames, options=None, likelihood_options=None, dataset=None,
                preset="default") -> dict:
    """What determines a run's result (thread count does not: results are identical for any). The options
    are the preset's resolved with the given ones on top, so a preset that changes is never read back from
    an old folder as if it were the same run."""
    from swarmtrack.presets import preset_likelihood, preset_options, with_floor
    start, stop = frame_range(seq, frames)
    algorithm = check_algorithm(algorithm)
    resolved = {**preset_options(preset, algorithm), **(options or {})}
    likelihood = with_floor(preset_likelihood(preset, likelihood_options), seq.body, given_start_pose(seq, start))
    return {"dataset": dataset if dataset is not None else seq.name, "sequence": seq.name,
            "n_cameras": len(seq.cameras), "algorithm": algorithm, "seed": int(seed),
            "budget": int(budget), "frames": [start, stop], "preset": preset, "options": _jsonable(resolved),
            "likelihood_options": _jsonable(likelihood), "result_version": RESULT_VERSION}


def config_differences(old: dict, new: dict) -> list:
    keys = sorted(set(old) | set(new))
    return [f"{k}: {old.get(k)!r} != {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]


def _nan_to_none(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def _none_to_nan(x):
    return float("nan") if x is None else float(x)


# ---------------------------------------------------------------------------------------------- the log

def _read_progress(path: Path):
    """(config, frame records) of a resume log; a torn last line (a kill mid-write) is dropped."""
    lines = path.read_text().splitlines()
    records = []
    config = None
    for i, line in enumerate(lines):
        try:
            item = json.loads(line)
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                break                      # the line being written when the run stopped
            raise ValueError(f"{path}: line {i + 1} is not JSON; the resume log is damaged") from None
        if i == 0:
            if "config" not in item:
                raise ValueError(f"{path}: not a swarmtrack resume log (no configuration on line 1)")
            config = item["config"]
        else:
            records.append(item)
    if config is None:
        raise ValueError(f"{path}: empty resume log")
    return config, records


class _Log:
    """Append-only log: each line is written whole and handed to the OS before the next frame starts, so a
    killed run loses nothing; it is forced to disk at most every SYNC_SECONDS (and at the end), so a crash of
    the machine loses at most that much, which resuming replays. (An fsync per frame cost 1-2 ms here, more
    than the tracker's frame.)"""

    SYNC_SECONDS = 1.0

    def __init__(self, path: Path, config: dict, records: list):
        self.path = path
        if not path.exists() or not records:
            # Start (or restart) the log atomically with only the configuration line.
            write_atomically(path, json.dumps({"config": config}) + "\n")
        else:
            # Rewrite the good lines atomically: drops a torn last line before appending after it.
            write_atomically(path, "".join(json.dumps(x) + "\n" for x in [{"config": config}] + records))
        self.f = open(path, "a")
        self.synced = time.monotonic()

    def append(self, record: dict):
        self.f.write(json.dumps(record) + "\n")
        self.f.flush()
        if time.monotonic() - self.synced >= self.SYNC_SECONDS:
            os.fsync(self.f.fileno())
            self.synced = time.monotonic()

    def close(self):
        self.f.flush()
        os.fsync(self.f.fileno())
        self.f.close()


# -------------------------------------------------------------------------------------------- one frame

def score_frame(body, est, gt, t):
    """(error of the mean pose, Eq. 9 weighted error, error of the best particle) of frame t, mm; NaNs without truth."""
    from swarmtrack.evaluation import marker_error, particle_errors, weighted_error
    if gt is None or not gt.valid[t]:
        return float("nan"), float("nan"), float("nan")
    truth = gt.markers[t]
    deltas = particle_errors(body, np.ascontiguousarray(est.particles), truth)
    weighted = weighted_error(np.asarray(est.weights), deltas)
    pair = body.markers(np.ascontiguousarray(np.stack([est.mean_pose, est.best_pose])))
    mean_err, best_err = marker_error(pair, truth)
    return float(mean_err), weighted, float(best_err)


def _frame_record(seq, lik, est, t, feature_seconds):
    gt = seq.ground_truth
    err_mean, err_w, err_best = score_frame(seq.body, est, gt, t)
    mean_pose = np.asarray(est.mean_pose, dtype=float)
    best_pose = np.asarray(est.best_pose, dtype=float)
    # Fig. 2: the likelihood of the truth against the best pose found (the observation is the tracker's frame).
    probe = [mean_pose]
    if gt is not None and gt.poses is not None:
        probe.append(np.asarray(gt.poses[t], dtype=float))
    ll = np.asarray(lik.evaluate(np.ascontiguousarray(np.stack(probe))))
    logliks = np.asarray(est.log_likelihoods, dtype=float)
    return {
        "frame": int(t), "source_frame": int(seq.frame_numbers[t]), "has_truth": bool(math.isfinite(err_mean)),
        "error_mm": _nan_to_none(err_mean), "error_weighted_mm": _nan_to_none(err_w),
        "error_best_mm": _nan_to_none(err_best),
        "iterations": int(est.iterations), "evaluations": int(est.evaluations),
        "computed_evaluations": int(est.computed_evaluations),
        "seconds": float(est.seconds), "likelihood_seconds": float(est.likelihood_seconds),
        "feature_seconds": float(feature_seconds), "ess": _nan_to_none(float(est.ess)),
        "loglik_best": _nan_to_none(float(getattr(est, "best_log_likelihood", np.max(logliks)))),
        "loglik_mean_pose": _nan_to_none(float(ll[0])),
        "loglik_truth": _nan_to_none(float(ll[1])) if len(ll) > 1 else None,
        "betas": [float(b) for b in getattr(est, "betas", [])],
        "survival_rates": [float(s) for s in getattr(est, "survival_rates", [])],
        "mean_pose": mean_pose.tolist(), "best_pose": best_pose.tolist(),
    }


# ------------------------------------------------------------------------------------------ the summary

def summarise(config: dict, records: list, extra=None) -> dict:
    """The result dict of a finished run (what result.json holds)."""
    def mean_of(key):
        v = np.array([_none_to_nan(r[key]) for r in records])
        v = v[np.isfinite(v)]
        return float(v.mean()) if len(v) else None

    def std_of(key):
        v = np.array([_none_to_nan(r[key]) for r in records])
        v = v[np.isfinite(v)]
        return float(v.std()) if len(v) else None

    seconds = sum(r["seconds"] for r in records)
    result = {
        "format": RESULT_FORMAT, "version": RESULT_VERSION,
        "algorithm": config["algorithm"], "seed": config["seed"], "budget": config["budget"],
        "dataset": config["dataset"], "config": config, "n_frames": len(records),
        "frames_scored": sum(1 for r in records if r["has_truth"]),
        "frames_without_truth": [r["frame"] for r in records if not r["has_truth"]],
        "mean_error_mm": mean_of("error_mm"), "std_error_mm": std_of("error_mm"),
        "mean_error_weighted_mm": mean_of("error_weighted_mm"), "mean_error_best_mm": mean_of("error_best_mm"),
        "max_error_mm": max((r["error_mm"] for r in records if r["error_mm"] is not None), default=None),
        "mean_iterations": float(np.mean([r["iterations"] for r in records])),
        "mean_evaluations": float(np.mean([r["evaluations"] for r in records])),
        "tracker_seconds": seconds, "tracker_fps": len(records) / seconds if seconds > 0 else None,
        "feature_seconds": sum(r["feature_seconds"] for r in records),
        "frames": records,
    }
    result.update(extra or {})
    return result


def load_result(path) -> dict:
    """result.json of a result directory (or the file itself)."""
    from swarmtrack.errors import FormatError
    path = Path(path)
    if path.is_dir():
        path = path / RESULT_FILE
    try:
        result = json.loads(path.read_text())
    except FileNotFoundError:
        raise FormatError(path, "no result file") from None
    except json.JSONDecodeError as exc:
        raise FormatError(path, f"not JSON: {exc}") from None
    if result.get("format") != RESULT_FORMAT:
        raise FormatError(path, "not a swarmtrack result file")
    return result


def poses_of(result, which="mean_pose") -> np.ndarray:
    """(T, 31) tracked poses of a result ("mean_pose" or "best_pose")."""
    return np.array([r[which] for r in result["frames"]], dtype=float)


def errors_of(result, key="error_weighted_mm") -> np.ndarray:
    return np.array([_none_to_nan(r[key]) for r in result["frames"]])


def write_result_dir(out_dir, result, seq=None, plots=True, exports=True) -> None:
    """poses.txt, best_poses.txt, plots and exports, then result.json last (its presence means 'complete')."""
    from swarmtrack.body import write_poses
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_poses(out / "poses.txt", poses_of(result, "mean_pose"))
    write_poses(out / "best_poses.txt", poses_of(result, "best_pose"))
    if plots:
        from swarmtrack import plots as P
        label = result["algorithm"].upper()
        frames = [r["frame"] for r in result["frames"]]
        P.error_curves(out / "error.png", frames, {label + " (Eq. 9)": errors_of(result),
                                                    label + " (mean pose)": errors_of(result, "error_mm")},
                       title=f"{label}, seed {result['seed']}: 3D error per frame")
        P.likelihood_curves(out / "likelihood.png", frames, {label: result})
    if exports and seq is not None:
        from swarmtrack import export
        poses = poses_of(result)
        export.write_bvh(out / "motion.bvh", seq.body, poses, fps=seq.fps)
        export.write_markers(out / "markers", seq.body, poses, frames=[r["frame"] for r in result["frames"]],
                             truth=seq.ground_truth)
    write_atomically(out / RESULT_FILE, json.dumps(result, indent=1) + "\n")


# ---------------------------------------------------------------------------------------------- the run

def _machine():
    return {"python": sys.version.split()[0], "platform": platform.platform(), "cpus": os.cpu_count()}


def _progress_bar(enabled, total, initial, desc):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, desc=desc, unit="frame", file=sys.stderr, leave=False,
                dynamic_ncols=True)


def track_sequence(seq, algorithm, seed=0, threads=0, budget=1000, out_dir=None, frames=None, progress=True,
                   likelihood_options=None, dataset=None, plots=True, exports=True, preset="default",
                   self_intersection_tolerance_mm=0.0, fix_initial=False, periodic_dofs=None, read_ahead=True,
                   extra=None, **options) -> dict:
    """Track seq with one strategy and return the result dict; with out_dir, write the result directory.

    algorithm: pf, apf, psopf or apsopf; budget: likelihood evaluations per frame; threads: likelihood
    threads (0: all cores); frames: None, N or (start, stop); preset: "default" or "paper"
    (swarmtrack.presets); options: more tracker options, on top of the preset's (st.make_tracker);
    likelihood_options: a dict of st.LikelihoodOptions fields; dataset: the data set's description for the
    configuration (default the sequence's name); self_intersection_tolerance_mm: how deep limbs may
    interpenetrate (swarmtrack.hard_prior); fix_initial: start from the nearest valid pose when the start
    pose fails the hard prior (result["initial_fix"] says by how much it moved); periodic_dofs: the DOFs
    that turn freely (BodyModel.with_periodic_dofs; None: the body's own, by default the heading);
    read_ahead: read and extract the next frame on a thread of its own while the loop scores and logs
    (swarmtrack.read_ahead; the result is the same either way); extra: more entries for result.json (what
    the data set's preparation found, say; not part of the configuration). An out_dir holding a finished
    run of the same configuration returns that result; one holding a partial run resumes it (see the
    module's notes).
    """
    import swarmtrack as st
    from swarmtrack.hard_prior import start_pose
    algorithm = check_algorithm(algorithm)
    start, stop = frame_range(seq, frames)
    config = make_config(seq, algorithm, seed, budget, (start, stop), options, likelihood_options, dataset, preset)
    hard = {k: v for k, v in (("self_intersection_tolerance_mm", float(self_intersection_tolerance_mm)),
                              ("fix_initial", bool(fix_initial))) if v}
    if hard:                       # only when set: earlier result folders keep their configuration
        config["hard_prior"] = hard
    if periodic_dofs is not None:
        periodic_dofs = sorted({int(d) for d in periodic_dofs})
        config["periodic_dofs"] = periodic_dofs
    done = []
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        if (out / RESULT_FILE).exists():
            old = load_result(out)
            diff = config_differences(old.get("config", {}), config)
            if diff:
                raise ConfigMismatch(f"{out} holds a finished run of another configuration ({'; '.join(diff)}); "
                                     "use another output folder")
            return old
        if (out / PROGRESS_FILE).exists():
            old_config, done = _read_progress(out / PROGRESS_FILE)
            diff = config_differences(old_config, config)
            if diff:
                raise ConfigMismatch(f"{out} holds a partial run of another configuration ({'; '.join(diff)}); "
                                     "use another output folder or delete it")
    if seq.motion_prior is None:
        raise ValueError(f"sequence {seq.name!r}: no motion prior (training data) to track with")

    lik_opts = st.LikelihoodOptions(**config["likelihood_options"], threads=int(threads))
    body = seq.body.with_self_intersection_tolerance(self_intersection_tolerance_mm) \
        if self_intersection_tolerance_mm else seq.body
    if periodic_dofs is not None:
        body = body.with_periodic_dofs(periodic_dofs)
    pose, initial_fix = start_pose(body, initial_pose(seq, start), fix=fix_initial,
                                   what=f"the start pose (frame {start}) of {seq.name!r}")
    lik = st.Likelihood(body, seq.cameras, lik_opts)
    tracker = st.make_tracker(algorithm, lik, seq.motion_prior, preset=preset, seed=int(seed), budget=int(budget),
                              **options)
    tracker.initialise(pose)

    log = _Log(out / PROGRESS_FILE, config, done) if out is not None else None
    records = list(done)
    bar = _progress_bar(progress, stop - start, 0, f"{algorithm} seed {seed}")
    wall = time.perf_counter()
    recycled = [st.Observation(), st.Observation()]  # two, alternating: the tracker holds the last one
    pipe = ObservationPipeline(seq, start, stop) if read_ahead else None
    # With a core the tracker leaves free, the next frame is read and extracted beside the step (the step
    # reads only its own frame); with every core busy, after it (work beside it would only take its cores).
    beside = lik.threads < (os.cpu_count() or 1)
    try:
        for t in range(start, stop):
            if pipe is not None:
                obs, feature_seconds = pipe.next()
                if beside:
                    pipe.stepped()
                est = tracker.step(obs)
                if not beside:
                    pipe.stepped()
            else:
                t0 = time.perf_counter()
                obs = seq.observation(t, out=recycled[t % 2])
                feature_seconds = time.perf_counter() - t0
                est = tracker.step(obs)
            rec = _frame_record(seq, lik, est, t, feature_seconds)
            k = t - start
            if k < len(done):
                # Replaying a logged frame: it must come out the same, else the resumed run would differ.
                if not np.allclose(rec["mean_pose"], done[k]["mean_pose"], rtol=0, atol=REPLAY_ATOL):
                    raise ConfigMismatch(f"{out}: cannot resume: frame {t} no longer reproduces the logged result "
                                         "(another build or options?); use another output folder")
            else:
                records.append(rec)
                if log is not None:
                    log.append(rec)
            if bar is not None:
                bar.update(1)
                if rec["error_weighted_mm"] is not None:
                    bar.set_postfix_str(f"{rec['error_weighted_mm']:.1f} mm", refresh=False)
    finally:
        if pipe is not None:
            pipe.close()
        if bar is not None:
            bar.close()
        if log is not None:
            log.close()
    result = summarise(config, records, {"threads": int(threads), "tracker_options": repr(tracker.options),
                                         "wall_seconds": time.perf_counter() - wall, "machine": _machine(),
                                         "resumed_from_frame": start + len(done) if done else None,
                                         "initial_fix": initial_fix, **(extra or {})})
    if out is not None:
        write_result_dir(out, result, seq, plots=plots, exports=exports)
    return result
