"""How good the video layout's estimated silhouettes are: a rendered walk written as a Pose2Sim project (MP4,
no background frames), loaded from nothing but the folder, its masks scored against the true silhouettes.

    python bench/video_foreground.py [--frames 50 --step 2 --noise medium --seed 0 --json out.json]

Prints the IoU with the truth per camera (mean over the frames), the share of true silhouette pixels found
(recall) and of mask pixels that are the subject (precision), and the cost per frame of the masks.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time

import numpy as np


def measure(frames=50, step=2, noise="medium", seed=0, width=644, height=488):
    import swarmtrack as st
    from swarmtrack.datasets import pose2sim
    from swarmtrack.synth.generate import make_sequence
    synthetic = make_sequence(frames=frames * step, seed=seed, noise=noise, colour=True, backgrounds=0,
                              width=width, height=height)
    shown = list(range(0, frames * step, step))
    with tempfile.TemporaryDirectory() as tmp:
        pose2sim.export(synthetic, tmp, frames=shown)
        t0 = time.perf_counter()
        seq = st.datasets.load(tmp, scale=1.0)
        load_s = time.perf_counter() - t0
        iou, recall, precision = [], [], []
        t0 = time.perf_counter()
        for k, t in enumerate(shown):
            for m, s in zip(seq.masks(k), synthetic.silhouettes(t)):
                a, b = m > 0, s > 0
                iou.append((a & b).sum() / max(1, (a | b).sum()))
                recall.append((a & b).sum() / max(1, b.sum()))
                precision.append((a & b).sum() / max(1, a.sum()))
        # masks(k) were cached by the first track: time fresh ones.
        seq.masks._masks.clear()
        t1 = time.perf_counter()
        for k in range(min(10, frames)):
            seq.masks(k)
        per_frame = (time.perf_counter() - t1) / min(10, frames)
    n = len(seq.cameras)
    shape = lambda v: np.asarray(v).reshape(frames, n)  # noqa: E731
    return {"frames": frames, "step": step, "noise": noise, "seed": seed, "size": [width, height],
            "iou_per_camera": shape(iou).mean(0).round(3).tolist(), "iou": float(np.mean(iou)),
            "recall": float(np.mean(recall)), "precision": float(np.mean(precision)),
            "worst_frame_iou": float(shape(iou).mean(1).min()), "load_seconds": load_s,
            "masks_seconds_per_frame": per_frame, "height_mm": seq.metadata["start"]["height_mm"],
            "true_height_mm": float(synthetic.body.joint_centres(synthetic.ground_truth.poses[0])[15, 2])}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=50)
    p.add_argument("--step", type=int, default=2, help="video frame k is the walk's frame k * step")
    p.add_argument("--noise", default="medium")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json")
    args = p.parse_args(argv)
    r = measure(args.frames, args.step, args.noise, args.seed)
    print(json.dumps(r, indent=1))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(r, f, indent=1)


if __name__ == "__main__":
    main()
