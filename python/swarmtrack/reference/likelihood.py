"""NumPy reference of the edge + silhouette likelihood (paper Eq. 1-3), vectorised over poses.

Mirrors cpp/src/likelihood.cpp: the same contour points, sample positions, counts and rules for
samples outside the image, behind the camera and hidden by nearer limbs. The limb outlines are float32,
operation for operation as in cpp/kernels/outline_kernels.cpp, so positions agree to the bit.
"""
from __future__ import annotations

import numpy as np

from swarmtrack.reference import body as ref_body
from swarmtrack.reference.camera import MIN_DEPTH, project

# A sample's cost per map value v in units of 1 / 255^2 (cpp/include/swarmtrack/sample_cost.hpp): integers,
# so sums are exact, divided once per camera. The paper's (1 - p)^2 is (255 - v)^2.
COST_SCALE = 255.0 * 255.0


def sample_cost(exponent=2.0):
    """(256,) int64: (1 - v / 255)^exponent in units of 1 / 255^2, rounded; exactly (255 - v)^2 at 2."""
    miss = 255 - np.arange(256)
    if exponent == 2.0:
        return miss * miss
    return np.rint(COST_SCALE * (miss / 255.0) ** exponent).astype(np.int64)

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
        self.max_r2 = monotonic_distortion_r2(self.dist)

    def project(self, X, Y, Z, iz, f=np.float64):
        """Pixels u, v of camera-frame points (X, Y, Z) with iz = 1 / Z, and whether they are usable (in
        front, inside the lens model's range), in the core kernel's operations and order in dtype f."""
        k1, k2, p1, p2, k3 = (f(k) for k in self.dist)
        two = f(2)
        x, y = X * iz, Y * iz
        r2 = x * x + y * y
        radial = f(1) + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + two * p1 * x * y + p2 * (r2 + two * x * x)
        yd = y * radial + p1 * (r2 + two * y * y) + two * p2 * x * y
        u = f(self.fx) * (xd + f(self.alpha) * yd) + f(self.cx)
        v = f(self.fy) * yd + f(self.cy)
        return u, v, (Z >= f(MIN_DEPTH)) & (r2 <= f(self.max_r2))


def limb_views(frames, limbs, cone_lengths, cam, f=np.float64):
    """Contour end points of every limb: a0, a1 (bottom), b0, b1 (top) as (n, 10, 2), axis depths at
    both ends, usable. The operations of the core's outline kernel in its order; in float32 (f) they
    are its results to the bit."""
    R, t = frames[:, :, :3, :3].astype(f), frames[:, :, :3, 3].astype(f)   # (n, 10, 3, 3), (n, 10, 3)
    Rc, Tc = cam.R.astype(f), cam.T.astype(f)

    def to_camera(w):  # a world vector (..., 3) in camera coordinates
        return [Rc[r, 0] * w[..., 0] + Rc[r, 1] * w[..., 1] + Rc[r, 2] * w[..., 2] for r in range(3)]

    X, Y, Z = to_camera(R[..., 0]), to_camera(R[..., 1]), to_camera(R[..., 2])
    origin = [o + Tc[r] for r, o in enumerate(to_camera(t))]
    ends, depth, ok = [], [], np.ones(frames.shape[:2], dtype=bool)
    one, min_depth = f(1), f(MIN_DEPTH)
    for e in (0, 1):
        s = np.asarray(cone_lengths, dtype=f) if e else np.zeros(len(cone_lengths), dtype=f)
        a = (limbs[:, e] * limbs[:, 2]).astype(f)
        b = (limbs[:, e] * limbs[:, 3]).astype(f)
        c = [origin[r] + s * Z[r] for r in range(3)]
        # The viewing ray is tangent to the end ellipse (a cos t, b sin t) where (cos t, sin t) ~ (dy a, -dx b).
        dx = X[0] * c[0] + X[1] * c[1] + X[2] * c[2]
        dy = Y[0] * c[0] + Y[1] * c[1] + Y[2] * c[2]
        ct0, st0 = dy * a, -dx * b
        n2 = ct0 * ct0 + st0 * st0
        inv = one / np.sqrt(np.where(n2 > 0, n2, one))
        ct, st = np.where(n2 > 0, ct0 * inv, one), np.where(n2 > 0, st0 * inv, f(0))
        o = [a * ct * X[r] + b * st * Y[r] for r in range(3)]
        z0, z1 = c[2] + o[2], c[2] - o[2]
        s0, s1 = np.where(z0 >= min_depth, z0, one), np.where(z1 >= min_depth, z1, one)
        inv01 = one / (s0 * s1)
        u0, v0, ok0 = cam.project(c[0] + o[0], c[1] + o[1], z0, s1 * inv01, f)
        u1, v1, ok1 = cam.project(c[0] - o[0], c[1] - o[1], z1, s0 * inv01, f)
        ok &= ok0 & ok1
        ends += [np.stack([u0, v0], axis=-1), np.stack([u1, v1], axis=-1)]
        depth.append(c[2])
    return ends, depth, ok


