"""A contact sheet: one PNG of every view at a few frames with the ground-truth skeleton drawn on top."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from swarmtrack.body import JOINT_NAMES

# Bones between joint centres (JOINT_NAMES), coloured by side: left green, right red, centre yellow (BGR-free:
# these are RGB).
_BONES = [("pelvis", "thorax", (255, 220, 0)), ("neck", "head_top", (255, 220, 0)),
          ("pelvis", "left_hip", (0, 230, 0)), ("left_hip", "left_knee", (0, 230, 0)),
          ("left_knee", "left_ankle", (0, 230, 0)), ("thorax", "left_shoulder", (0, 230, 0)),
          ("left_shoulder", "left_elbow", (0, 230, 0)), ("left_elbow", "left_wrist", (0, 230, 0)),
          ("pelvis", "right_hip", (255, 40, 40)), ("right_hip", "right_knee", (255, 40, 40)),
          ("right_knee", "right_ankle", (255, 40, 40)), ("thorax", "right_shoulder", (255, 40, 40)),
          ("right_shoulder", "right_elbow", (255, 40, 40)), ("right_elbow", "right_wrist", (255, 40, 40))]


def contact_sheet(seq, path=None, frames=None, n_frames=4, scale=0.5) -> np.ndarray:
    """Rows = frames, columns = cameras; returns the RGB sheet and writes it to path (PNG) when given.

    frames: which frame indices (default: n_frames evenly spread). The skeleton comes from the ground-truth
    poses (joint centres of seq.body), or from the 15 markers when only those are known.
    """
    if frames is None:
        frames = np.unique(np.linspace(0, seq.n_frames - 1, min(n_frames, seq.n_frames)).round().astype(int))
    gt = seq.ground_truth
    rows = []
    for t in frames:
        tiles = []
        for c, img in enumerate(seq.images(int(t))):
            tile = cv2.cvtColor(img, cv2.COLOR_GRAY2RGB) if img.ndim == 2 else img.copy()
            if gt is not None:
                _draw_skeleton(tile, seq, int(t), c)
            cv2.putText(tile, f"cam {c + 1}  frame {int(t)}", (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6,
                        (255, 255, 255), 2, cv2.LINE_AA)
            tile = cv2.resize(tile, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
            tiles.append(tile)
        rows.append(np.concatenate(tiles, axis=1))
    sheet = np.concatenate(rows, axis=0)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        if not cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
            raise OSError(f"{path}: could not write the contact sheet")
    return sheet


def _draw_skeleton(tile, seq, t, c):
    cam = seq.cameras[c]
    gt = seq.ground_truth
    if gt.poses is not None:
        pts = seq.body.joint_centres(gt.poses[t])
        names = JOINT_NAMES
        bones = _BONES
    else:
        from swarmtrack.body import MARKER_NAMES
        pts, names = gt.markers[t], MARKER_NAMES
        bones = [b for b in _BONES if b[0] in names and b[1] in names]
    ok = np.all(np.isfinite(pts), axis=1)
    uv, front = cam.project(np.where(ok[:, None], pts, 0.0))
    good = ok & front
    for a, b, col in bones:
        i, j = names.index(a), names.index(b)
        if good[i] and good[j]:
            cv2.line(tile, tuple(np.rint(uv[i]).astype(int)), tuple(np.rint(uv[j]).astype(int)), col, 2, cv2.LINE_AA)
    for i in np.flatnonzero(good):
        cv2.circle(tile, tuple(np.rint(uv[i]).astype(int)), 3, (255, 255, 255), -1, cv2.LINE_AA)
