"""NumPy reference of the Bouguet plumb-bob projection (docs/design.md#cameras)."""
from __future__ import annotations

import numpy as np

MIN_DEPTH = 1.0  # mm; nearer points count as behind the camera
BEHIND = -1e6    # pixel value written for points behind the camera


def project(points, fx, fy, cx, cy, alpha, dist, R, T):
    """(n, 3) world mm -> (n, 2) pixels, (n,) in front."""
    X = np.asarray(points, dtype=float) @ np.asarray(R, dtype=float).T + np.asarray(T, dtype=float)
    in_front = X[:, 2] >= MIN_DEPTH
    z = np.where(in_front, X[:, 2], 1.0)
    x, y = X[:, 0] / z, X[:, 1] / z
    k1, k2, p1, p2, k3 = dist
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    uv = np.stack([fx * (xd + alpha * yd) + cx, fy * yd + cy], axis=1)
    uv[~in_front] = BEHIND
    return uv, in_front
