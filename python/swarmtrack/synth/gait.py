"""A procedural walk in a circle with a turn around, as in the Brown and HumanEva walking sequences.

Joint angles follow textbook gait curves (hip flexion about cos of the stride phase, a stance and a swing
knee flexion peak, arms swinging against the legs, pelvis bob, sway and yaw, counter-rotating thorax).
Natural variation comes from smooth random processes (random sinusoids keyed by the seed) on step length,
cadence, arm swing and posture. Midway the person slows, turns on the spot by 180 degrees (the body
occludes itself in some views) and walks back the other way round the circle. Feet are kept on the floor.

DOF signs of the Brown model (checked against the forward kinematics, facing +x):
hip flexion +q7 / +q11, knee flexion -q9 / -q13, shoulder flexion -q17 / +q23 about the hanging -pi/2 / +pi/2,
elbow flexion -q19 / +q25, thorax lean +q26, twist +q27, pelvis heading +q2 (counter-clockwise).
"""
from __future__ import annotations

import numpy as np

from swarmtrack.body import BodyModel

_BASE_STRIDE = 1400.0   # mm, two steps of a relaxed walk for a leg of 870 mm


class _Smooth:
    """A smooth zero-mean random function of time (sum of random sinusoids), unit std."""

    def __init__(self, rng, n=4, fmin=0.05, fmax=0.6):
        self.f = rng.uniform(fmin, fmax, n)
        self.ph = rng.uniform(0, 2 * np.pi, n)
        self.n = n

    def __call__(self, s):
        s = np.asarray(s, dtype=float)[..., None]
        return np.sin(2 * np.pi * self.f * s + self.ph).sum(axis=-1) * np.sqrt(2.0 / self.n)


