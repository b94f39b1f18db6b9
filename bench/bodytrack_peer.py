"""PARSEC bodytrack, the peer tracker, run side by side with swarmtrack: it tracks a Brown-layout folder
(`swarmtrack.datasets.brown.export_brown`) and its poses are scored exactly as `swarmtrack track` scores its
own trackers (`mean_error_mm`: the 15-marker error of the weighted-mean pose, averaged over every tracked
frame with ground truth, frame 0 included).

  python bench/bodytrack_peer.py --bodytrack BIN [--particles 200 --layers 5 --threads 2 --frames N]
                                 [--json FILE] FOLDER [FOLDER...]

Building bodytrack. Its code is not part of this project; build it from the public PARSEC source
(Apache-2.0), e.g. https://github.com/cirosantilli/parsec-benchmark, folder pkgs/apps/bodytrack/src, with
g++ and OpenMP, no autotools:

  cd pkgs/apps/bodytrack/src
  g++ -O2 -fopenmp -fpermissive -w -DHAVE_STDINT_H=1 -DHAVE_LIBPTHREAD=1 -DUSE_OPENMP \
      -IFlexImageLib -ITrackingBenchmark -o bodytrack FlexImageLib/FlexImage.cpp FlexImageLib/FlexIO.cpp \
      TrackingBenchmark/{AnnealingFactor,BodyGeometry,BodyPose,CameraModel,CovarianceMatrix}.cpp \
      TrackingBenchmark/{ImageMeasurements,ImageProjection,RandomGenerator,TrackingModel}.cpp \
      TrackingBenchmark/{TrackingModelOMP,main}.cpp -lm

Conventions. `bodytrack DIR NCAMERAS NFRAMES NPARTICLES NLAYERS 3 NTHREADS 0` (thread model 3 = OpenMP;
the last 0 turns off its Result####.bmp overlays) reads DIR/CALIB/Camera<c>.cal (25 numbers),
BodyShapeParameters.txt, InitialPose.txt, PoseParameters.txt, and CAM<c>/image%04d.bmp with FG<c>/image%04d.bmp
(masks required, 8-bit BMPs, names case-sensitive). It spreads its particles about InitialPose.txt, then
anneals on frames 0 .. NFRAMES-1 and writes DIR/poses.txt: line k is the weighted-mean pose of frame k.
So row k of `run_bodytrack` is sequence frame k, as in `track_sequence` (which also starts from the
initial pose and tracks frame 0). PARTICLES x LAYERS is its likelihood budget per frame (200 x 5 = 1000,
`swarmtrack track`'s default), plus redraws of particles it rejects as self-intersecting.

Quirks that matter when comparing: it exits 0 even when it fails (errors go to stdout), so a run counts as
failed unless poses.txt has every frame; its joint limits are off, and its self-intersection test covers only
forearms against the torso and shin against shin, with the cones' radii but not their x/y scales (a wide,
flat torso rejects valid poses); and it prints 6 significant digits (about 0.01 mm). `seconds` is the
wall time of the whole bodytrack process (image loading and edge maps included).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import swarmtrack as st
from swarmtrack.datasets import brown
from swarmtrack.evaluation import score_poses
from swarmtrack.suite import LOST_MM as OVER_MM  # a frame this far off counts as off the subject

BUILD_HINT = "build it from PARSEC's pkgs/apps/bodytrack/src as the docstring of bench/bodytrack_peer.py says"


class BodytrackError(RuntimeError):
    """A bodytrack run failed; the message names the folder, the exit status and bodytrack's last line."""


def _check_binary(binary) -> Path:
    path = Path(binary) if binary is not None else None
    if path is None or not path.is_file() or not os.access(path, os.X_OK):
        raise ValueError(f"binary: {binary!r} is not an executable file; {BUILD_HINT}")
    return path.resolve()


def _whole(name, value, low, high=None):
    if not isinstance(value, (int, np.integer)) or value < low or (high is not None and value > high):
        span = f"{low}..{high}" if high is not None else f">= {low}"
        raise ValueError(f"{name}: expected a whole number {span}, got {value!r}")
    return int(value)


