"""End-to-end frames/s of the tracking loop on a data set folder against the tracker's own, one JSON line per
run.

  python bench/end_to_end.py FOLDER [--algorithm apsopf|all] [--sequential] [--seed 0] [--alone] [--rounds 1]

Runs `track_sequence` as `swarmtrack track` does (reading, feature extraction, tracking, scoring and the
resume log into a temporary folder; no plots or exports) and prints end_to_end_fps (frames / the loop's
wall time), tracker_fps (frames / the sum of the tracker's steps in the same run) and their ratio, and the
process's CPU ms per frame (every thread). --alone first steps a fresh tracker over the folder's frames
already read and extracted, as `swarmtrack bench` does (alone_fps, alone_cpu_ms_per_frame, and
alone_over_end_to_end, the bench's ratio). --rounds repeats both, alternating. --sequential reads and
extracts on the loop's thread (no ObservationPipeline). Only the package's public API is used, so one
command times any build: timings on a shared machine move by tens of percent, so alternate the builds or
settings being compared, in fresh processes, and compare medians (docs/performance.md).
"""
from __future__ import annotations

import argparse
import inspect
import json
import tempfile
import time
from pathlib import Path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--algorithm", default="apsopf", help="pf, apf, psopf, apsopf or all")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sequential", action="store_true", help="no helper thread (read_ahead=False)")
    ap.add_argument("--alone", action="store_true", help="also the tracker alone on the frames already extracted")
    ap.add_argument("--rounds", type=int, default=1, help="runs per algorithm, alternating (default 1)")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error(f"--rounds must be at least 1, got {args.rounds}")

    import swarmtrack as st
    from swarmtrack.tracking import track_sequence

    seq = st.datasets.load(args.folder)
    algorithms = ["pf", "apf", "psopf", "apsopf"] if args.algorithm == "all" else [args.algorithm]
    options = {}
    if "read_ahead" in inspect.signature(track_sequence).parameters:   # older builds have no helper thread
        options["read_ahead"] = not args.sequential
    observations = [seq.observation(t) for t in range(len(seq))] if args.alone else None
    with tempfile.TemporaryDirectory() as out:
        for r in range(args.rounds):
            for name in algorithms:
                row = {"algorithm": name, "round": r, "sequential": args.sequential}
                if observations is not None:
                    lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions())
                    tracker = st.make_tracker(name, lik, seq.motion_prior, seed=args.seed)
                    tracker.initialise(seq.initial_pose)
                    cpu = time.process_time()
                    steps = sum(tracker.step(o).seconds for o in observations)
                    row["alone_fps"] = len(observations) / steps
                    row["alone_cpu_ms_per_frame"] = 1e3 * (time.process_time() - cpu) / len(observations)
                start, cpu = time.perf_counter(), time.process_time()
                res = track_sequence(seq, name, seed=args.seed, out_dir=Path(out) / f"{name}-{r}", progress=False,
                                     plots=False, exports=False, **options)
                cpu, call = time.process_time() - cpu, time.perf_counter() - start
                n = res["n_frames"]
                row.update({"frames": n, "end_to_end_fps": n / res["wall_seconds"], "tracker_fps": res["tracker_fps"],
                            "cpu_ms_per_frame": 1e3 * cpu / n, "call_seconds": call, "package": st.__file__})
                row["tracker_over_end_to_end"] = row["tracker_fps"] / row["end_to_end_fps"]
                if observations is not None:
                    row["alone_over_end_to_end"] = row["alone_fps"] / row["end_to_end_fps"]
                print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