def _bump(cyc, centre, width):
    """A periodic Gaussian bump on the stride cycle (cyc in [0, 1))."""
    d = (cyc - centre + 0.5) % 1.0 - 0.5
    return np.exp(-0.5 * (d / width) ** 2)


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def walk_circle(body: BodyModel, n_frames: int, fps=60.0, seed=0, radius=1100.0, turn=True,
                speed=1.0, variation=1.0, start_angle=None) -> np.ndarray:
    """Poses (n_frames, 31) of a walk round a circle of `radius` mm about the origin.

    speed scales the walking pace (1 is a relaxed walk of about 1 m/s); variation scales the natural
    step-to-step variation (0 gives a perfectly regular gait); turn adds the turn around in the middle.
    """
    if n_frames < 1:
        raise ValueError(f"walk: need at least one frame, got {n_frames}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 7601]))
    noise = {k: _Smooth(rng) for k in ("stride", "cadence", "arms", "lean", "head", "abd", "elbow", "twist")}
    small = [_Smooth(rng, fmin=0.1, fmax=1.0) for _ in range(10)]
    s = np.arange(n_frames) / fps                       # seconds
    v = variation
    leg = body.lengths[2] + body.lengths[3]
    # Stride (two steps) length and cadence, varying from step to step.
    stride = speed * _BASE_STRIDE * (leg / 870.0) * (1 + 0.07 * v * noise["stride"](s))   # mm
    cadence = (0.9 + 0.06 * (speed - 1)) * (1 + 0.04 * v * noise["cadence"](s))             # strides / s

    # The turn: u goes 0 -> 1 over the turn window; the walking direction along the circle is cos(pi u).
    # A real turn takes about 1.2 s whatever the sequence length; sequences too short for one walk on.
    T = s[-1] if n_frames > 1 else 0.0
    if turn and T >= 2.4:
        t0, dur = 0.45 * T, 1.2
        x = np.clip((s - t0) / dur, 0, 1)
        u = x * x * (3 - 2 * x)
    else:
        u = np.zeros_like(s)
    direction = np.cos(np.pi * u)
    pace = 0.35 + 0.65 * np.abs(direction)              # shorter steps while turning
    stride = stride * pace
    dt = 1.0 / fps
    phase = 2 * np.pi * np.concatenate([[0.0], np.cumsum(cadence[:-1] * dt)]) + rng.uniform(0, 2 * np.pi)
    ground_speed = stride * cadence * direction          # mm/s along the circle (signed)
    theta0 = rng.uniform(0, 2 * np.pi) if start_angle is None else float(start_angle)
    theta = theta0 + np.concatenate([[0.0], np.cumsum(ground_speed[:-1] * dt)]) / radius
    heading = theta + np.pi / 2 + np.pi * u              # tangent, flipped through the turn

    cyc = (phase / (2 * np.pi)) % 1.0
    q = np.tile(body.default_pose(), (n_frames, 1))
    amp = np.clip(stride / (_BASE_STRIDE * leg / 870.0), 0.2, 1.6)       # joint amplitudes grow with step length
    arms = amp * (1 + 0.15 * v * noise["arms"](s))
    for side, offset in ((0, 0.0), (1, 0.5)):            # left leg leads by half a stride
        c = (cyc + offset) % 1.0
        hip = 0.1 * amp + 0.3 * amp * np.cos(2 * np.pi * (c - 0.85))
        knee = 0.07 + 0.2 * amp * _bump(c, 0.12, 0.07) + 0.95 * amp * _bump(c, 0.72, 0.1)
        abd = 0.03 + 0.02 * v * noise["abd"](s)
        # Arms swing against the same-side leg, the elbow bends more as the arm swings forward.
        swing = -0.22 * arms * np.cos(2 * np.pi * (c - 0.85))
        elbow = 0.3 + 0.1 * v * noise["elbow"](s) + 0.25 * np.clip(swing, 0, None)
        if side == 0:
            q[:, 7], q[:, 9], q[:, 6] = hip, -knee, abd + 0.01 * side
            q[:, 17] = -np.pi / 2 - swing
            q[:, 19] = -elbow
            q[:, 16] = 0.12
        else:
            q[:, 11], q[:, 13], q[:, 10] = hip, -knee, -abd
            q[:, 23] = np.pi / 2 + swing
            q[:, 25] = elbow
            q[:, 22] = 0.12
    # Pelvis: yaw with the swinging leg, slight roll, forward lean; thorax counter-rotates.
    pelvis_yaw = 0.08 * amp * np.sin(2 * np.pi * cyc)
    q[:, 2] = np.unwrap(heading) + pelvis_yaw
    q[:, 0] = 0.03 * amp * np.sin(4 * np.pi * cyc)
    q[:, 1] = 0.04 + 0.02 * v * noise["lean"](s)
    q[:, 27] = -0.8 * pelvis_yaw + 0.03 * v * noise["twist"](s)
    q[:, 26] = 0.03
    # Head looks slightly into the circle and wanders.
    q[:, 30] = 0.12 * direction + 0.08 * v * noise["head"](s)
    q[:, 29] = -0.05 + 0.04 * v * noise["head"](s + 3.0)
    # Small wandering of the DOFs a walk hardly uses (twists, clavicles, head roll): nobody holds them still.
    for k, (dof, scale) in enumerate(((8, 0.05), (12, 0.05), (18, 0.08), (24, 0.08), (14, 0.03), (15, 0.03),
                                      (20, 0.03), (21, 0.03), (28, 0.03), (0, 0.01))):
        q[:, dof] += v * scale * small[k](s)
    # Position on the circle; lateral sway of the pelvis.
    sway = 15.0 * amp * np.sin(2 * np.pi * cyc)
    q[:, 3] = radius * np.cos(theta) - sway * np.sin(heading)
    q[:, 4] = radius * np.sin(theta) + sway * np.cos(heading)
    q = np.clip(q, body.lower, body.upper)
    # Height from the feet in contact: each stance foot's ankle should be at the sole height, plus the heel
    # rise of late stance (the model has no ankle DOF), weighted by how much the foot is in stance.
    jc = body.joint_centres(q)
    z = jc[:, [body_joint("left_ankle"), body_joint("right_ankle")], 2]
    sole = _ankle_height(body)
    w = np.empty_like(z)
    need = np.empty_like(z)
    for k, off in enumerate((0.0, 0.5)):
        c = (cyc + off) % 1.0
        w[:, k] = _smoothstep(c / 0.08) * (1 - _smoothstep((c - 0.5) / 0.12)) + 1e-3
        need[:, k] = sole + 60.0 * amp * _smoothstep((c - 0.3) / 0.3) - z[:, k]
    corr = np.sum(w * need, axis=1) / w.sum(axis=1)
    corr = np.maximum(corr, sole - z.min(axis=1) - 10.0)    # never more than 1 cm into the floor
    q[:, 5] += corr
    return q


def place_on_floor(body: BodyModel, poses, sole=None, rise=None, smooth=5) -> np.ndarray:
    """Raise or lower each pose so that its lowest ankle is `sole` mm above the floor (z = 0).

    sole defaults to the ankle height above the sole of the rendered feet; rise (T, 2) lets each ankle sit
    higher (heel off); the correction is smoothed over `smooth` frames so the pelvis moves smoothly.
    """
    poses = np.array(poses, dtype=float)
    if sole is None:
        sole = _ankle_height(body)
    jc = body.joint_centres(poses)
    idx = [body_joint("left_ankle"), body_joint("right_ankle")]
    z = jc[:, idx, 2] - (0.0 if rise is None else rise)
    corr = sole - z.min(axis=1)
    if smooth > 1 and len(corr) > smooth:
        pad = smooth // 2
        corr = np.convolve(np.pad(corr, pad, mode="edge"), np.ones(smooth) / smooth, mode="valid")[:len(corr)]
    poses[:, 5] += corr
    return poses


def _ankle_height(body):
    """Ankle height above the sole: a fixed fraction of the leg, as for the rendered feet."""
    return 0.095 * (body.lengths[2] + body.lengths[3])


def body_joint(name):
    from swarmtrack.body import JOINT_NAMES
    return JOINT_NAMES.index(name)