def _run(binary, folder, seq, frames, particles, layers, threads, timeout):
    """(poses (T, 31), seconds) of one bodytrack run on a copy of folder."""
    if not brown.detect(folder):
        raise ValueError(f"folder: {str(folder)!r} is not a Brown/PARSEC folder (CAM1.., FG1.., CALIB/)")
    frames = len(seq) if frames is None else _whole("frames", frames, 1, len(seq))
    args = [_whole(n, v, 1) for n, v in (("particles", particles), ("layers", layers), ("threads", threads))]
    with tempfile.TemporaryDirectory(prefix="bodytrack-") as tmp:
        # bodytrack writes into its input folder: give it a copy, without an old poses.txt that a failed
        # run would leave looking like output.
        work = Path(tmp) / "data"
        shutil.copytree(folder, work)
        (work / "poses.txt").unlink(missing_ok=True)
        cmd = [str(binary), str(work), str(len(seq.cameras)), str(frames), *map(str, args[:2]), "3", str(args[2]), "0"]
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            raise BodytrackError(f"bodytrack on {folder}: timed out after {timeout} s") from exc
        seconds = time.perf_counter() - t0
        poses = None
        try:
            poses = brown.read_results(work)
        except ValueError:       # FormatError: missing, empty or unreadable poses.txt
            pass
        if proc.returncode != 0 or poses is None or len(poses) < frames:
            # Its errors go to stdout and it exits 0, so fall back to stdout's last line.
            lines = (proc.stderr.strip() or proc.stdout.strip() or "(no output)").splitlines()
            got = 0 if poses is None else len(poses)
            raise BodytrackError(f"bodytrack failed on {folder}: exit status {proc.returncode}, "
                                 f"{got} of {frames} poses: {lines[-1].strip()}")
    return poses[:frames], seconds


def run_bodytrack(binary, folder, frames=None, particles=200, layers=5, threads=2, timeout=3600) -> np.ndarray:
    """Run bodytrack on a Brown-layout folder (left untouched) -> (T, 31) poses; row k is frame k, k = 0
    included. frames: the first N frames (default all)."""
    binary = _check_binary(binary)
    return _run(binary, Path(folder), brown.load(folder), frames, particles, layers, threads, timeout)[0]


def _finite(x):
    return float(x) if math.isfinite(x) else None   # None (JSON null) for frames without truth


def _first(gt, n):
    """The ground truth of frames 0 .. n-1 (score_poses wants one truth frame per pose)."""
    return dataclasses.replace(gt, **{f.name: getattr(gt, f.name)[:n] for f in dataclasses.fields(gt)
                                      if getattr(gt, f.name) is not None})


def score_bodytrack(binary, folder, frames=None, particles=200, layers=5, threads=2, timeout=3600) -> dict:
    """Run bodytrack on folder and score it as `swarmtrack track` scores its trackers (see the module notes)."""
    binary = _check_binary(binary)
    seq = st.datasets.load(folder)
    if seq.ground_truth is None:
        raise ValueError(f"folder: {str(folder)!r} has no ground truth (ground_truth_markers.txt) to score against")
    poses, seconds = _run(binary, Path(folder), seq, frames, particles, layers, threads, timeout)
    scores = score_poses(seq.body, poses, _first(seq.ground_truth, len(poses)))
    scored = scores.per_frame[scores.valid]
    over = int((scored > OVER_MM).sum())
    return {"folder": str(folder), "frames": len(poses), "frames_scored": len(scored),
            "particles": particles, "layers": layers, "threads": threads,
            "mean_error_mm": _finite(scores.mean), "errors_mm": [_finite(e) for e in scores.per_frame],
            "frames_over_100mm": over, "share_over_100mm": over / len(scored) if len(scored) else None,
            "seconds": seconds}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="Run PARSEC bodytrack on Brown-layout folders and score it as "
                                            "swarmtrack scores its own trackers.")
    p.add_argument("folders", nargs="+", metavar="FOLDER", help="Brown-layout folders with ground truth")
    p.add_argument("--bodytrack", metavar="BIN", help="the bodytrack binary (OpenMP build)")
    p.add_argument("--particles", type=int, default=200)
    p.add_argument("--layers", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--frames", type=int, default=None, help="the first N frames (default all)")
    p.add_argument("--timeout", type=float, default=3600, help="seconds per bodytrack run")
    p.add_argument("--json", metavar="FILE", help="also write the results here")
    a = p.parse_args(argv)
    try:
        _check_binary(a.bodytrack)
    except ValueError:
        why = "--bodytrack is not given" if a.bodytrack is None else f"{a.bodytrack!r} is not an executable file"
        print(f"bodytrack_peer: skipping the bodytrack row: {why}; {BUILD_HINT}", file=sys.stderr)
        return 0
    rows, failed = [], False
    for folder in a.folders:
        try:
            rows.append(score_bodytrack(a.bodytrack, folder, a.frames, a.particles, a.layers, a.threads, a.timeout))
        except (BodytrackError, ValueError) as exc:
            print(f"bodytrack_peer: {exc}", file=sys.stderr)
            failed = True
    print(f"bodytrack, {a.particles} particles x {a.layers} layers\n")
    print("| folder | mean mm | frames > 100 mm | seconds |\n|---|---|---|---|")
    for r in rows:
        share = f" ({100 * r['share_over_100mm']:.0f}%)" if r["frames_scored"] else ""
        mean = "-" if r["mean_error_mm"] is None else f"{r['mean_error_mm']:.1f}"
        print(f"| {r['folder']} | {mean} | {r['frames_over_100mm']}/{r['frames_scored']}{share} | {r['seconds']:.1f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
