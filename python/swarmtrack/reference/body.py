"""NumPy reference of the Brown 31-DOF body model (docs/design.md#body-model).

Written for readability, not speed: every transform is an explicit (n, 4, 4) matrix product, in the
order docs/design.md states it. The C++ core is cross-checked against these functions.
"""
from __future__ import annotations

import numpy as np

N_DOF = 31
N_LIMBS = 10
LIMB_NAMES = ("torso", "left_thigh", "left_shin", "right_thigh", "right_shin",
              "left_upper_arm", "left_forearm", "right_upper_arm", "right_forearm", "head")
# Limbs that share a joint; the self-intersection test skips these pairs.
ADJACENT_LIMBS = frozenset({(0, 1), (1, 2), (0, 3), (3, 4), (0, 5), (5, 6), (0, 7), (7, 8), (0, 9)})
JOINT_NAMES = ("pelvis", "thorax", "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee",
               "right_ankle", "left_shoulder", "left_elbow", "left_wrist", "right_shoulder",
               "right_elbow", "right_wrist", "neck", "head_top")


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(np.shape(a) + (4, 4))
    m[..., 0, 0] = 1
    m[..., 1, 1], m[..., 1, 2], m[..., 2, 1], m[..., 2, 2] = c, -s, s, c
    m[..., 3, 3] = 1
    return m


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(np.shape(a) + (4, 4))
    m[..., 1, 1] = 1
    m[..., 0, 0], m[..., 0, 2], m[..., 2, 0], m[..., 2, 2] = c, s, -s, c
    m[..., 3, 3] = 1
    return m


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(np.shape(a) + (4, 4))
    m[..., 2, 2] = 1
    m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1] = c, -s, s, c
    m[..., 3, 3] = 1
    return m


def euler_zxy(a, b, c):
    """E(a, b, c) = Rz(c) Rx(a) Ry(b), as (..., 4, 4)."""
    return _rz(c) @ _rx(a) @ _ry(b)


