"""`swarmtrack compare`: every (strategy x seed) cell at an equal budget, then the report."""
from __future__ import annotations

import sys
import time

from swarmtrack.cli import UserError
from swarmtrack.cli import options as O

DEFAULTS = {"algorithms": ["pf", "apf", "psopf", "apsopf"], "seeds": 5, "executor": "local", "out": None,
            "budget": 1000, "frames": None, "option": {}, "workers": None, "threads": None, "noise_levels": None,
            "budgets": None, "video": True, "quiet": False, "preset": "default",
            "subject": None, "action": None, "trial": None, "partition": None, "cameras": None,
            "scale": None, "shape": None, "initial_pose": None, "person_masks": None,
            "keypoints": None}

EPILOG = """\
DATASET: a data set folder (see `swarmtrack track --help`) or synthetic[:KEY=VALUE,...].

REPORT_DIR receives cells/ALGORITHM-seedS/ (one result.json + poses.txt per cell, written atomically when the
cell finishes) and the report: report.md (the table: mean error over seeds, its standard deviation and 95%
confidence interval, average iterations, evaluations and frames per second per strategy), summary.json,
error_curves.png (paper Fig. 3), mean_error.png (Fig. 4), poses.png (Fig. 5), likelihood.png (Fig. 2),
overlay.mp4 and exports/ (BVH, marker CSV/NPZ). Rerunning the same command skips the finished cells, so an
interrupted sweep resumes; a folder holding another configuration is refused before anything runs.

--noise-levels (synthetic data only) adds the robustness experiment: the comparison on the sequence re-rendered
at each nuisance level (0 clean .. 1 hard .. 2), in cells/noise-LEVEL/. --budgets adds the budget curve: the
comparison at each number of evaluations per frame, in cells/budget-N/.

Executors: local (a process pool of min(cells, cores) workers with cores // workers likelihood threads each),
dask (a local Dask cluster), dask:tcp://HOST:PORT (an existing scheduler; workers need swarmtrack and, for a
data set folder, the data at the same path). Results are identical whichever executor ran them.

examples:
  swarmtrack compare synthetic:frames=100 --seeds 5 --out reports/walk
  swarmtrack compare data/walk --algorithms apf,apsopf --seeds 10 --executor dask --out reports/walk-dask
  swarmtrack compare synthetic:frames=40 --seeds 3 --noise-levels 0,0.5,1,1.5 --budgets 250,1000,4000 \
--out reports/sweeps
"""


def add_parser(sub):
    p = sub.add_parser("compare", help="compare the strategies over seeds and write the report",
                       description="Run every (strategy x seed) cell at an equal likelihood budget, on a local "
                                   "process pool or a Dask cluster, and write the comparison report.",
                       epilog=EPILOG, formatter_class=O.RAW)
    p.add_argument("dataset", metavar="DATASET", help="data set folder or synthetic[:KEY=VALUE,...]")
    add_sweep_arguments(p)
    p.add_argument("--out", "-o", metavar="REPORT_DIR", help="report folder (required)")
    O.common_arguments(p)
    O.add_dataset_options(p)
    return p


def add_sweep_arguments(p, seeds_default=5):
    p.add_argument("--algorithms", nargs="+", metavar="NAME",
                   help="strategies, space- or comma-separated (default: pf apf psopf apsopf)")
    p.add_argument("--seeds", metavar="K|S1,S2,...",
                   help=f"number of seeds (0..K-1) or a list of seeds (default {seeds_default})")
    p.add_argument("--executor", metavar="local|dask|dask:ADDRESS",
                   help="where cells run (default local); see below")
    p.add_argument("--workers", type=int, metavar="N", help="parallel cells (default: the number of cores)")
    p.add_argument("--threads", type=int, metavar="T",
                   help="likelihood threads per cell (default: cores // workers, so cores are not oversubscribed)")
    p.add_argument("--noise-levels", metavar="L1,L2,...", help="also run the robustness experiment at these levels")
    p.add_argument("--budgets", metavar="N1,N2,...",
                   help="also run the budget curve at these evaluations per frame (e.g. 250,500,1000,2000,4000)")
    p.add_argument("--no-video", dest="video", action="store_false", default=None, help="skip overlay.mp4")


def parse_seeds(value):
    if isinstance(value, int):
        return O.whole_number("seeds", value)
    if isinstance(value, (list, tuple)):
        return [int(v) for v in value]
    text = str(value)
    if "," in text:
        return O.parse_list(text, int, "--seeds")
    return O.whole_number("seeds", text)


def sweep_settings(s):
    """The compare() arguments shared by `compare` and `demo`, validated."""
    from swarmtrack.experiments import parse_executor
    from swarmtrack.tracking import check_algorithm
    algorithms = [check_algorithm(a) for a in O.parse_list(s["algorithms"], str, "--algorithms")]
    if not algorithms:
        raise UserError("--algorithms: give at least one strategy")
    parse_executor(s["executor"])
    workers = O.whole_number("workers", s["workers"]) if s["workers"] is not None else None
    threads = O.whole_number("threads", s["threads"]) if s["threads"] is not None else None
    noise = O.parse_list(s["noise_levels"], float, "--noise-levels")
    budgets = [O.whole_number("budgets", b) for b in O.parse_list(s["budgets"], int, "--budgets") or []] or None
    return dict(algorithms=algorithms, seeds=parse_seeds(s["seeds"]), executor=s["executor"],
                budget=O.whole_number("budget", s["budget"]), frames=O.parse_frames(s["frames"]), workers=workers,
                threads=threads, noise_levels=noise, budgets=budgets,
                options=O.tracker_options(s["option"], algorithms), video=bool(s["video"]), progress=not s["quiet"],
                preset=s["preset"])


def run_and_print(dataset, out, settings, load_options=None):
    from swarmtrack.experiments import compare
    from swarmtrack.report import strategy_table
    start = time.perf_counter()
    result = compare(dataset, out_dir=out, load_options=load_options, **settings)
    if settings["progress"]:
        for row in strategy_table(result["comparison"]):
            print(f"{row['algorithm']:>7}: {row['error_weighted_mm']:6.1f} mm (Eq. 9) "
                  f"+- {row['error_weighted_std_mm']:.1f} "
                  f"over {row['n_seeds']} seeds, {row['iterations']:.1f} iterations, {row['fps']:.1f} frames/s",
                  file=sys.stdout)
        print(f"wrote {result['report']} ({time.perf_counter() - start:.0f} s)", file=sys.stdout)
    return 0


def run(args):
    s = O.resolve(args, "compare", DEFAULTS)
    if not s["out"]:
        raise UserError("--out REPORT_DIR is required")
    settings = sweep_settings(s)
    load_options = O.load_options(s)
    O.check_dataset(args.dataset, load_options)
    return run_and_print(args.dataset, s["out"], settings, load_options)
