"""Points from several calibrated views: a confidence-weighted DLT with outlier views dropped, and the
repair of a view whose left and right legs or arms a detector swapped.
"""
from __future__ import annotations

import numpy as np

from swarmtrack.landmarks import LANDMARK_NAMES

UNDISTORT_ITERATIONS = 30      # the demo's lenses (k1 about -0.05) invert to 1e-12 px over the whole image


def _undistort(camera, uv):
    """(n, 2) pixels -> (n, 2) ideal normalised coordinates (x/z, y/z) of this camera (skew included)."""
    K = np.asarray(camera.K, dtype=float)
    h = np.linalg.solve(K, np.column_stack([uv, np.ones(len(uv))]).T).T
    dist = np.asarray(camera.dist, dtype=float)
    if not dist.any():
        return h[:, :2]
    # Fixed-point inversion of the plumb-bob distortion (OpenCV's undistortPoints rule), more iterations.
    k1, k2, p1, p2, k3 = dist
    xd, yd = h[:, 0], h[:, 1]
    x, y = xd.copy(), yd.copy()
    for _ in range(UNDISTORT_ITERATIONS):
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
        x, y = ((xd - (2 * p1 * x * y + p2 * (r2 + 2 * x * x))) / radial,
                (yd - (p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)) / radial)
    return np.stack([x, y], axis=1)


def triangulate(cameras, uv, confidence, min_confidence=0.5, min_views=2, max_error_px=None):
    """Confidence-weighted DLT of points seen in several views.

    uv (V, ..., 2) pixels, confidence (V, ...) in 0..1 (NaN pixels count as unseen). A view takes part in
    a point when its confidence is >= min_confidence, weighted by that confidence; points seen in fewer
    than min_views views are NaN. max_error_px: while a point's worst view reprojects farther than this
    and more than min_views views remain, that view is dropped and the point solved again (a detector that
    swapped left and right in one view). Returns (points (..., 3) mm, reprojection error (V, ...) px over
    the views that took part, NaN elsewhere, views (...,) how many took part).
    """
    uv = np.asarray(uv, dtype=float)
    confidence = np.asarray(confidence, dtype=float)
    V = len(cameras)
    if uv.shape[0] != V or uv.shape[-1] != 2 or confidence.shape != uv.shape[:-1]:
        raise ValueError(f"triangulate: uv {uv.shape} and confidence {confidence.shape} must be (V, ..., 2) "
                         f"and (V, ...) for V = {V} cameras")
    if min_views < 2:
        raise ValueError(f"triangulate: min_views {min_views} must be at least 2")
    shape = uv.shape[1:-1]
    u = uv.reshape(V, -1, 2)
    w = np.where(np.isfinite(u).all(-1) & (confidence.reshape(V, -1) >= min_confidence),
                 confidence.reshape(V, -1), 0.0)
    x = np.zeros(u.shape)
    for v, cam in enumerate(cameras):
        ok = w[v] > 0
        if ok.any():
            x[v, ok] = _undistort(cam, u[v, ok])
    P = [np.hstack([np.asarray(c.R, float), np.asarray(c.T, float).reshape(3, 1)]) for c in cameras]
    for _ in range(V - min_views + 1):
        X, err = _dlt(cameras, P, u, x, w, min_views)
        if max_error_px is None:
            break
        worst = np.nanargmax(np.where(np.isfinite(err), err, -1.0), axis=0)
        drop = (np.nanmax(np.where(np.isfinite(err), err, -1.0), axis=0) > max_error_px) & \
            ((w > 0).sum(0) > min_views)
        if not drop.any():
            break
        w[worst[drop], np.flatnonzero(drop)] = 0.0
    views = (w > 0).sum(0)
    return X.reshape(*shape, 3), err.reshape(V, *shape), views.reshape(shape)


