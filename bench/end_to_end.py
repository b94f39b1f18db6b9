"""End-to-end frames/s of the tracking loop on a data set folder against the tracker's own, one JSON line.

  python bench/end_to_end.py FOLDER [--algorithm apsopf] [--sequential] [--seed 0]

Runs `track_sequence` as `swarmtrack track` does (reading, feature extraction, tracking, scoring and the
resume log into a temporary folder; no plots or exports) and prints end_to_end_fps (frames / the loop's
wall time), tracker_fps (frames / the sum of the tracker's steps in the same run) and their ratio.
--sequential reads and extracts on the loop's thread (no ObservationPipeline). Timings on a shared
machine move by tens of percent: alternate the builds or settings being compared, in fresh processes,
and compare medians (docs/performance.md).
"""
from __future__ import annotations

import argparse
import inspect
import json
import tempfile
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--algorithm", default="apsopf")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sequential", action="store_true", help="no helper thread (read_ahead=False)")
    args = ap.parse_args(argv)

    import swarmtrack as st
    from swarmtrack.tracking import track_sequence

    seq = st.datasets.load(args.folder)
    options = {}
    if "read_ahead" in inspect.signature(track_sequence).parameters:   # older builds have no helper thread
        options["read_ahead"] = not args.sequential
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        r = track_sequence(seq, args.algorithm, seed=args.seed, out_dir=out, progress=False, plots=False,
                           exports=False, **options)
        call = time.perf_counter() - start
    row = {"algorithm": args.algorithm, "frames": r["n_frames"], "sequential": args.sequential,
           "end_to_end_fps": r["n_frames"] / r["wall_seconds"], "tracker_fps": r["tracker_fps"],
           "call_seconds": call, "package": st.__file__}
    row["tracker_over_end_to_end"] = row["tracker_fps"] / row["end_to_end_fps"]
    print(json.dumps(row))


if __name__ == "__main__":
    main()
