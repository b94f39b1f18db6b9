"""NumPy reference of the edge + silhouette likelihood (paper Eq. 1-3), vectorised over poses.

Mirrors cpp/src/likelihood.cpp: the same contour points, sample positions, counts and rules for
samples outside the image, behind the camera and hidden by nearer limbs.
"""
from __future__ import annotations

import numpy as np

from swarmtrack.reference import body as ref_body
from swarmtrack.reference.camera import MIN_DEPTH

# (1 - p)^2 = (255 - v)^2 / 255^2 per map value v: sums stay exact integers, divided once per camera.
MISS = (255 - np.arange(256)) ** 2
MISS_OUTSIDE = 255 * 255
ADJACENT = ref_body.ADJACENT_LIMBS | {(b, a) for a, b in ref_body.ADJACENT_LIMBS}


def monotonic_distortion_r2(dist):
    k1, k2, _, _, k3 = dist
    r2 = 100.0 * np.arange(1, 100001) / 100000
    bad = np.flatnonzero(1 + r2 * (3 * k1 + r2 * (5 * k2 + r2 * 7 * k3)) <= 0)
    return 100.0 if len(bad) == 0 else (0.0 if bad[0] == 0 else r2[bad[0] - 1])


class CameraModel:
    """The projection parameters of one camera, read from a swarmtrack.Camera."""

    def __init__(self, cam):
        self.fx, self.fy, self.cx, self.cy, self.alpha = cam.fx, cam.fy, cam.cx, cam.cy, cam.alpha
        self.dist = np.array(cam.dist, dtype=float)
        self.R, self.T = np.array(cam.R), np.array(cam.T)
        self.centre = -self.R.T @ self.T
        self.max_r2 = monotonic_distortion_r2(self.dist)

    def project(self, X):
        """(..., 3) world -> (..., 2) pixels, (...) usable (in front and inside the lens model's range)."""
        c = X @ self.R.T + self.T
        front = c[..., 2] >= MIN_DEPTH
        z = np.where(front, c[..., 2], 1.0)
        x, y = c[..., 0] / z, c[..., 1] / z
        r2 = x * x + y * y
        k1, k2, p1, p2, k3 = self.dist
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        uv = np.stack([self.fx * (xd + self.alpha * yd) + self.cx, self.fy * yd + self.cy], axis=-1)
        return uv, front & (r2 <= self.max_r2), c[..., 2]


def limb_views(frames, limbs, cone_lengths, cam):
    """Contour end points of every limb: a0, a1 (bottom), b0, b1 (top) as (n, 10, 2), depths, usable."""
    R, t = frames[:, :, :3, :3], frames[:, :, :3, 3]          # (n, 10, 3, 3), (n, 10, 3)
    ends, depth, ok = [], [], np.ones(frames.shape[:2], dtype=bool)
    for e, radius_col in ((0, 0), (1, 1)):
        centre = t + (cone_lengths * e)[None, :, None] * R[..., 2]
        view = centre - cam.centre
        a = limbs[:, radius_col] * limbs[:, 2]
        b = limbs[:, radius_col] * limbs[:, 3]
        dx = np.einsum("nlk,nlk->nl", R[..., 0], view)
        dy = np.einsum("nlk,nlk->nl", R[..., 1], view)
        ct, st = dy * a, -dx * b
        norm = np.hypot(ct, st)
        safe = np.where(norm > 0, norm, 1.0)
        ct, st = np.where(norm > 0, ct / safe, 1.0), np.where(norm > 0, st / safe, 0.0)
        offset = (a * ct)[..., None] * R[..., 0] + (b * st)[..., None] * R[..., 1]
        plus, ok_p, _ = cam.project(centre + offset)
        minus, ok_m, _ = cam.project(centre - offset)
        ok &= ok_p & ok_m
        ends += [plus, minus]
        depth.append((centre @ cam.R.T + cam.T)[..., 2])
    return ends, depth, ok


def _count(length, step, cap):
    # The core multiplies by reciprocals (its divider is its bottleneck); the same operations here.
    return np.clip(np.ceil(length * (1.0 / step)), 1, cap).astype(np.int64)


def _lookup(map_, U, V):
    """(255 - v)^2 at fixed-point positions (pixel = F >> 16); outside the image counts as v = 0."""
    H, W = map_.shape
    inside = (U >= 0) & (V >= 0) & (U < W << 16) & (V < H << 16)
    ui = np.where(inside, U >> 16, 0)
    vi = np.where(inside, V >> 16, 0)
    return np.where(inside, MISS[map_[vi, ui]], MISS_OUTSIDE)


def _inside_quad(quad, u, v):
    """quad: (m, 4, 2) in loop order; u, v: (m,)."""
    pos = np.zeros(len(u), dtype=int)
    neg = np.zeros(len(u), dtype=int)
    for i in range(4):
        p, q = quad[:, i], quad[:, (i + 1) % 4]
        cross = (q[:, 0] - p[:, 0]) * (v - p[:, 1]) - (q[:, 1] - p[:, 1]) * (u - p[:, 0])
        pos += cross > 0
        neg += cross < 0
    return (pos == 4) | (neg == 4)


