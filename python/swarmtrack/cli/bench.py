"""`swarmtrack bench`: likelihood and tracker throughput, the C++ core against the NumPy reference."""
from __future__ import annotations

import json
import sys

from swarmtrack.textfiles import write_atomically


def add_parser(sub):
    p = sub.add_parser("bench", help="likelihood and tracker throughput, C++ against the NumPy reference",
                       description="Time feature extraction, the likelihood (C++ on 1 and 2 threads, NumPy "
                                   "reference) and the four trackers at 1000 evaluations per frame on a synthetic "
                                   "4-camera 644x488 frame, then each tracker alone against swarmtrack track's "
                                   "loop end to end on that frame written as a Brown folder on disk; print a "
                                   "summary, write medians as JSON.")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON to FILE")
    p.add_argument("--repeats", type=int, default=15, help="repeats per timing; medians are reported (default 15)")
    p.add_argument("--frames", type=int, default=20, help="frames per tracker timing (default 20)")
    p.add_argument("--no-binary", action="store_true", help="do not run the standalone C++ benchmark binary")
    p.add_argument("--end-to-end-frames", type=int, default=60, metavar="N",
                   help="frames of the Brown folder written for the end-to-end timing (0: skip it; default 60)")
    p.add_argument("--end-to-end-rounds", type=int, default=3, metavar="N",
                   help="tracker-only and end-to-end runs alternated N times per tracker; medians (default 3)")
    p.add_argument("--preset", choices=("default", "paper"), default="default",
                   help="the trackers' settings (swarmtrack.presets; default: default)")
    return p


def run(args):
    from swarmtrack import benchmark

    if args.repeats < 1 or args.frames < 1:
        raise ValueError("--repeats and --frames must be positive")
    if args.end_to_end_frames < 0 or args.end_to_end_frames == 1:
        raise ValueError("--end-to-end-frames must be 0 (skip) or at least 2")
    if args.end_to_end_rounds < 1:
        raise ValueError(f"--end-to-end-rounds must be at least 1, got {args.end_to_end_rounds}")
    r = benchmark.run(repeats=args.repeats, frames=args.frames, with_binary=not args.no_binary, preset=args.preset,
                      end_to_end_frames=args.end_to_end_frames, end_to_end_rounds=args.end_to_end_rounds,
                      progress=lambda m: print(f"bench: {m}", file=sys.stderr))
    lik = r["likelihood"]
    print(f"features (4 views): {r['features_ms_per_frame']:.2f} ms per frame on 1 thread, "
          f"{r['features_ms_per_frame_threads_2']:.2f} on 2")
    print(f"likelihood: {lik['cpp_threads_1_evals_per_s']:,.0f} evals/s on 1 thread, "
          f"{lik['cpp_threads_2_evals_per_s']:,.0f} on 2 (x{lik['threads_2_over_1']:.2f}); NumPy reference "
          f"{lik['numpy_evals_per_s']:,.0f} evals/s (C++ 1 thread x{lik['cpp_over_numpy_threads_1']:.0f}); "
          f"{lik['us_per_evaluation_per_core']:.1f} us per evaluation, {lik['samples_per_evaluation']:.0f} samples; "
          f"the preset's likelihood {lik['preset_us_per_evaluation_per_core']:.2f} us "
          f"(x{lik['preset_over_paper']:.2f})")
    for name, t in r["trackers"].items():
        print(f"{name:7s} {t['fps_threads_1']:6.1f} fps on 1 thread, {t['fps_threads_2']:6.1f} on 2; search overhead "
              f"{100 * t['search_overhead_threads_1']:.1f}% / {100 * t['search_overhead_threads_2']:.1f}% of a frame "
              f"(medians over frames)")
    labels = {"end_to_end": "every core", "end_to_end_one_thread": "one tracker thread, reading beside it"}
    for key, threads in labels.items():
        e2e = r.get(key)
        if not e2e:
            continue
        print(f"end to end ({e2e['frames']} frames of a {e2e['source']}; {threads}; medians of "
              f"{e2e.get('rounds', 1)} alternating rounds): tracker-only / end-to-end frames/s, CPU ms per frame")
        for name in ("pf", "apf", "psopf", "apsopf"):
            t = e2e[name]
            print(f"{name:7s} {t['tracker_fps']:6.1f} / {t['end_to_end_fps']:6.1f} fps "
                  f"(x{t['tracker_over_end_to_end']:.2f}); CPU {t['tracker_cpu_ms_per_frame']:.2f} / "
                  f"{t['end_to_end_cpu_ms_per_frame']:.2f} ms")
    if args.json:
        write_atomically(args.json, json.dumps(r, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0
