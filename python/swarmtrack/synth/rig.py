"""Camera rigs for synthetic sequences: by default four cameras like the Brown/HumanEva setups.

World frame: mm, z up, the capture volume centred on the origin (the floor is z = 0).
"""
from __future__ import annotations

import numpy as np

from swarmtrack.camera import Camera

# Fixed per-camera variation of the default rig (a real rig is never perfectly regular); a constant table
# keeps the default rig identical for every seed, as a lab's calibration is.
_JITTER = np.array([
    # azimuth (deg), height (mm), focal (px), k1, k2, p1, p2, cx, cy offsets (px)
    [44.0, 1520.0, 642.0, -0.228, 0.118, 4e-4, -3e-4, 3.1, -2.4],
    [137.5, 1480.0, 636.0, -0.215, 0.101, -5e-4, 2e-4, -4.2, 1.7],
    [226.0, 1545.0, 648.0, -0.236, 0.131, 2e-4, 6e-4, 1.8, 3.3],
    [318.5, 1460.0, 639.0, -0.221, 0.109, -3e-4, -4e-4, -2.5, -1.1],
])


def look_at(centre, target, fx, width, height, dist=(0, 0, 0, 0, 0), fy=None, cx=None, cy=None) -> Camera:
    """A camera at `centre` (mm) looking at `target`, image x to the right, image y down, no roll."""
    centre = np.asarray(centre, dtype=float)
    z = np.asarray(target, dtype=float) - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: camera looks straight up or down; give a different target")
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z])
    return Camera(fx=fx, fy=fx * 1.002 if fy is None else fy, cx=width / 2 if cx is None else cx,
                  cy=height / 2 if cy is None else cy, alpha=0.0, dist=list(dist), R=R, T=-R @ centre,
                  width=width, height=height)


def default_rig(n_cameras=4, width=644, height=488, distance=4000.0, target=(0.0, 0.0, 900.0),
                distortion=True) -> list:
    """Cameras around the volume, about `distance` mm from its centre and 1.5 m high, looking at `target`.

    Four cameras use the paper-like table above (644x488 at the default size); other counts are spread
    evenly with the same lens. Focal lengths scale with the image width.
    """
    if n_cameras < 1:
        raise ValueError(f"rig: need at least one camera, got {n_cameras}")
    scale = width / 644.0
    cams = []
    for i in range(n_cameras):
        row = _JITTER[i % 4].copy()
        if n_cameras != 4:
            row[0] = 45.0 + 360.0 * i / n_cameras
        az = np.radians(row[0])
        centre = np.array([distance * np.cos(az), distance * np.sin(az), row[1]])
        dist = row[3:8] if distortion else np.zeros(5)
        dist = np.array([dist[0], dist[1], dist[2], dist[3], 0.0])
        cams.append(look_at(centre, target, row[2] * scale, width, height, dist,
                            cx=width / 2 + row[7] * scale, cy=height / 2 + row[8] * scale))
    return cams