def _count(length, inv_step, cap):
    """Samples at one per step on a length (the core multiplies by 1 / step: its divider is its bottleneck)."""
    return np.clip(np.ceil(length * inv_step), 1, cap)


def _length(d):
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])


def _lookup(cost, map_, U, V):
    """The cost at fixed-point positions (pixel = F >> 16); outside the image counts as v = 0."""
    H, W = map_.shape
    inside = (U >= 0) & (V >= 0) & (U < W << 16) & (V < H << 16)
    ui = np.where(inside, U >> 16, 0)
    vi = np.where(inside, V >> 16, 0)
    return np.where(inside, cost[map_[vi, ui]], cost[0])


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
    """counts (float32) samples at the centres of equal steps along each float32 segment, stepped in
    16.16 fixed point as the core does: F_k = floor((start + step / 2 + 1/2) 2^16) + k floor(step 2^16 + 1/2),
    in float32 up to the integer steps. Returns pose index, t, U, V, u, v."""
    f = np.float32
    step = (p1 - p0) * (f(1) / counts)[:, None]
    F0 = np.floor((p0 + f(0.5) * step + f(0.5)) * f(65536)).astype(np.int64)
    dF = np.floor(step * f(65536) + f(0.5)).astype(np.int64)
    counts = counts.astype(np.int64)
    owner = np.repeat(np.arange(len(counts)), counts)
    k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    n = counts[owner]
    F = F0[owner] + k[:, None] * dF[owner]
    uv = F / 65536.0 - 0.5
    return owner, (k + 0.5) / n, F[:, 0], F[:, 1], uv[:, 0], uv[:, 1]


def foreground_grid_points(silhouette_map, grid_px=16.0, max_points=16):
    """(u, v) of the map's pixels >= 128 on a grid every grid_px, at most max_points of them
    (cpp/include/swarmtrack/foreground_coverage.hpp)."""
    H, W = silhouette_map.shape
    xs = [x for x in (int(np.floor((i + 0.5) * grid_px)) for i in range(W + 1)) if x < W]
    ys = [y for y in (int(np.floor((j + 0.5) * grid_px)) for j in range(H + 1)) if y < H]
    gy, gx = np.meshgrid(ys, xs, indexing="ij")
    on = silhouette_map[gy, gx] >= 128
    u, v = gx[on].astype(float), gy[on].astype(float)
    if len(u) > max_points:
        keep = np.arange(max_points) * len(u) // max_points
        u, v = u[keep], v[keep]
    return u, v


