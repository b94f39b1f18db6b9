"""The keypoint peer and the learned person masks measured on a real recording (docs/evidence.md).

  python bench/evidence_demo.py FOLDER [--frames N] [--threads 2] [--json FILE]

FOLDER: any folder `swarmtrack.datasets.load` opens with colour frames, e.g. the Pose2Sim demo
(Demo_SinglePerson, `pip download --no-deps pose2sim` and unzip the wheel) once its reader is in. Needs the
models (`swarmtrack fetch-models`) and ai-edge-litert (`pip install 'swarmtrack[models]'`). Prints, per view:
how often the subject was found, detector calls, median reprojection error, left/right repairs, the share
of confident joints inside the mask, the mask's frame-to-frame IoU; then the peer's bone lengths and the
costs (CPU time, so a busy machine does not inflate them, and wall time).
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np


def measure(seq, frames=None, threads=2) -> dict:
    from swarmtrack import keypoints, segmentation
    from swarmtrack.heldout_view import mask_iou
    T = len(seq) if frames is None else min(frames, len(seq))
    V = len(seq.cameras)
    cpu = time.process_time()
    frames_mem = [seq.images(t) for t in range(T)]    # decoded first, so the timings below are the networks'
    decode = time.process_time() - cpu
    det = keypoints.PoseDetector(threads=threads)
    wall, cpu = time.perf_counter(), time.process_time()
    kp = keypoints.detect_keypoints(frames_mem, seq.cameras, detector=det)
    kp_wall, kp_cpu = time.perf_counter() - wall, time.process_time() - cpu
    cpu = time.process_time()
    X, err, swapped = keypoints.triangulate_keypoints(seq.cameras, kp)
    tri_cpu = time.process_time() - cpu
    masks = segmentation.PersonMasks.from_keypoints(kp, seq.cameras)
    cpu = time.process_time()
    full = [masks(t) for t in range(T)]
    mask_cpu = time.process_time() - cpu
    idx = sorted({i for lm, _ in keypoints.PEER_JOINTS.values() for i in lm})
    e = err[:, :, idx]
    views = []
    for v in range(V):
        inside = []
        for t in range(T):
            sure = kp.confidence[v, t, idx] > 0.5
            u, w = np.round(kp.uv[v, t, idx][sure]).astype(int).T
            m = full[t][v]
            ok = (u >= 0) & (u < m.shape[1]) & (w >= 0) & (w < m.shape[0])
            inside += list(m[w[ok], u[ok]] > 0)
        step = [mask_iou(full[t][v], full[t + 1][v]) for t in range(T - 1)]
        views.append({"found": round(float(kp.detection_rate()[v]), 3), "detector_calls": int(kp.detected[v].sum()),
                      "reprojection_median_px": round(float(np.nanmedian(e[v])), 1),
                      "left_right_repairs": int(swapped[v].any(-1).sum()),
                      "joints_inside_mask": round(float(np.mean(inside)), 3) if inside else None,
                      "mask_step_iou_median": round(float(np.nanmedian(step)), 3) if step else None,
                      "mask_area": round(float(np.median([full[t][v].mean() / 255 for t in range(T)])), 4)})
    return {"frames": T, "views": views,
            "reprojection_px": {"median": round(float(np.nanmedian(e)), 1), "mean": round(float(np.nanmean(e)), 1),
                                "p90": round(float(np.nanpercentile(e, 90)), 1)},
            "bone_length_mm": {b: [round(m), round(s, 1)] for b, (m, s) in keypoints.bone_lengths(X).items()},
            "cost": {"runtime": kp.runtime, "threads": threads,
                     "keypoints_cpu_ms_per_view_frame": round(1000 * kp_cpu / (V * T), 1),
                     "keypoints_wall_ms_per_view_frame": round(1000 * kp_wall / (V * T), 1),
                     "left_right_and_triangulation_cpu_s": round(tri_cpu, 2),
                     "mask_cpu_ms_per_view_frame": round(1000 * mask_cpu / (V * T), 1),
                     "decode_cpu_ms_per_frame": round(1000 * decode / T, 1),
                     "loadavg": open("/proc/loadavg").read().split()[:3] if sys.platform == "linux" else None}}


def open_with_models(folder, tool):
    """The sequence in folder, or None after one line on stderr (no models, ai-edge-litert or data set)."""
    from swarmtrack import datasets, models
    from swarmtrack.errors import FormatError
    if models.backend() != "litert" or not models.available():
        print(f"{tool}: needs the models (swarmtrack fetch-models) and ai-edge-litert "
              "(pip install 'swarmtrack[models]')", file=sys.stderr)
        return None
    try:
        return datasets.load(folder)
    except (FormatError, ValueError) as exc:
        print(f"{tool}: error: {exc}", file=sys.stderr)
        return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", metavar="FOLDER")
    p.add_argument("--frames", type=int, default=None, metavar="N", help="the first N frames (default all)")
    p.add_argument("--threads", type=int, default=2, metavar="N", help="network threads (default 2)")
    p.add_argument("--json", default=None, metavar="FILE", help="also write the numbers to FILE")
    args = p.parse_args(argv)
    seq = open_with_models(args.folder, "evidence_demo")
    if seq is None:
        return 2
    out = measure(seq, args.frames, args.threads)
    print(f"{out['frames']} frames; reprojection median {out['reprojection_px']['median']} px, "
          f"mean {out['reprojection_px']['mean']}, 90th percentile {out['reprojection_px']['p90']}")
    print("view  found  detector  reproj px  L/R repairs  joints in mask  mask step IoU  mask area")
    for v, r in enumerate(out["views"]):
        print(f"{v + 1:4d}  {r['found']:5.3f}  {r['detector_calls']:8d}  {r['reprojection_median_px']:9.1f}  "
              f"{r['left_right_repairs']:11d}  {r['joints_inside_mask']:14.3f}  {r['mask_step_iou_median']:13.3f}  "
              f"{r['mask_area']:9.4f}")
    print("bones (median, std mm): " + ", ".join(f"{b} {m} ({s})" for b, (m, s) in out["bone_length_mm"].items()))
    print("cost: " + json.dumps(out["cost"]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