def _samples_on_segments(p0, p1, counts):
    """n samples at the centres of n equal steps along each segment, stepped in 16.16 fixed point as
    the core does: F_k = floor((start + 0.5) 2^16) + k floor(step 2^16 + 1/2). Returns pose index, t, U, V, u, v."""
    step = (p1 - p0) * (1.0 / counts[:, None])
    F0 = np.floor((p0 + 0.5 * step + 0.5) * 65536.0).astype(np.int64)
    dF = np.floor(step * 65536.0 + 0.5).astype(np.int64)
    owner = np.repeat(np.arange(len(counts)), counts)
    k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    n = counts[owner]
    F = F0[owner] + k[:, None] * dF[owner]
    uv = F / 65536.0 - 0.5
    return owner, (k + 0.5) / n, F[:, 0], F[:, 1], uv[:, 0], uv[:, 1]


def log_likelihood(poses, body, cameras, edge_maps, silhouette_maps, edge_step_px=5.0,
                   silhouette_grid_px=10.0, use_edges=True, use_silhouettes=True, self_occlusion=False,
                   return_terms=False):
    """(n, 31) poses -> (n,) log-likelihoods; with return_terms also (n, C, 4): w_e, w_s, n_e, n_s."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    n = len(poses)
    frames = ref_body.limb_frames(poses, body.lengths)
    limbs = np.asarray(body.limbs)
    cone = ref_body.limb_lengths(body.lengths)
    terms = np.zeros((n, len(cameras), 4))
    for c, camera in enumerate(cameras):
        cam = CameraModel(camera)
        emap, smap = np.asarray(edge_maps[c]), np.asarray(silhouette_maps[c])
        H, W = emap.shape
        cap = int(np.ceil(2 * np.hypot(W, H) / min(edge_step_px, silhouette_grid_px)))
        (a0, a1, b0, b1), (za, zb), ok = limb_views(frames, limbs, cone, cam)
        quads = np.stack([a0, b0, b1, a1], axis=2)                     # (n, 10, 4, 2)
        mean_depth = 0.5 * (za + zb)
        sums = {"edge": np.zeros(n, dtype=np.int64), "sil": np.zeros(n, dtype=np.int64)}
        counts = {"edge": np.zeros(n), "sil": np.zeros(n)}

        def hidden(pose_idx, limb, u, v, depth):
            out = np.zeros(len(u), dtype=bool)
            if not self_occlusion:
                return out
            for m in range(10):
                if m == limb or (limb, m) in ADJACENT:
                    continue
                near = ok[pose_idx, m] & (mean_depth[pose_idx, m] < depth)
                out |= near & _inside_quad(quads[pose_idx, m], u, v)
            return out

        def accumulate(kind, map_, pose_idx, limb, U, V, u, v, depth):
            skip = hidden(pose_idx, limb, u, v, depth)
            keep = ~skip
            np.add.at(sums[kind], pose_idx[keep], _lookup(map_, U[keep], V[keep]))
            np.add.at(counts[kind], pose_idx[keep], 1)

        for limb in range(10):
            good = np.flatnonzero(ok[:, limb])
            bad = ~ok[:, limb]
            sums["edge"][bad] += 2 * MISS_OUTSIDE
            counts["edge"][bad] += 2
            sums["sil"][bad] += MISS_OUTSIDE
            counts["sil"][bad] += 1
            if len(good) == 0:
                continue
            A0, A1, B0, B1 = a0[good, limb], a1[good, limb], b0[good, limb], b1[good, limb]
            dA, dB = za[good, limb], zb[good, limb]
            if use_edges:
                for p0, p1 in ((A0, B0), (A1, B1)):
                    cnt = _count(np.hypot(*(p1 - p0).T), edge_step_px, cap)
                    owner, t, U, V, u, v = _samples_on_segments(p0, p1, cnt)
                    accumulate("edge", emap, good[owner], limb, U, V, u, v, dA[owner] + t * (dB[owner] - dA[owner]))
            if use_silhouettes:
                length = np.hypot(*(0.5 * (B0 + B1 - A0 - A1)).T)
                width = 0.5 * (np.hypot(*(A0 - A1).T) + np.hypot(*(B0 - B1).T))
                na = _count(length, silhouette_grid_px, cap)
                nw = _count(width, silhouette_grid_px, cap)
                # Column j along the limb at s = (j + 0.5) / nw across it, from the bottom edge to the top
                # edge, with na samples each (the grid of the core, stepped along the limb).
                col_owner = np.repeat(np.arange(len(nw)), nw)
                s_ = (np.arange(nw.sum()) - np.repeat(np.cumsum(nw) - nw, nw) + 0.5) * (1.0 / nw[col_owner])
                bottom = A0[col_owner] + s_[:, None] * (A1 - A0)[col_owner]
                top = B0[col_owner] + s_[:, None] * (B1 - B0)[col_owner]
                owner, t, U, V, u, v = _samples_on_segments(bottom, top, na[col_owner])
                pose = col_owner[owner]
                accumulate("sil", smap, good[pose], limb, U, V, u, v, dA[pose] + t * (dB[pose] - dA[pose]))
        scale = 255.0 * 255.0
        we = np.where(counts["edge"] > 0, sums["edge"] / (scale * np.maximum(counts["edge"], 1)), 0) if use_edges else np.zeros(n)
        ws = np.where(counts["sil"] > 0, sums["sil"] / (scale * np.maximum(counts["sil"], 1)), 0) if use_silhouettes else np.zeros(n)
        terms[:, c] = np.stack([we, ws, counts["edge"], counts["sil"]], axis=1)
    loglik = -(terms[:, :, 0] + terms[:, :, 1]).sum(axis=1)
    return (loglik, terms) if return_terms else loglik