def translation(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def _const(rot3):
    m = np.eye(4)
    m[:3, :3] = rot3
    return m


RY180 = _const(np.diag([-1.0, 1.0, -1.0]))
RX180 = _const(np.diag([1.0, -1.0, -1.0]))
RXM90 = _rx(np.array(-np.pi / 2))
RXP90 = _rx(np.array(np.pi / 2))
RYM90 = _ry(np.array(-np.pi / 2))
RARM = RXM90 @ _const(np.diag([-1.0, -1.0, 1.0])) @ RYM90


def limb_lengths(lengths):
    """Signed cone length of each limb along its local z (arms run along -z)."""
    L = lengths
    return np.array([L[0], L[2], L[3], L[6], L[7], -L[10], -L[11], -L[14], -L[15], L[17]])


def kinematic_frames(poses, lengths):
    """All frames of the chain: dict name -> (n, 4, 4) world_from_frame."""
    q = np.atleast_2d(np.asarray(poses, dtype=float))
    L = lengths
    zero = np.zeros(len(q))
    inv = np.linalg.inv
    P = euler_zxy(q[:, 0], q[:, 1], q[:, 2])
    P[:, :3, 3] = q[:, 3:6]
    f = {"P": P}
    f["Lth"] = P @ RY180 @ translation(0, L[1], 0) @ inv(euler_zxy(q[:, 6], q[:, 7], q[:, 8]))
    f["Lsh"] = f["Lth"] @ translation(0, 0, L[2]) @ inv(euler_zxy(zero, q[:, 9], zero))
    f["Rth"] = P @ RY180 @ translation(0, -L[5], 0) @ inv(euler_zxy(q[:, 10], q[:, 11], q[:, 12]))
    f["Rsh"] = f["Rth"] @ translation(0, 0, L[6]) @ inv(euler_zxy(zero, q[:, 13], zero))
    f["Th"] = P @ RX180 @ inv(euler_zxy(zero, q[:, 26], q[:, 27])) @ translation(0, 0, -L[0])
    f["Lcl"] = f["Th"] @ RXM90 @ inv(euler_zxy(q[:, 14], q[:, 15], zero)) @ translation(0, 0, -L[9])
    f["Lua"] = f["Lcl"] @ RARM @ inv(euler_zxy(q[:, 16], q[:, 17], q[:, 18]))
    f["Lfa"] = f["Lua"] @ translation(0, 0, -L[10]) @ inv(euler_zxy(zero, q[:, 19], zero))
    f["Rcl"] = f["Th"] @ RXP90 @ inv(euler_zxy(q[:, 20], q[:, 21], zero)) @ translation(0, 0, -L[13])
    f["Rua"] = f["Rcl"] @ RARM @ inv(euler_zxy(q[:, 22], q[:, 23], q[:, 24]))
    f["Rfa"] = f["Rua"] @ translation(0, 0, -L[14]) @ inv(euler_zxy(zero, q[:, 25], zero))
    f["Hd"] = f["Th"] @ RX180 @ inv(euler_zxy(q[:, 28], q[:, 29], q[:, 30]))
    return f


LIMB_FRAME_NAMES = ("P", "Lth", "Lsh", "Rth", "Rsh", "Lua", "Lfa", "Rua", "Rfa", "Hd")


def limb_frames(poses, lengths):
    """(n, 31) -> (n, 10, 4, 4) world_from_limb (without the elliptical x/y scaling)."""
    f = kinematic_frames(poses, lengths)
    return np.stack([f[name] for name in LIMB_FRAME_NAMES], axis=1)


def _point(frame, z):
    return frame[:, :3, 3] + z * frame[:, :3, 2]


def joint_centres(poses, lengths):
    """(n, 31) -> (n, 16, 3) in the order of JOINT_NAMES."""
    f = kinematic_frames(poses, lengths)
    L = lengths
    o = lambda name: f[name][:, :3, 3]  # noqa: E731 - frame origin
    pts = [o("P"), _point(f["P"], L[0]), o("Lth"), o("Lsh"), _point(f["Lsh"], L[3]),
           o("Rth"), o("Rsh"), _point(f["Rsh"], L[7]), o("Lua"), o("Lfa"), _point(f["Lfa"], -L[11]),
           o("Rua"), o("Rfa"), _point(f["Rfa"], -L[15]), o("Hd"), _point(f["Hd"], L[17])]
    return np.stack(pts, axis=1)


# The 15 HumanEva markers as joint-centre indices; the neck/thorax marker is the pair (torso top,
# head base) and is placed at their midpoint.
MARKER_JOINTS = (None, 0, 8, 9, 10, 11, 12, 13, 2, 3, 4, 5, 6, 7, 15)


def markers(poses, lengths):
    """(n, 31) -> (n, 15, 3) in the HumanEva order."""
    j = joint_centres(poses, lengths)
    out = np.empty((len(j), 15, 3))
    out[:, 0] = 0.5 * (j[:, 1] + j[:, 14])
    for m, idx in enumerate(MARKER_JOINTS[1:], start=1):
        out[:, m] = j[:, idx]
    return out


def within_limits(poses, lower, upper):
    q = np.atleast_2d(poses)
    return np.all((q >= lower) & (q <= upper), axis=1)


def _segment_distance(p0, p1, q0, q1):
    """Closest points of segments p0-p1 and q0-q1: returns (distance, s, t) with s, t in [0, 1].

    Brute force over a fine parameter grid followed by a local refinement; slow but obviously right.
    """
    s = np.linspace(0.0, 1.0, 201)
    a = p0[None, :] + s[:, None] * (p1 - p0)[None, :]
    b = q0[None, :] + s[:, None] * (q1 - q0)[None, :]
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    si, tj = s[i], s[j]
    # Refine by alternating exact projections (convex problem, converges from the grid optimum).
    for _ in range(50):
        u = p1 - p0
        v = q1 - q0
        qb = q0 + tj * v
        si = np.clip(np.dot(qb - p0, u) / max(np.dot(u, u), 1e-12), 0, 1)
        pa = p0 + si * u
        tj = np.clip(np.dot(pa - q0, v) / max(np.dot(v, v), 1e-12), 0, 1)
    pa, qb = p0 + si * (p1 - p0), q0 + tj * (q1 - q0)
    return np.linalg.norm(pa - qb), si, tj


def limbs_intersect(frames, limb_params, cone_lengths, i, j):
    """Inscribed circular cones of limbs i and j overlap (axis distance below the sum of radii).

    The radius of a limb at a point of its axis is the smaller elliptical semi-axis there, so only
    clear interpenetration is flagged.
    """
    def axis(k):
        o, z = frames[k, :3, 3], frames[k, :3, 2]
        return o, o + cone_lengths[k] * z

    def radius(k, t):
        bottom, top, xs, ys = limb_params[k]
        return min(xs, ys) * (bottom + t * (top - bottom))

    d, s, t = _segment_distance(*axis(i), *axis(j))
    return d < radius(i, s) + radius(j, t)


def self_intersecting(poses, limb_params, lengths):
    frames = limb_frames(poses, lengths)
    cl = limb_lengths(lengths)
    out = np.zeros(len(frames), dtype=bool)
    for n in range(len(frames)):
        out[n] = any(limbs_intersect(frames[n], limb_params, cl, i, j)
                     for i in range(N_LIMBS) for j in range(i + 1, N_LIMBS)
                     if (i, j) not in ADJACENT_LIMBS)
    return out
