"""The working resolution: frames and cameras scaled so the likelihood costs what it does on the Brown data.

The likelihood samples edges every 5 pixels and the silhouette every 10 (docs/design.md#sampling), densities
set for the Brown data's 644 x 488 views; a 1080 x 1920 view holds 6.6 times as many pixels, so its features
would cost that much more and its limbs carry that many more samples for no better fit. `working_scale` picks
the factor that brings the views' mean pixel count to the Brown data's; frames are shrunk with area
averaging and the intrinsics follow (pixel centres map as u' = (u + 0.5) s - 0.5).
"""
from __future__ import annotations

import math

import numpy as np

from swarmtrack.camera import Camera

BROWN_PIXELS = 644 * 488


def working_scale(sizes, target_pixels=BROWN_PIXELS) -> float:
    """The factor (<= 1) that brings the mean pixel count of views of these (width, height) to target_pixels."""
    mean = float(np.mean([w * h for w, h in sizes]))
    return min(1.0, math.sqrt(target_pixels / mean))


def scaled_size(size, scale) -> tuple:
    w, h = size
    return max(1, int(round(w * scale))), max(1, int(round(h * scale)))


def scale_camera(cam, size_to) -> Camera:
    """cam (for its own width x height) seen in an image resized to size_to = (width, height)."""
    sx, sy = size_to[0] / cam.width, size_to[1] / cam.height
    return Camera(fx=cam.fx * sx, fy=cam.fy * sy, cx=(cam.cx + 0.5) * sx - 0.5, cy=(cam.cy + 0.5) * sy - 0.5,
                  alpha=cam.alpha, dist=cam.dist, R=cam.R, T=cam.T,
                  width=int(size_to[0]), height=int(size_to[1]))


def resize(image, size_to) -> np.ndarray:
    """image shrunk (area averaging) or enlarged (bilinear) to size_to = (width, height)."""
    import cv2
    if (image.shape[1], image.shape[0]) == tuple(size_to):
        return image
    shrink = size_to[0] < image.shape[1]
    method = cv2.INTER_AREA if shrink else cv2.INTER_LINEAR
    return cv2.resize(image, tuple(int(v) for v in size_to), interpolation=method)
