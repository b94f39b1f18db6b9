"""Yardsticks for the held-out-view IoU and the keypoint-peer distance on a real recording (docs/evidence.md).

  python bench/evidence_reference_fit.py FOLDER [--frames N] [--every K] [--json FILE]

The body model is fitted to the keypoint peer itself (the built-in subject with its thigh, shin, upper-arm
and forearm lengths set to the peer's medians; per frame a bounded least-squares fit of the 31 pose
parameters to the 13 peer joints, started from the previous frame), then scored as a tracker's poses are:
IoU of its silhouette with BlazePose's person masks in every view, for the fit and for the fit moved 50 and
100 mm, turned 30 degrees, and for the standing pose at the fitted root; and the fit's distance to the
peer, with the fitted and the built-in limb lengths. What a good track can reach, and what a wrong one
scores. Needs the models (`swarmtrack fetch-models`) and ai-edge-litert.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))   # evidence_demo, beside this file


def fit_poses(body, peer, x0):
    """Per frame, the pose whose 13 peer joints are nearest the peer's (T, 13, 3); x0 the first guess."""
    from scipy.optimize import least_squares

    from swarmtrack import keypoints
    lo, hi = np.asarray(body.lower), np.asarray(body.upper)
    scale = np.r_[np.ones(3), np.full(3, 100.0), np.ones(25)]          # radians, and mm for the root position
    out, q = np.zeros((len(peer), 31)), np.asarray(x0, dtype=float)

    def residual(p, target):
        r = keypoints.model_points(body, p[None])[0] - target
        return np.where(np.isfinite(r), r, 0.0).ravel()

    for t, target in enumerate(peer):
        q = least_squares(residual, np.clip(q, lo + 1e-9, hi - 1e-9), args=(target,), bounds=(lo, hi),
                          x_scale=scale, max_nfev=200).x
        out[t] = q
    return out


def reference(seq, frames=None, every=5) -> dict:
    import swarmtrack as st
    from swarmtrack import keypoints, segmentation
    from swarmtrack.heldout_view import silhouette_iou
    T = len(seq) if frames is None else min(frames, len(seq))
    kp = keypoints.detect_keypoints(seq.images, seq.cameras, n_frames=T)
    X = keypoints.triangulate_keypoints(seq.cameras, kp)[0]
    peer = keypoints.peer_points(X)
    bones = keypoints.bone_lengths(X)
    built_in = seq.body
    lengths = np.asarray(built_in.lengths).copy()
    for (left, right), idx in ((("left_thigh", "right_thigh"), [2, 6]), (("left_shin", "right_shin"), [3, 7]),
                               (("left_upper_arm", "right_upper_arm"), [10, 14]),
                               (("left_forearm", "right_forearm"), [11, 15])):
        lengths[idx] = np.nanmean([bones[left][0], bones[right][0]])
    body = st.BodyModel(np.asarray(built_in.limbs), lengths, np.asarray(built_in.motion_std),
                        np.asarray(built_in.lower), np.asarray(built_in.upper))
    n = keypoints.PEER_JOINT_NAMES
    first = peer[np.flatnonzero(np.isfinite(peer).all((1, 2)))[0]]
    hips = first[[n.index("left_hip"), n.index("right_hip")]]
    x0 = body.default_pose()
    x0[3:6] = hips.mean(0)
    side = hips[0] - hips[1]                                       # the default pose faces +x, left hip at +y
    x0[2] = np.arctan2(side[1], side[0]) - np.pi / 2
    poses = fit_poses(body, peer, x0)
    masks = segmentation.PersonMasks.from_keypoints(kp, seq.cameras)
    sel = np.arange(0, T, every)
    variants = {"fitted to the peer": poses[sel],
                "moved 50 mm along x": poses[sel] + np.r_[0, 0, 0, 50.0, np.zeros(27)],
                "moved 100 mm along x": poses[sel] + np.r_[0, 0, 0, 100.0, np.zeros(27)],
                "turned 30 degrees": poses[sel] + np.r_[0, 0, np.pi / 6, np.zeros(28)],
                "standing pose at the fitted root": np.concatenate(
                    [poses[sel, :6], np.repeat(body.default_pose()[None, 6:], len(sel), 0)], 1)}
    iou = {name: [round(float(np.nanmean(silhouette_iou(body, p, cam, lambda t, v=v: masks.mask(v, t), frames=sel))),
                        3) for v, cam in enumerate(seq.cameras)] for name, p in variants.items()}
    return {"frames": T, "every": every, "limb_lengths_mm": {k: round(float(lengths[i])) for k, i in
                                                           (("thigh", 2), ("shin", 3), ("upper_arm", 10),
                                                            ("forearm", 11))},
            "iou": iou, "peer_distance_fit": keypoints.peer_distance(body, poses, X).to_dict(),
            "peer_distance_built_in_lengths": keypoints.peer_distance(built_in, poses, X).to_dict()}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", metavar="FOLDER")
    p.add_argument("--frames", type=int, default=None, metavar="N", help="the first N frames (default all)")
    p.add_argument("--every", type=int, default=5, metavar="K", help="score every K-th frame (default 5)")
    p.add_argument("--json", default=None, metavar="FILE", help="also write the numbers to FILE")
    args = p.parse_args(argv)
    from evidence_demo import open_with_models
    seq = open_with_models(args.folder, "evidence_reference_fit")
    if seq is None:
        return 2
    out = reference(seq, args.frames, args.every)
    print(f"{out['frames']} frames, every {out['every']}th scored; limb lengths {out['limb_lengths_mm']}")
    print("poses".ljust(34) + "".join(f"cam{v + 1:02d}  " for v in range(len(seq.cameras))) + "mean")
    for name, row in out["iou"].items():
        print(name.ljust(34) + "".join(f"{x:5.2f}  " for x in row) + f"{np.mean(row):4.2f}")
    for key in ("peer_distance_fit", "peer_distance_built_in_lengths"):
        d = out[key]
        print(f"{key}: median {d['median_mm']} mm, mean {d['mean_mm']} mm, per joint {d['per_joint_mm']}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
