"""The accuracy suite (swarmtrack.suite): every sequence x tracker x seed at one budget, and PARSEC bodytrack
on the same exported folders when a binary is given (bench/bodytrack_peer.py says how to build it).

  python bench/accuracy_suite.py [--out suite-out] [--seeds 5] [--first-seed 1] [--frames 100] [--budget 1000]
         [--preset default|paper] [--sequences walk,dm-run] [--trackers pf,apf,psopf,apsopf]
         [--option TRACKER:KEY=VALUE] [--likelihood KEY=VALUE]
         [--bodytrack BIN] [--bodytrack-particles 200,4000]

Writes OUT/table.md (mean ± std over seeds of each run's mean 15-marker error, mm, and the share of frames
over 100 mm), OUT/table.json (also the longest run of frames over 100 mm), OUT/suite.png, one file per cell
under OUT/cells/ (an interrupted run resumes) and the exported sequences under OUT/data/. bodytrack is
deterministic (fixed seeds), so it has one run per sequence; its frame 0 is left out, as the trackers'.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from swarmtrack import suite  # noqa: E402
from swarmtrack.textfiles import write_atomically  # noqa: E402


def bodytrack_cells(binary, out, names, frames, particles, layers=5) -> dict:
    """{(sequence, "bodytrack NxL", 0): cell}, one bodytrack run per sequence, each written once."""
    import bodytrack_peer
    cells = {}
    for name in names:
        label = f"bodytrack {particles}x{layers}"
        path = out / "cells" / name / f"bodytrack-{particles}x{layers}.json"
        if not path.is_file():
            r = bodytrack_peer.score_bodytrack(binary, out / "data" / name, frames=frames, particles=particles,
                                               layers=layers)
            errors = r["errors_mm"][1:]  # frame 0, the given start pose, left out as for the trackers
            cell = {"errors_mm": errors, "tracker_seconds": None, **suite.cell_stats(errors)}
            write_atomically(path, json.dumps(cell) + "\n")
        cells[(name, label, 0)] = json.loads(path.read_text())
        print(f"{name} {label}: {cells[(name, label, 0)]['mean_mm']:.1f} mm", flush=True)
    return cells


def parse_options(items) -> dict:
    """["apf:layers=8", ...] -> {"apf": {"layers": 8}}."""
    from swarmtrack.cli.options import parse_value
    options = {}
    for item in items:
        tracker, _, setting = item.partition(":")
        key, sep, value = setting.partition("=")
        if tracker not in suite.TRACKERS or not sep or not key:
            raise ValueError(f"expected TRACKER:KEY=VALUE with TRACKER one of {', '.join(suite.TRACKERS)}, "
                             f"got {item!r}")
        options.setdefault(tracker, {})[key] = parse_value(value)
    return options


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="suite-out")
    ap.add_argument("--seeds", type=int, default=5, help="tracker seeds per cell row (default 5)")
    ap.add_argument("--first-seed", type=int, default=1, help="the first tracker seed (default 1)")
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--budget", type=int, default=1000)
    ap.add_argument("--preset", default="default", choices=("default", "paper"))
    ap.add_argument("--sequences", help=f"comma-separated (default all: {','.join(suite.BY_NAME)})")
    ap.add_argument("--trackers", default=",".join(suite.TRACKERS))
    ap.add_argument("--option", action="append", default=[], metavar="TRACKER:KEY=VALUE",
                    help="a tracker option on top of the preset (repeatable), e.g. apf:layers=8")
    ap.add_argument("--likelihood", action="append", default=[], metavar="KEY=VALUE",
                    help="a likelihood option for every tracker (repeatable), e.g. foreground_weight=0.5")
    ap.add_argument("--held-out", type=int, default=0, metavar="K",
                    help="make every sequence again with its seed plus K: frames no setting was chosen on")
    ap.add_argument("--bodytrack", help="path of a PARSEC bodytrack binary (its rows are skipped without one)")
    ap.add_argument("--bodytrack-particles", default="200", help="particles per layer of its runs (5 layers)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    try:
        options = parse_options(args.option)
    except ValueError as exc:
        print(f"accuracy_suite: --option: {exc}", file=sys.stderr)
        return 2
    from swarmtrack.cli import UserError
    from swarmtrack.cli.options import likelihood_options
    try:
        likelihood = likelihood_options(args.likelihood)
    except UserError as exc:
        print(f"accuracy_suite: {exc}", file=sys.stderr)
        return 2
    names = args.sequences.split(",") if args.sequences else list(suite.BY_NAME)
    data_names = [f"{n}+{args.held_out}" if args.held_out else n for n in names]
    try:
        result = suite.run_suite(out, sequences=names, trackers=args.trackers.split(","), seeds=args.seeds,
                                 frames=args.frames, budget=args.budget, preset=args.preset, options=options,
                                 held_out=args.held_out, likelihood=likelihood, first_seed=args.first_seed,
                                 progress=lambda s: print(s, flush=True))
    except (ValueError, TypeError) as exc:  # a bad sequence name, option or cell
        print(f"accuracy_suite: {exc}", file=sys.stderr)
        return 2
    extra = {}
    if args.bodytrack and Path(args.bodytrack).is_file():
        for particles in args.bodytrack_particles.split(","):
            extra.update(bodytrack_cells(args.bodytrack, out, data_names, args.frames, int(particles)))
    else:
        print("accuracy_suite: no --bodytrack binary given, so the bodytrack rows are skipped (build it as "
              "bench/bodytrack_peer.py explains)", file=sys.stderr)
    rows = suite.summarise(result["cells"], extra)
    table = suite.markdown(rows)
    given = "".join(f", {k}={v}" for k, v in likelihood.items())
    seeds = f"seeds {args.first_seed}-{args.first_seed + args.seeds - 1}"
    write_atomically(out / "table.md", f"preset {args.preset}{given}, {args.budget} evaluations per frame, "
                     f"{args.frames} frames, {seeds}, held out {args.held_out}\n\n" + table)
    write_atomically(out / "table.json", json.dumps(rows, indent=1) + "\n")
    suite.plot(rows, out / "suite.png")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