def _uncovered_share(quads, ok, u, v):
    """(n,): the share of points (u, v) inside no usable limb outline; quads (n, 10, 4, 2) float32 in loop
    order. The core's coverage kernel, operation for operation in float32."""
    n = len(quads)
    if len(u) == 0:
        return np.zeros(n)
    u, v = u.astype(np.float32), v.astype(np.float32)
    covered = np.zeros((n, len(u)), dtype=bool)
    for limb in range(quads.shape[1]):
        q = quads[:, limb]                                   # (n, 4, 2)
        area = np.zeros(n, dtype=np.float32)                 # twice the signed area, edge by edge
        for i in range(4):
            j = (i + 1) % 4
            area = area + (q[:, i, 0] * q[:, j, 1] - q[:, j, 0] * q[:, i, 1])
        sign = np.where(area < 0, np.float32(-1), np.float32(1))[:, None]
        inside = ok[:, limb, None] & np.ones(len(u), dtype=bool)
        for i in range(4):
            p, d = q[:, i, :, None], q[:, (i + 1) % 4, :, None] - q[:, i, :, None]
            cross = (sign * d[:, 0]) * (v - p[:, 1]) - (sign * d[:, 1]) * (u - p[:, 0])
            inside &= cross > 0
        covered |= inside
    return 1.0 - covered.mean(axis=1)


