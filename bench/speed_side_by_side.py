"""Each tracker's frames/s in the installed swarmtrack against another build of swarmtrack, side by side in one run.

    python bench/speed_side_by_side.py --baseline /path/to/other/checkout/python [--rounds 4] [--json out.json]
                                       [--brown FOLDER ...]

The baseline is a `python/` folder of another checkout whose compiled module `swarmtrack/_core*.so` sits
inside it (build it with CMake, Release, and copy the module there). The two builds run
`swarmtrack.benchmark.run` (its tracker part: the default setting, each tracker's median frame over
`--frames` frames, features included, on 1 and 2 threads) in turn, `--rounds` times, each in a fresh
process, so that a change in the machine's load moves both; the figures are the medians over the rounds,
and the ratio is the installed build's over the baseline's. Each build runs with its own defaults (its preset
"default" where it has presets); `--preset paper` runs the installed build at the paper's settings instead,
which is what a build from before the presets ran by default: the same work, so the ratio is the code's.

With --brown, each build instead tracks each Brown-layout folder given (its frames and masks read once,
before the timing), from its first frame's ground truth, seed 1: the median frame over the sequence,
and the evaluations the tracker used per frame (the paper's APSOPF stops early), on 1 and 2 threads.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

TRACKERS = ("pf", "apf", "psopf", "apsopf")

# Runs inside the build under test: only the keyword arguments that build's benchmark knows.
_CHILD = """
import inspect, json, sys
import swarmtrack
from swarmtrack import benchmark
wanted = dict(repeats=3, frames=int(sys.argv[1]), numpy_poses=20, with_binary=False, end_to_end_frames=0)
if sys.argv[2] != "default":
    wanted["preset"] = sys.argv[2]
known = inspect.signature(benchmark.run).parameters
result = benchmark.run(**{k: v for k, v in wanted.items() if k in known})
json.dump({"module": swarmtrack._core.__file__, "trackers": result["trackers"]}, sys.stdout)
"""

# The same, tracking Brown folders (argv[1]: a JSON list of folders).
_CHILD_BROWN = """
import json, sys, time
import numpy as np
import swarmtrack as st
from swarmtrack.datasets import brown
preset = sys.argv[2]
try:
    from swarmtrack import presets
    likelihood, by_preset = presets.preset_likelihood(preset), {"preset": preset}
except ImportError:  # a build from before the presets: the paper's settings
    presets, likelihood, by_preset = None, {}, {}
result = {}
for folder in json.loads(sys.argv[1]):
    seq = brown.load(folder)
    if hasattr(presets, "with_floor"):  # the floor term's floor from the start pose, as track_sequence
        likelihood = presets.with_floor(presets.preset_likelihood(preset), seq.body, seq.initial_pose)
    obs = [seq.observation(t) for t in range(len(seq))]
    for name in ("pf", "apf", "psopf", "apsopf"):
        row = result.setdefault(name, {})
        for threads in (1, 2):
            lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions(**likelihood, threads=threads))
            tracker = st.make_tracker(name, lik, seq.motion_prior, seed=1, **by_preset)
            tracker.initialise(seq.initial_pose)
            seconds, evaluations = [], []
            for o in obs[1:]:
                t = time.perf_counter()
                est = tracker.step(o)
                seconds.append(time.perf_counter() - t)
                evaluations.append(est.evaluations)
            row[f"{folder}:fps_threads_{threads}"] = 1.0 / float(np.median(seconds))
            row[f"{folder}:evaluations_threads_{threads}"] = float(np.mean(evaluations))
