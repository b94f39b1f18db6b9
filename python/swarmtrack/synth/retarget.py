"""Retargeting real motion onto the Brown 31-DOF model.

A motion source (deepmimic.py, bvh.py) gives a `SkeletonClip`: joint positions over time in our world
frame (mm, z up), in the order of `swarmtrack.body.JOINT_NAMES`, NaN for joints the source lacks. The
clip's bone lengths give the subject's body (`body_for_clip`), and each frame's pose is the least-squares
fit of the model's joint centres to the clip's joints within the joint limits (scipy least_squares with
bounds, started from the previous frame so the heading unwraps and the fit follows the motion).

Sampling a clip at other times (`SkeletonClip.sample`) interpolates positions; a looping clip repeats with
its root displacement accumulated per cycle (bent onto a circle when a straight path would leave the
capture volume), a non-looping clip plays back and forth. `Retargeted.place` moves the motion into the
capture volume (centred on the origin, a yaw from the seed, the lowest ankle at the sole height).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from swarmtrack.body import JOINT_NAMES, BodyModel

J = {name: i for i, name in enumerate(JOINT_NAMES)}
# Brown length index -> (joint a, joint b) whose distance it is.
_LENGTH_BONES = {0: ("pelvis", "thorax"), 1: ("pelvis", "left_hip"), 2: ("left_hip", "left_knee"),
                 3: ("left_knee", "left_ankle"), 5: ("pelvis", "right_hip"), 6: ("right_hip", "right_knee"),
                 7: ("right_knee", "right_ankle"), 9: ("thorax", "left_shoulder"),
                 10: ("left_shoulder", "left_elbow"), 11: ("left_elbow", "left_wrist"),
                 13: ("thorax", "right_shoulder"), 14: ("right_shoulder", "right_elbow"),
                 15: ("right_elbow", "right_wrist"), 17: ("thorax", "head_top")}
CAPTURE_HALF_EXTENT = 1300.0   # mm: a straight path longer than twice this is bent onto a circle


def _mirror_index():
    idx = []
    for n in JOINT_NAMES:
        if n.startswith("left_"):
            idx.append(J["right_" + n[5:]])
        elif n.startswith("right_"):
            idx.append(J["left_" + n[6:]])
        else:
            idx.append(J[n])
    return np.array(idx)


def _rotz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class SkeletonClip:
    """Joint positions (T, 16, 3) in mm, z up, JOINT_NAMES order (NaN where unknown), at `times` (s)."""
    positions: np.ndarray
    times: np.ndarray
    loop: bool = False
    name: str = "clip"

    def __post_init__(self):
        self.positions = np.asarray(self.positions, dtype=float)
        self.times = np.asarray(self.times, dtype=float)
        if self.positions.ndim != 3 or self.positions.shape[1:] != (16, 3) or len(self.positions) < 2:
            raise ValueError(f"clip {self.name}: expected positions (T >= 2, 16, 3), got {self.positions.shape}")
        if self.times.shape != (len(self.positions),) or np.any(np.diff(self.times) <= 0):
            raise ValueError(f"clip {self.name}: times must increase, one per frame")
        for n in ("pelvis", "left_hip", "right_hip", "thorax"):
            if not np.all(np.isfinite(self.positions[:, J[n]])):
                raise ValueError(f"clip {self.name}: joint {n} is needed in every frame")

    @property
    def fps(self) -> float:
        return (len(self.times) - 1) / (self.times[-1] - self.times[0])

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    def mirrored(self) -> "SkeletonClip":
        """Left and right swapped and reflected through the x-z plane (a different but valid motion)."""
        p = self.positions[:, _mirror_index()].copy()
        p[..., 1] *= -1
        return SkeletonClip(p, self.times.copy(), self.loop, self.name + "-mirrored")

    def _cycle_transform(self):
        """Yaw and xy shift taking the first frame's root onto the last's (for looping clips)."""
        yaw = [_heading(self.positions[k]) for k in (0, -1)]
        dpsi = np.angle(np.exp(1j * (yaw[1] - yaw[0])))
        Rz = _rotz(dpsi)
        d = self.positions[-1, J["pelvis"]] - Rz @ self.positions[0, J["pelvis"]]
        d[2] = 0.0
        return Rz, d

    def sample(self, times) -> np.ndarray:
        """Positions (n, 16, 3) at clip times (s from the clip's start): interpolated, looped or mirrored
        back in time past the end, as the clip's loop mode says."""
        times = np.asarray(times, dtype=float)
        D = self.duration
        t0 = self.times[0]
        out = np.empty((len(times), 16, 3))
        if self.loop:
            Rz, d = self._cycle_transform()
            k = np.floor(times / D).astype(int)
            tau = times - k * D
        else:
            period = np.mod(times, 2 * D)
            tau = np.where(period <= D, period, 2 * D - period)
            k = np.zeros(len(times), int)
        base = np.empty_like(out)
        for j in range(16):
            for a in range(3):
                base[:, j, a] = np.interp(tau + t0, self.times, self.positions[:, j, a])
        if not self.loop:
            return base
        # Close the loop: mocap cycles never end exactly where they start, so spread the mismatch between
        # the last frame and the (moved) first frame linearly over the cycle; no jump at the seam.
        closing = (self.positions[0] @ Rz.T + d) - self.positions[-1]
        base += (tau / D)[:, None, None] * np.nan_to_num(closing)[None]
        # Apply the per-cycle transform k times (k may be negative for negative times).
        for kk in np.unique(k):
            M, off = np.eye(3), np.zeros(3)
            step = (Rz, d) if kk >= 0 else (Rz.T, -Rz.T @ d)
            for _ in range(abs(int(kk))):
                M, off = step[0] @ M, step[0] @ off + step[1]
            sel = k == kk
            out[sel] = base[sel] @ M.T + off
        return out

    def retarget(self, body: BodyModel | None = None) -> "Retargeted":
        """Fit the model (default: a body with this clip's bone lengths) to every clip frame."""
        body = body_for_clip(self) if body is None else body
        poses, err = fit_poses(body, self.positions)
        return Retargeted(self, body, poses, err)


def _heading(points):
    """Facing direction (yaw, rad) of one frame of joints: perpendicular to the hips, horizontal."""
    left = points[J["left_hip"]] - points[J["right_hip"]]
    return float(np.arctan2(left[1], left[0]) - np.pi / 2)


def body_for_clip(clip: SkeletonClip, template: BodyModel | None = None) -> BodyModel:
    """A body model with the clip's bone lengths (medians over frames); radii scale with the size."""
    template = BodyModel.default() if template is None else template
    L = template.lengths.copy()
    for li, (a, b) in _LENGTH_BONES.items():
        d = np.linalg.norm(clip.positions[:, J[a]] - clip.positions[:, J[b]], axis=1)
        d = d[np.isfinite(d)]
        if len(d):
            L[li] = np.median(d)
    leg = (L[2] + L[3] + L[6] + L[7]) / 2
    scale = leg / ((template.lengths[2] + template.lengths[3] + template.lengths[6] + template.lengths[7]) / 2)
    for li in (4, 8, 12, 16):
        L[li] = template.lengths[li] * scale
    limbs = template.limbs.copy()
    limbs[:, :2] *= scale
    return BodyModel(limbs, L, template.motion_std, template.lower, template.upper)


def _root_guess(body, points, q_prev=None):
    """A pose with the root placed and oriented from the pelvis, hips and thorax; the rest from q_prev."""
    q = body.default_pose() if q_prev is None else q_prev.copy()
    up = points[J["thorax"]] - points[J["pelvis"]]
    left = points[J["left_hip"]] - points[J["right_hip"]]
    z = up / np.linalg.norm(up)
    y = left - z * (left @ z)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R = np.stack([x, y, z], axis=1)
    # R = Rz(c) Rx(a) Ry(b): R[2,1] = sin a, R[2,0] = -cos a sin b, R[2,2] = cos a cos b, R[0,1] = -sin c cos a.
    a = np.arcsin(np.clip(R[2, 1], -1, 1))
    b = np.arctan2(-R[2, 0], R[2, 2])
    c = np.arctan2(-R[0, 1], R[1, 1])
    q[0:3] = a, b, c
    q[3:6] = points[J["pelvis"]]
    return q


def fit_poses(body: BodyModel, positions, max_nfev=60, retry_mm=8.0):
    """Least-squares poses (T, 31) within the joint limits and per-joint errors (T, 16) in mm (NaN where
    the clip has no joint). Each frame starts from the previous frame's fit."""
    positions = np.asarray(positions, dtype=float)
    lo, hi = body.lower.copy(), body.upper.copy()
    T = len(positions)
    poses = np.empty((T, 31))
    errors = np.full((T, 16), np.nan)
    # The Brown neck joint coincides with the thorax: fit it once.
    use = np.isfinite(positions).all(axis=2)
    use[:, J["neck"]] = False
    steps = np.full(31, 1e-6)
    steps[3:6] = 1e-3
    q_prev = None
    for t in range(T):
        target = positions[t]
        m = use[t]
        if q_prev is None:
            x0 = _root_guess(body, target)
        else:
            x0 = q_prev.copy()
            # Follow the heading when the clip spins quickly (keeps the unwrapped yaw continuous).
            guess = _root_guess(body, target, q_prev)
            x0[2] = q_prev[2] + np.angle(np.exp(1j * (guess[2] - q_prev[2])))
            x0[3:6] = target[J["pelvis"]]

        def residual(q):
            return (body.joint_centres(q)[m] - target[m]).ravel()

        def jacobian(q):
            Q = np.tile(q, (32, 1))
            Q[1:] += np.diag(steps)
            Q[1:] = np.minimum(Q[1:], hi)
            h = Q[1:].diagonal() - q
            h = np.where(np.abs(h) < 1e-12, -steps, h)
            Q[1:] = q + np.diag(h)
            jc = body.joint_centres(Q)[:, m].reshape(32, -1)
            return ((jc[1:] - jc[0]) / h[:, None]).T

        def solve(start):
            return least_squares(residual, np.clip(start, lo + 1e-9, hi - 1e-9), jac=jacobian, bounds=(lo, hi),
                                 method="trf", x_scale="jac", max_nfev=max_nfev, xtol=1e-8, ftol=1e-8)

        sol = solve(x0)
        if np.sqrt(2 * sol.cost / max(m.sum(), 1)) > retry_mm:
            # Stuck in a poor basin (fast motion, Euler-angle folds): restart from the root estimate with
            # the previous limbs, and from the root estimate with the default limbs; keep the best.
            guess = _root_guess(body, target, None)
            guess[2] = x0[2] + np.angle(np.exp(1j * (guess[2] - x0[2])))
            starts = [guess]
            if q_prev is not None:
                mixed = q_prev.copy()
                mixed[:6] = guess[:6]
                starts.append(mixed)
            for start in starts:
                alt = solve(start)
                if alt.cost < sol.cost:
                    sol = alt
        q_prev = sol.x
        poses[t] = sol.x
        errors[t, m] = np.linalg.norm(body.joint_centres(sol.x)[m] - target[m], axis=1)
    return poses, errors


@dataclass
class Retargeted:
    """A clip fitted onto a body: poses at the clip's frames and the per-joint fit errors (mm)."""
    clip: SkeletonClip
    body: BodyModel
    poses: np.ndarray
    errors: np.ndarray
    seed: int = 0
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def mean_error_mm(self) -> float:
        """Mean joint distance after the fit over all frames and fitted joints."""
        return float(np.nanmean(self.errors))

    def _placed_positions(self, clip, frames, fps, time_offset=0.0, yaw=None, body=None):
        times = time_offset + np.arange(frames) / fps
        p = clip.sample(times)
        p = _bend_if_needed(p)
        # Centre the path on the capture volume, rotate by a yaw, put the lowest ankle at the sole height.
        centre = np.nanmean(p[:, J["pelvis"]], axis=0)
        p = p - np.array([centre[0], centre[1], 0.0])
        if yaw is None:
            yaw = np.random.default_rng(np.random.SeedSequence([self.seed, 7701])).uniform(0, 2 * np.pi)
        p = p @ _rotz(yaw).T
        body = self.body if body is None else body
        sole = 0.095 * (body.lengths[2] + body.lengths[3])
        ankles = p[:, [J["left_ankle"], J["right_ankle"]], 2]
        p[..., 2] += sole - np.nanmin(ankles)
        return p

    def resample(self, frames, fps, place=True, body=None, time_offset=0.0, yaw=None) -> np.ndarray:
        """Poses (frames, 31) at `fps`, fitted to the clip sampled at those times and placed in the
        capture volume; `body` (default the fitted body) must have the clip's lengths to fit well."""
        body = self.body if body is None else body
        if place:
            p = self._placed_positions(self.clip, frames, fps, time_offset, yaw, body)
        else:
            p = self.clip.sample(time_offset + np.arange(frames) / fps)
        poses, err = fit_poses(body, p)
        self._cache["last_resample_error_mm"] = float(np.nanmean(err))
        return poses

    def training_segments(self, fps, body=None, test_frames=200) -> list:
        """Training motion that is not the test motion: the clip time-warped (0.85x and 1.15x speed) and
        mirrored, each from a different start and heading. Returns a list of pose arrays."""
        body = self.body if body is None else body
        n = max(int(round(self.clip.duration * fps)), 60, min(test_frames, 400))
        out = []
        for k, (speed, clip) in enumerate(((0.85, self.clip), (1.15, self.clip.mirrored()))):
            fps_eff = fps / speed   # sampling the clip at fps/speed plays it at `speed`
            p = self._placed_positions(clip, n, fps_eff, time_offset=0.37 * clip.duration * (k + 1),
                                       yaw=1.3 + 2.1 * k, body=body)
            out.append(fit_poses(body, p)[0])
        return out


def _bend_if_needed(p):
    """Bend a long straight path onto a circle (rigidly per frame) so it stays in the capture volume."""
    pelvis = p[:, J["pelvis"], :2]
    disp = pelvis - pelvis[0]
    extent = np.linalg.norm(pelvis.max(axis=0) - pelvis.min(axis=0))
    if extent <= 2 * CAPTURE_HALF_EXTENT:
        return p
    f = disp[-1] / max(np.linalg.norm(disp[-1]), 1e-9)      # overall walking direction
    left = np.array([-f[1], f[0]])
    R = CAPTURE_HALF_EXTENT * 0.9
    s = disp @ f                                              # progress along the path
    c = pelvis[0] + R * left
    out = np.empty_like(p)
    for t in range(len(p)):
        Rz = _rotz(s[t] / R)
        shift = np.array([*(s[t] * f + pelvis[0] - c), 0.0])
        out[t] = (p[t] - np.array([*pelvis[0], 0.0]) - np.array([*(s[t] * f), 0.0]) +
                  np.array([*(pelvis[0] - c), 0.0])) @ Rz.T + np.array([*c, 0.0])
        del shift
    return out


def motion_from_file(path) -> SkeletonClip:
    """Read a motion file by its extension: DeepMimic (.txt, .json) or BVH (.bvh)."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext == ".bvh":
        from swarmtrack.synth.bvh import read_bvh
        return read_bvh(path)
    if ext in (".txt", ".json"):
        from swarmtrack.synth.deepmimic import read_deepmimic
        return read_deepmimic(path)
    raise ValueError(f"{path}: unknown motion file type {ext!r} (expected .bvh, or DeepMimic .txt/.json)")