def log_likelihood(poses, body, cameras, edge_maps, silhouette_maps, edge_step_px=5.0,
                   silhouette_grid_px=10.0, use_edges=True, use_silhouettes=True, self_occlusion=False,
                   edge_cost_exponent=2.0, silhouette_cost_exponent=2.0, foreground_weight=0.0,
                   foreground_grid_px=16.0, foreground_points=16, keypoints=None, keypoint_weight=0.0,
                   keypoint_sigma_px=15.0, floor_weight=0.0, floor_z=0.0, floor_scale_mm=50.0, return_terms=False):
    """(n, 31) poses -> (n,) log-likelihoods; with return_terms also (n, C, 6): w_e, w_s, n_e, n_s, w_f, w_k
    (the floor term, once per pose, is in the log-likelihood only).
    keypoints: None or one (k, 4) array per camera, rows (joint, u, v, confidence), as Observation.set_keypoints."""
    costs = {"edge": sample_cost(edge_cost_exponent), "sil": sample_cost(silhouette_cost_exponent)}
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    n = len(poses)
    frames = ref_body.limb_frames(poses, body.lengths)
    limbs = np.asarray(body.limbs)
    cone = ref_body.limb_lengths(body.lengths)
    terms = np.zeros((n, len(cameras), 6))
    joints = ref_body.joint_centres(poses, body.lengths) if keypoints is not None and keypoint_weight > 0 else None
    for c, camera in enumerate(cameras):
        cam = CameraModel(camera)
        emap, smap = np.asarray(edge_maps[c]), np.asarray(silhouette_maps[c])
        H, W = emap.shape
        cap = int(np.ceil(2 * np.hypot(W, H) / min(edge_step_px, silhouette_grid_px)))
        (a0, a1, b0, b1), (za, zb), ok = limb_views(frames, limbs, cone, cam, np.float32)
        # Self-occlusion tests in double, as in the core.
        quads = np.stack([a0, b0, b1, a1], axis=2).astype(float)       # (n, 10, 4, 2)
        za, zb = za.astype(float), zb.astype(float)
        mean_depth = 0.5 * (za + zb)
        f = np.float32
        inv_edge_step, inv_grid_step, cap32 = f(1.0 / edge_step_px), f(1.0 / silhouette_grid_px), f(cap)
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
            np.add.at(sums[kind], pose_idx[keep], _lookup(costs[kind], map_, U[keep], V[keep]))
            np.add.at(counts[kind], pose_idx[keep], 1)

        for limb in range(10):
            good = np.flatnonzero(ok[:, limb])
            bad = ~ok[:, limb]
            sums["edge"][bad] += 2 * costs["edge"][0]
            counts["edge"][bad] += 2
            sums["sil"][bad] += costs["sil"][0]
            counts["sil"][bad] += 1
            if len(good) == 0:
                continue
            A0, A1, B0, B1 = a0[good, limb], a1[good, limb], b0[good, limb], b1[good, limb]
            dA, dB = za[good, limb], zb[good, limb]
            if use_edges:
                for p0, p1 in ((A0, B0), (A1, B1)):
                    cnt = _count(_length(p1 - p0), inv_edge_step, cap32)
                    owner, t, U, V, u, v = _samples_on_segments(p0, p1, cnt)
                    accumulate("edge", emap, good[owner], limb, U, V, u, v, dA[owner] + t * (dB[owner] - dA[owner]))
            if use_silhouettes:
                na = _count(_length(f(0.5) * (B0 + B1 - A0 - A1)), inv_grid_step, cap32)
                nw = _count(f(0.5) * (_length(A0 - A1) + _length(B0 - B1)), inv_grid_step, cap32)
                # Column j along the limb at s = (j + 0.5) / nw across it, from the bottom edge to the top
                # edge, with na samples each (the grid of the core, stepped along the limb).
                nw_int = nw.astype(np.int64)
                col_owner = np.repeat(np.arange(len(nw)), nw_int)
                j = (np.arange(nw_int.sum()) - np.repeat(np.cumsum(nw_int) - nw_int, nw_int)).astype(f)
                s_ = (j + f(0.5)) * (f(1) / nw)[col_owner]
                bottom = A0[col_owner] + s_[:, None] * (A1 - A0)[col_owner]
                top = B0[col_owner] + s_[:, None] * (B1 - B0)[col_owner]
                owner, t, U, V, u, v = _samples_on_segments(bottom, top, na[col_owner])
                pose = col_owner[owner]
                accumulate("sil", smap, good[pose], limb, U, V, u, v, dA[pose] + t * (dB[pose] - dA[pose]))
        scale = COST_SCALE
        we = (np.where(counts["edge"] > 0, sums["edge"] / (scale * np.maximum(counts["edge"], 1)), 0)
              if use_edges else np.zeros(n))
        ws = (np.where(counts["sil"] > 0, sums["sil"] / (scale * np.maximum(counts["sil"], 1)), 0)
              if use_silhouettes else np.zeros(n))
        wf = np.zeros(n)
        if foreground_weight > 0:
            points = foreground_grid_points(smap, foreground_grid_px, foreground_points)
            wf = foreground_weight * _uncovered_share(np.stack([a0, b0, b1, a1], axis=2), ok, *points)
        wk = np.zeros(n)
        if joints is not None and len(keypoints[c]):
            k = np.asarray(keypoints[c], dtype=float)
            uv, in_front = project(joints[:, k[:, 0].astype(int)].reshape(-1, 3), camera.fx, camera.fy, camera.cx,
                                   camera.cy, camera.alpha, camera.dist, camera.R, camera.T)
            d2 = ((uv.reshape(n, len(k), 2) - k[:, 1:3]) ** 2).sum(-1)
            cost = np.where(in_front.reshape(n, len(k)), 1 - np.exp(-d2 / (2 * keypoint_sigma_px**2)), 1.0)
            wk = keypoint_weight * (cost * k[:, 3]).sum(1) / k[:, 3].sum()
        terms[:, c] = np.stack([we, ws, counts["edge"], counts["sil"], wf, wk], axis=1)
    loglik = -(terms[:, :, 0] + terms[:, :, 1] + terms[:, :, 4] + terms[:, :, 5]).sum(axis=1)
    if floor_weight > 0:
        ankles = ref_body.joint_centres(poses, body.lengths)[:, [4, 7], 2]   # left and right ankle, z up
        loglik = loglik - floor_weight * ((np.maximum(0.0, floor_z - ankles) / floor_scale_mm) ** 2).sum(1)
    return (loglik, terms) if return_terms else loglik
