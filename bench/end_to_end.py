"""End-to-end frames/s of the tracking loop on a data set folder against the tracker's own, one JSON line per
run.

  python bench/end_to_end.py FOLDER [--algorithm apsopf|all] [--sequential] [--seed 0] [--alone] [--rounds 1]
                             [--fifo]

Runs `track_sequence` as `swarmtrack track` does (reading, feature extraction, tracking, scoring and the
resume log into a temporary folder; no plots or exports) and prints end_to_end_fps (frames / the loop's
wall time), tracker_fps (frames / the sum of the tracker's steps in the same run) and their ratio, and the
process's CPU ms per frame (every thread). --alone first steps a fresh tracker over the folder's frames
already read and extracted, as `swarmtrack bench` does (alone_fps, alone_cpu_ms_per_frame, and
alone_over_end_to_end, the bench's ratio). --rounds repeats both, alternating. --sequential reads and
extracts on the loop's thread (no ObservationPipeline). --fifo runs each timed loop, and only those, with
every thread of the process at SCHED_FIFO priority 1 (needs root or CAP_SYS_NICE), after a 1.1 s sleep so
that the kernel's real-time throttling (950 ms a second) never falls inside one: on a machine shared with
other work this stands in for a quiet one, as the other processes cannot take a core from the loop's
threads (they still share the memory bus). Only the package's public API is used, so one
command times any build: timings on a shared machine move by tens of percent, so alternate the builds or
settings being compared, in fresh processes, and compare medians (docs/performance.md).
"""
from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import os
import tempfile
import time
from pathlib import Path


def _policy(fifo):
    """Every thread of this process to SCHED_FIFO 1 (fifo) or back to SCHED_OTHER."""
    for tid in os.listdir("/proc/self/task"):
        with contextlib.suppress(ProcessLookupError):   # a thread that has just ended
            os.sched_setscheduler(int(tid), os.SCHED_FIFO if fifo else os.SCHED_OTHER,
                                  os.sched_param(1 if fifo else 0))


@contextlib.contextmanager
def _timed_loop(fifo):
    if fifo:
        time.sleep(1.1)         # a fresh real-time period: no throttling inside the loop
        _policy(True)
    try:
        yield
    finally:
        if fifo:
            _policy(False)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--algorithm", default="apsopf", help="pf, apf, psopf, apsopf or all")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sequential", action="store_true", help="no helper thread (read_ahead=False)")
    ap.add_argument("--alone", action="store_true", help="also the tracker alone on the frames already extracted")
    ap.add_argument("--rounds", type=int, default=1, help="runs per algorithm, alternating (default 1)")
    ap.add_argument("--fifo", action="store_true", help="each timed loop at SCHED_FIFO (root; see above)")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error(f"--rounds must be at least 1, got {args.rounds}")
    if args.fifo:
        try:
            _policy(True)
            _policy(False)
        except PermissionError:
            ap.error("--fifo: SCHED_FIFO is not permitted here (run as root or with CAP_SYS_NICE), or leave it out")

    import swarmtrack as st
    from swarmtrack.tracking import track_sequence

    seq = st.datasets.load(args.folder)
    algorithms = ["pf", "apf", "psopf", "apsopf"] if args.algorithm == "all" else [args.algorithm]
    options = {}
    if "read_ahead" in inspect.signature(track_sequence).parameters:   # older builds have no helper thread
        options["read_ahead"] = not args.sequential
    observations = [seq.observation(t) for t in range(len(seq))] if args.alone else None
    try:                        # the likelihood options track_sequence uses (older builds: the defaults)
        from swarmtrack import presets
        likelihood = presets.preset_likelihood("default")
        if hasattr(presets, "with_floor"):
            likelihood = presets.with_floor(likelihood, seq.body, seq.initial_pose)
    except ImportError:
        likelihood = {}
    with tempfile.TemporaryDirectory() as out:
        for r in range(args.rounds):
            for name in algorithms:
                row = {"algorithm": name, "round": r, "sequential": args.sequential, "fifo": args.fifo}
                if observations is not None:
                    lik = st.Likelihood(seq.body, seq.cameras, st.LikelihoodOptions(**likelihood))
                    tracker = st.make_tracker(name, lik, seq.motion_prior, seed=args.seed)
                    tracker.initialise(seq.initial_pose)
                    with _timed_loop(args.fifo):
                        cpu = time.process_time()
                        steps = sum(tracker.step(o).seconds for o in observations)
                    row["alone_fps"] = len(observations) / steps
                    row["alone_cpu_ms_per_frame"] = 1e3 * (time.process_time() - cpu) / len(observations)
                with _timed_loop(args.fifo):
                    start, cpu = time.perf_counter(), time.process_time()
                    res = track_sequence(seq, name, seed=args.seed, out_dir=Path(out) / f"{name}-{r}",
                                         progress=False, plots=False, exports=False, **options)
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