def _side_groups():
    """(left, right) landmark indices of the legs and of the arms, paired by name."""
    groups = []
    for parts in (("hip", "knee", "ankle", "heel", "foot_index"),
                  ("shoulder", "elbow", "wrist", "pinky", "index", "thumb")):
        left = [i for i, n in enumerate(LANDMARK_NAMES) if n.startswith("left_") and n[5:] in parts]
        groups.append((left, [LANDMARK_NAMES.index("right_" + LANDMARK_NAMES[i][5:]) for i in left]))
    return groups


def fix_left_right(cameras, uv, confidence, min_confidence=0.5, cap_px=None):
    """Undo left/right swaps of a view's legs or arms (a detector seeing a person from behind often swaps them).

    uv (V, T, 33, 2), confidence (V, T, 33). Per frame and limb group, every labelling of the views
    (each view as it is or swapped) is triangulated; the one with the least mean reprojection error (each
    error capped at cap_px, default 5% of the image height) wins, and of it and its mirror image the one
    that keeps more views as the detector gave them. Returns new (uv, confidence, swapped (V, T, 2) bool)
    with swapped[..., 0] the legs and [..., 1] the arms. Costs 2^(V-1) triangulations per frame and group.
    """
    import itertools
    uv = np.array(uv, dtype=float)
    confidence = np.array(confidence, dtype=float)
    V, T = confidence.shape[:2]
    cap = cap_px if cap_px is not None else 0.05 * float(np.median([c.height for c in cameras]))
    combos = np.array([(0,) + c for c in itertools.product((0, 1), repeat=V - 1)], bool)   # (C, V)
    swapped = np.zeros((V, T, 2), bool)
    for g, (left, right) in enumerate(_side_groups()):
        pts = left + right
        mirror = right + left
        for t in range(T):
            u = np.where(combos[:, :, None, None], uv[None, :, t, mirror], uv[None, :, t, pts])   # (C, V, P, 2)
            c = np.where(combos[:, :, None], confidence[None, :, t, mirror], confidence[None, :, t, pts])
            _, err, _ = triangulate(cameras, u.transpose(1, 0, 2, 3), c.transpose(1, 0, 2), min_confidence)
            e = np.minimum(err, cap)                                                             # (V, C, P)
            seen = np.isfinite(e)
            if not seen.any():
                continue
            cost = np.where(seen.any((0, 2)), np.nansum(e, (0, 2)) / np.maximum(seen.sum((0, 2)), 1), np.inf)
            best = combos[int(np.argmin(cost))]
            if best.sum() > V / 2:
                best = ~best                                  # the mirror labelling: fewer views changed
            for v in np.flatnonzero(best):
                uv[v, t, pts], uv[v, t, mirror] = uv[v, t, mirror].copy(), uv[v, t, pts].copy()
                confidence[v, t, pts], confidence[v, t, mirror] = (confidence[v, t, mirror].copy(),
                                                                   confidence[v, t, pts].copy())
                swapped[v, t, g] = True
    return uv, confidence, swapped


def _dlt(cameras, P, u, x, w, min_views):
    """Solve every point from its weighted views; (points (n, 3), reprojection error (V, n))."""
    V, n = w.shape
    rows = np.zeros((n, 2 * V, 4))
    for v in range(V):
        rows[:, 2 * v] = w[v, :, None] * (x[v, :, :1] * P[v][2] - P[v][0])
        rows[:, 2 * v + 1] = w[v, :, None] * (x[v, :, 1:] * P[v][2] - P[v][1])
    X = np.full((n, 3), np.nan)
    solvable = (w > 0).sum(0) >= min_views
    if solvable.any():
        _, _, vt = np.linalg.svd(rows[solvable])
        h = vt[:, -1]
        with np.errstate(divide="ignore", invalid="ignore"):
            X[solvable] = h[:, :3] / h[:, 3:]
    err = np.full((V, n), np.nan)
    good = np.isfinite(X).all(1)
    for v, cam in enumerate(cameras):
        m = good & (w[v] > 0)
        if m.any():
            p, front = cam.project(np.ascontiguousarray(X[m]))
            e = np.linalg.norm(p - u[v, m], axis=1)
            err[v, np.flatnonzero(m)] = np.where(front, e, np.nan)
    return X, err
