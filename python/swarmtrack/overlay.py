"""Tracked poses drawn over the camera images: single views, the 4-view grid, and the MP4 overlay video.

The model is drawn as its 10 limb cones (two occluding-contour lines and the axis, as the likelihood sees
them) in the tracker's colour, the ground truth as a black skeleton of joint centres, as the paper's Fig. 5.
Images are RGB uint8.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from swarmtrack.body import JOINT_NAMES

BONES = [("pelvis", "thorax"), ("neck", "head_top"), ("pelvis", "left_hip"), ("left_hip", "left_knee"),
         ("left_knee", "left_ankle"), ("thorax", "left_shoulder"), ("left_shoulder", "left_elbow"),
         ("left_elbow", "left_wrist"), ("pelvis", "right_hip"), ("right_hip", "right_knee"),
         ("right_knee", "right_ankle"), ("thorax", "right_shoulder"), ("right_shoulder", "right_elbow"),
         ("right_elbow", "right_wrist")]
_BONE_INDEX = [(JOINT_NAMES.index(a), JOINT_NAMES.index(b)) for a, b in BONES]
# One colour per strategy (RGB), shared with the plots.
COLOURS = {"pf": (31, 119, 180), "apf": (255, 127, 14), "psopf": (44, 160, 44), "apsopf": (214, 39, 40)}
TRUTH = (0, 0, 0)
LEFT_LIMBS = (1, 2, 5, 6)        # left thigh, shin, upper arm, forearm (docs/design.md#shape-parameters)


def to_rgb(img) -> np.ndarray:
    return cv2.cvtColor(img, cv2.COLOR_GRAY2RGB) if img.ndim == 2 else np.array(img, copy=True)


def _pt(uv):
    return tuple(int(v) for v in np.rint(uv))


def draw_skeleton(img, body, camera, pose, colour=TRUTH, thickness=2):
    """Joint-centre skeleton of pose over img (in place)."""
    pts = np.asarray(body.joint_centres(np.asarray(pose, dtype=float)))
    uv, front = camera.project(np.ascontiguousarray(pts))
    for i, j in _BONE_INDEX:
        if front[i] and front[j]:
            cv2.line(img, _pt(uv[i]), _pt(uv[j]), colour, thickness, cv2.LINE_AA)
    return img


def draw_model(img, body, camera, pose, colour, thickness=1):
    """The 10 limb cones of pose: for each limb its axis and the two side lines at the projected radii."""
    frames = np.asarray(body.limb_frames(np.asarray(pose, dtype=float)))          # (10, 4, 4)
    lengths = np.asarray(body.cone_lengths)
    limbs = np.asarray(body.limbs)                                                # bottom, top, x, y scale
    for k in range(len(frames)):
        F = frames[k]
        o, z = F[:3, 3], F[:3, 2]
        ends = np.stack([o, o + lengths[k] * z])
        uv, front = camera.project(np.ascontiguousarray(ends))
        if not front.all():
            continue
        # The side lines: offset the axis ends perpendicular to the projected axis by the projected radius.
        bottom, top, xs, ys = limbs[k]
        radius = np.array([bottom, top]) * 0.5 * (xs + ys)
        side = np.ascontiguousarray(ends + radius[:, None] * _perpendicular_to_view(camera, ends, z))
        uv_side, ok = camera.project(side)
        if not ok.all():
            continue
        offset = uv_side - uv
        cv2.line(img, _pt(uv[0]), _pt(uv[1]), colour, thickness, cv2.LINE_AA)
        cv2.line(img, _pt(uv[0] + offset[0]), _pt(uv[1] + offset[1]), colour, thickness + 1, cv2.LINE_AA)
        cv2.line(img, _pt(uv[0] - offset[0]), _pt(uv[1] - offset[1]), colour, thickness + 1, cv2.LINE_AA)
    return img


def draw_model_filled(img, body, camera, pose, colour, alpha=0.45):
    """The 10 limb cones of pose filled, translucent over img (in place); left limbs lighter than right ones,
    so a turned-around model shows."""
    from swarmtrack.model_silhouette import limb_outlines
    layer = img.copy()
    light = tuple(int(v + (255 - v) * 0.55) for v in colour)
    for k, (quad, radii) in enumerate(limb_outlines(body, camera, pose)):
        if not np.all(np.isfinite(quad)) or np.abs(quad).max() > 1e5:
            continue
        c = light if k in LEFT_LIMBS else colour
        cv2.fillConvexPoly(layer, np.rint(quad).astype(np.int32), c, cv2.LINE_AA)
        cv2.polylines(img, [np.rint(quad).astype(np.int32)], True, c, 1, cv2.LINE_AA)
    cv2.addWeighted(layer, alpha, img, 1 - alpha, 0, dst=img)
    return img


def _perpendicular_to_view(camera, points, axis):
    """Unit vectors (n, 3) perpendicular to the limb axis and to the viewing ray of each point."""
    centre = np.asarray(camera.centre, dtype=float)
    ray = points - centre[None, :]
    n = np.cross(ray, axis[None, :])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)


def view(seq, t, c, poses=(), truth=True, label=None, scale=1.0, filled=False):
    """Camera c's image of frame t with the given (pose, colour) pairs drawn (outlines, or filled limbs), the
    truth in black."""
    img = to_rgb(seq.images(t)[c])
    cam = seq.cameras[c]
    gt = seq.ground_truth
    if truth and gt is not None and gt.poses is not None:
        draw_skeleton(img, seq.body, cam, gt.poses[t], TRUTH, 2)
    for pose, colour in poses:
        if filled:
            draw_model_filled(img, seq.body, cam, pose, colour)
        else:
            draw_model(img, seq.body, cam, pose, colour)
    if scale != 1.0:
        img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    if label:
        cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 2, cv2.LINE_AA)
        cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return img


def grid(seq, t, poses=(), cameras=None, scale=0.5, caption=None, filled=False):
    """All views (up to 4, 2 x 2) of frame t as one RGB image."""
    cameras = list(range(min(4, len(seq.cameras)))) if cameras is None else list(cameras)
    tiles = [view(seq, t, c, poses, label=f"cam {c + 1}  frame {t}", scale=scale, filled=filled) for c in cameras]
    h, w = tiles[0].shape[:2]
    tiles = [cv2.resize(x, (w, h)) for x in tiles]
    while len(tiles) % 2:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.concatenate(tiles[i:i + 2], axis=1) for i in range(0, len(tiles), 2)]
    out = np.concatenate(rows, axis=0)
    if caption:
        cv2.putText(out, caption, (6, out.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 0), 1,
                    cv2.LINE_AA)
    return out


def write_video(path, seq, frames, tracks, fps=None, scale=0.5, progress=None, filled=False) -> int:
    """MP4 ('mp4v') of the 4-view grid over frames; tracks: {name: (T, 31) poses aligned with frames};
    filled: draw the limbs filled (real video, where outlines get lost in the clutter).

    Returns the number of frames written. Written to a temporary name first, so a half video never
    stands under the final name."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames = [int(t) for t in frames]
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    writer = None
    try:
        for k, t in enumerate(frames):
            poses = [(np.asarray(p[k]), COLOURS.get(name, (255, 0, 255))) for name, p in tracks.items()]
            truth = " vs truth (black)" if seq.ground_truth is not None else ""
            img = grid(seq, t, poses, scale=scale, caption=" ".join(n.upper() for n in tracks) + truth, filled=filled)
            if writer is None:
                h, w = img.shape[:2]
                writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), float(fps or seq.fps), (w, h))
                if not writer.isOpened():
                    raise OSError(f"{path}: OpenCV cannot write MP4 ('mp4v') video here")
            writer.write(cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
            if progress:
                progress()
    finally:
        if writer is not None:
            writer.release()
    if writer is None:
        raise ValueError("write_video: no frames")
    tmp.replace(path)
    return len(frames)
