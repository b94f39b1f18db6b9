"""The body model's silhouette in a camera: its 10 limb cones drawn filled, as the likelihood outlines them.

Each limb is the quadrilateral between its two side lines (the axis ends offset perpendicular to the axis
and the viewing ray by the mean radius) with a disc at each end, so joints close up; a limb with an end
behind the camera is left out. Used to widen the tracked subject into the region its background is
hidden by, and to compare the model with a view's foreground.
"""
from __future__ import annotations

import numpy as np


def limb_outlines(body, camera, pose) -> list:
    """[(4, 2) pixel quadrilateral, (2,) end radii in pixels] per visible limb of one pose."""
    frames = np.asarray(body.limb_frames(np.asarray(pose, dtype=float)))
    lengths = np.asarray(body.cone_lengths)
    limbs = np.asarray(body.limbs)
    centre = np.asarray(camera.centre, dtype=float)
    out = []
    for k in range(len(frames)):
        o, z = frames[k][:3, 3], frames[k][:3, 2]
        ends = np.stack([o, o + lengths[k] * z])
        normal = np.cross(ends - centre[None, :], z[None, :])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-9)
        bottom, top, xs, ys = limbs[k]
        radius = np.array([bottom, top]) * 0.5 * (xs + ys)
        pts = np.concatenate([ends, ends + radius[:, None] * normal])
        uv, front = camera.project(np.ascontiguousarray(pts))
        if not np.all(front):
            continue
        uv = np.asarray(uv)
        off = uv[2:] - uv[:2]
        quad = np.array([uv[0] + off[0], uv[1] + off[1], uv[1] - off[1], uv[0] - off[0]])
        out.append((quad, np.linalg.norm(off, axis=1)))
    return out


def model_silhouette(body, camera, pose, dilate_px=0) -> np.ndarray:
    """uint8 (H, W) 0 / 255 mask of the model in camera (its width x height), widened by dilate_px."""
    import cv2
    out = np.zeros((camera.height, camera.width), dtype=np.uint8)
    for quad, radii in limb_outlines(body, camera, pose):
        if not np.all(np.isfinite(quad)) or np.abs(quad).max() > 1e5:
            continue
        cv2.fillConvexPoly(out, np.rint(quad).astype(np.int32), 255)
        for (u, v), r in zip(((quad[0] + quad[3]) / 2, (quad[1] + quad[2]) / 2), radii):   # the axis ends
            cv2.circle(out, (int(round(u)), int(round(v))), int(round(r)), 255, -1)
    if dilate_px > 0:
        k = 2 * int(dilate_px) + 1
        out = cv2.dilate(out, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    return out
