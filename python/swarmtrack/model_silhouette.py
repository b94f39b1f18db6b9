"""The body model's silhouette in a camera: `model_silhouette` fills each limb cone exactly (the convex
hull of its two end ellipses' projections), to compare the model with a view's foreground and to widen
the tracked subject into the region its background is hidden by; `limb_outlines` gives each limb as the
quadrilateral between its side lines with end radii, for drawing overlays.
"""
from __future__ import annotations

import cv2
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


SUBPIXEL = 4          # bits of sub-pixel precision of the filled outlines (OpenCV's shift)
ELLIPSE_SAMPLES = 24  # points on each end ellipse of a limb cone


def cone_outline_points(body, pose, samples=ELLIPSE_SAMPLES) -> np.ndarray:
    """World points (10, 2 * samples, 3) on both end ellipses of every limb cone of one pose (31,)."""
    frames = np.asarray(body.limb_frames(np.ascontiguousarray(np.atleast_2d(pose), dtype=float)))[0]
    limbs, lengths = np.asarray(body.limbs), np.asarray(body.cone_lengths)
    theta = np.linspace(0, 2 * np.pi, samples, endpoint=False)
    out = np.empty((len(frames), 2 * samples, 3))
    for k, F in enumerate(frames):
        X, Y, Z, o = F[:3, 0], F[:3, 1], F[:3, 2], F[:3, 3]
        for e, s in enumerate((0.0, lengths[k])):
            a, b = limbs[k, e] * limbs[k, 2], limbs[k, e] * limbs[k, 3]      # the end's semi-axes
            ring = o + s * Z + np.outer(a * np.cos(theta), X) + np.outer(b * np.sin(theta), Y)
            out[k, e * samples:(e + 1) * samples] = ring
    return out


def model_silhouette(body, camera, pose, dilate_px=0, size=None) -> np.ndarray:
    """The body model of one pose (31,) seen by camera: uint8 (H, W) 0 / 255 mask, widened by dilate_px.

    A truncated cone is the convex hull of its two end ellipses, so each limb's silhouette is the convex
    hull of their projections (exact up to the lens distortion's bending of straight lines); limbs
    partly behind the camera are left out. size: (width, height), default the camera's."""
    w, h = size or (camera.width, camera.height)
    if w <= 0 or h <= 0:
        raise ValueError(f"model_silhouette: image size {w} x {h}: give size=(width, height) for this camera")
    pts = cone_outline_points(body, pose)
    uv, front = camera.project(np.ascontiguousarray(pts.reshape(-1, 3)))
    uv, front = uv.reshape(len(pts), -1, 2), front.reshape(len(pts), -1)
    out = np.zeros((h, w), np.uint8)
    scale = 1 << SUBPIXEL
    lim = 4 * max(w, h)            # far outside the image the fixed-point coordinates would overflow
    for k in range(len(pts)):
        if not front[k].all() or np.abs(uv[k]).max() > lim:
            continue
        hull = cv2.convexHull(np.round(uv[k] * scale).astype(np.int32))
        cv2.fillConvexPoly(out, hull, 255, cv2.LINE_8, SUBPIXEL)
    if dilate_px > 0:
        k = 2 * int(dilate_px) + 1
        out = cv2.dilate(out, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    return out