json.dump({"module": st._core.__file__, "trackers": result}, sys.stdout)
"""

# An editable install of swarmtrack redirects every `import swarmtrack` to its own checkout; this drops
# that redirect in the child so that PYTHONPATH decides which build is imported.
_NO_EDITABLE_REDIRECT = (
    "import sys\n"
    "sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != 'ScikitBuildRedirectingFinder']\n")


def run_build(python_dir: Path | None, frames: int, site: Path, brown_folders=None, preset="default") -> dict:
    """One benchmark run of the baseline in python_dir (at its own defaults), or (None) of the swarmtrack
    this Python imports, at preset."""
    env = dict(os.environ)
    if python_dir is not None:
        env["PYTHONPATH"] = f"{site}{os.pathsep}{python_dir}"
        preset = "default"
    child = [_CHILD_BROWN, json.dumps([str(f) for f in brown_folders])] if brown_folders else [_CHILD, str(frames)]
    child.append(preset)
    out = subprocess.run([sys.executable, "-c", *child], env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"speed_side_by_side: the build in {python_dir or 'this checkout'} failed:\n"
                         f"{out.stderr.strip()}")
    result = json.loads(out.stdout)
    if python_dir is not None and not Path(result["module"]).resolve().is_relative_to(python_dir.resolve()):
        raise SystemExit(f"speed_side_by_side: --baseline {python_dir} imported {result['module']}, not its own "
                         "module; copy the compiled swarmtrack/_core*.so into that folder")
    return result["trackers"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, type=Path,
                    help="the other build's python/ folder, holding swarmtrack/ with its compiled _core module")
    ap.add_argument("--rounds", type=int, default=4, help="alternations of the two builds (default 4)")
    ap.add_argument("--frames", type=int, default=40, help="frames per tracker timing (default 40)")
    ap.add_argument("--json", type=Path, help="write the per-round figures and the medians here")
    ap.add_argument("--brown", type=Path, nargs="+", metavar="FOLDER",
                    help="track these Brown-layout folders instead of the benchmark scene")
    ap.add_argument("--preset", choices=("default", "paper"), default="default",
                    help="the installed build's settings (the baseline always runs its own defaults)")
    args = ap.parse_args(argv)
    if not list((args.baseline / "swarmtrack").glob("_core*.so")):
        ap.error(f"--baseline {args.baseline}: no swarmtrack/_core*.so in it; build that checkout with CMake "
                 "and copy the module into its python/swarmtrack/")
    for folder in args.brown or []:
        if not (folder / "CALIB").is_dir():
            ap.error(f"--brown {folder}: not a Brown-layout folder (no CALIB/ in it); give a folder that "
                     "`swarmtrack check` accepts, e.g. one of bench/accuracy_suite.py's OUT/data/*")
    builds = {"baseline": args.baseline, "this": None}  # this: the installed swarmtrack (`make install`)
    rounds = {name: [] for name in builds}
    with tempfile.TemporaryDirectory() as site:
        (Path(site) / "sitecustomize.py").write_text(_NO_EDITABLE_REDIRECT)
        for r in range(args.rounds):
            for name, folder in builds.items():
                rounds[name].append(run_build(folder, args.frames, Path(site), args.brown, args.preset))
                print(f"round {r + 1}/{args.rounds}: {name} done", file=sys.stderr)
    table = brown_table(rounds, args.brown) if args.brown else scene_table(rounds)
    if args.json:
        record = {"baseline": str(args.baseline), "preset": args.preset, "rounds": rounds, "medians": table}
        args.json.write_text(json.dumps(record, indent=1))
    return 0


def scene_table(rounds: dict) -> dict:
    table = {}
    print("| tracker | threads | baseline frames/s | this frames/s | this / baseline |")
    print("|---|---:|---:|---:|---:|")
    for t in TRACKERS:
        for threads in (1, 2):
            key = f"fps_threads_{threads}"
            old = float(np.median([x[t][key] for x in rounds["baseline"]]))
            new = float(np.median([x[t][key] for x in rounds["this"]]))
            table[f"{t}_threads_{threads}"] = {"baseline": old, "this": new, "ratio": new / old}
            print(f"| {t.upper()} | {threads} | {old:.0f} | {new:.0f} | {new / old:.3f} |")
    return table


def brown_table(rounds: dict, folders) -> dict:
    table = {}
    print("| folder | tracker | threads | baseline frames/s (evaluations) | this frames/s (evaluations) "
          "| frames/s ratio | evaluations/s ratio |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for folder in folders:
        for t in TRACKERS:
            for threads in (1, 2):
                fps, ev = (f"{folder}:fps_threads_{threads}", f"{folder}:evaluations_threads_{threads}")
                old, new = ({k: float(np.median([x[t][k] for x in rounds[b]])) for k in (fps, ev)}
                            for b in ("baseline", "this"))
                ratio, per_evaluation = new[fps] / old[fps], new[fps] * new[ev] / (old[fps] * old[ev])
                table[f"{folder.name}:{t}_threads_{threads}"] = {"baseline": old, "this": new, "ratio": ratio,
                                                                 "evaluations_ratio": per_evaluation}
                print(f"| {folder.name} | {t.upper()} | {threads} | {old[fps]:.0f} ({old[ev]:.0f}) "
                      f"| {new[fps]:.0f} ({new[ev]:.0f}) | {ratio:.3f} | {per_evaluation:.3f} |")
    return table


if __name__ == "__main__":
    sys.exit(main())
