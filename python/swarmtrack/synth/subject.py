"""The rendered subject: a richer body than the tracker's ten cones.

Each body part is a capsule between two ellipsoids (an elliptical cross-section whose radii vary along the
part, with rounded ends) carried by one limb frame of the Brown model. Parts add feet, hands, a neck, hair,
rounded joints, muscle bulges and clothing boundaries (sleeves, a chest print), so the rendered silhouette
and edges differ from the cones the tracker searches with, as real people differ from the model.

Part coordinates are given in a canonical limb frame (f: forward, s: the subject's left, a: along the limb,
from the joint at a = 0 towards the limb's far end at a = length), converted once into each limb's own
local frame using the default pose.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarmtrack.body import BodyModel

MATERIALS = ("skin", "shirt", "trousers", "shoes", "hair", "print")

# Limb indices of the Brown model (docs/design.md#shape-parameters).
TORSO, L_THIGH, L_SHIN, R_THIGH, R_SHIN, L_UARM, L_FARM, R_UARM, R_FARM, HEAD = range(10)
# Length index of each limb's cone (L[...]): torso L0, thighs L2/L6, shins L3/L7, arms L10/L11/L14/L15, head L17.
LIMB_LENGTH_INDEX = (0, 2, 3, 6, 7, 10, 11, 14, 15, 17)


@dataclass
class Subject:
    """A person to render: the tracker-side body model with this person's proportions, and the parts."""
    body: BodyModel
    limb: np.ndarray       # (P,) limb index carrying each part
    c0: np.ndarray         # (P, 3) first end centre, limb-local mm
    c1: np.ndarray         # (P, 3) second end centre
    r0: np.ndarray         # (P, 3) ellipsoid radii at c0 along the limb-local axes
    r1: np.ndarray         # (P, 3)
    material: np.ndarray   # (P,) index into MATERIALS
    colours: dict          # material name -> (3,) RGB 0..255
    highlight: np.ndarray  # (P,) bool: draw a lit highlight inside the part (shading)

    @property
    def n_parts(self) -> int:
        return len(self.limb)


def canonical_axes(body: BodyModel) -> np.ndarray:
    """(10, 3, 3): columns f, s, a of each limb's canonical frame in its local coordinates (default pose)."""
    frames = body.limb_frames(body.default_pose())
    out = np.empty((10, 3, 3))
    for i in range(10):
        R = frames[i, :3, :3]
        a = np.array([0.0, 0.0, 1.0 if body.lengths[LIMB_LENGTH_INDEX[i]] >= 0 else 1.0])
        if i in (L_UARM, L_FARM, R_UARM, R_FARM):
            a = -a  # arm cones run along local -z
        f = R.T @ np.array([1.0, 0.0, 0.0])
        f -= a * (f @ a)
        f /= np.linalg.norm(f)
        s = np.cross(a, f)
        # s should point to the subject's left (+y at the default pose); fix the handedness if not.
        if (R @ s)[1] < 0:
            s = -s
        out[i] = np.stack([f, s, a], axis=1)
    return out


def _default_lengths_factors(rng, variation):
    """Per-subject proportions: overall size and symmetric per-segment factors."""
    size = 1.0 + variation * rng.uniform(-0.07, 0.07)
    seg = 1.0 + variation * rng.uniform(-0.045, 0.045, size=9)
    girth = 1.0 + variation * rng.uniform(-0.1, 0.12)
    return size, seg, girth


def make_subject(seed=0, body: BodyModel | None = None, variation=1.0, colour_rng_seed=None) -> Subject:
    """A random subject (deterministic for seed). With `body`, its lengths are kept (e.g. a retargeted clip's
    skeleton) and only girth and clothing vary; otherwise proportions vary around the default adult."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 7001]))
    default = BodyModel.default()
    size, seg, girth = _default_lengths_factors(rng, variation)
    if body is None:
        L = default.lengths.copy() * size
        # torso, hip width, thigh, shin, foot, clavicle, upper arm, forearm, head
        pairs = [(0,), (1, 5), (2, 6), (3, 7), (4, 8), (9, 13), (10, 14), (11, 15), (17,)]
        for k, idx in enumerate(pairs):
            L[list(idx)] *= seg[k]
        L[12] = L[16] = default.lengths[12] * size
    else:
        L = body.lengths.copy()
    g = girth * (L[0] / default.lengths[0]) ** 0.5
    jit = lambda: 1.0 + 0.05 * variation * rng.uniform(-1, 1)  # noqa: E731 - per-part radius variation

    parts = []  # (limb, c0 (f,s,a), c1, r0 (f,s,a), r1, material, highlight)

    def cap(limb, a0, a1, r0, r1, material, f0=0.0, f1=0.0, s0=0.0, s1=0.0, hl=True):
        r0 = np.asarray(r0, float) * g
        r1 = np.asarray(r1, float) * g
        if r0.size == 2:
            r0 = np.array([r0[0], r0[1], min(r0)])
        if r1.size == 2:
            r1 = np.array([r1[0], r1[1], min(r1)])
        j = jit()
        parts.append((limb, (f0, s0, a0), (f1, s1, a1), r0 * j, r1 * j, material, hl))

    def ball(limb, a, r, material, f=0.0, s=0.0, hl=False):
        cap(limb, a, a, np.broadcast_to(r, 3), np.broadcast_to(r, 3), material, f, f, s, s, hl)

    L0, L17 = L[0], L[17]
    # Torso: pelvis -> waist -> chest -> shoulder line, wider than deep (x is forward).
    cap(TORSO, -40, 0.38 * L0, (100, 158), (86, 134), "trousers", f0=-8, f1=-4)
    cap(TORSO, 0.38 * L0, 0.78 * L0, (88, 136), (104, 156), "shirt", f0=-4, f1=2)
    cap(TORSO, 0.78 * L0, 0.97 * L0, (102, 152), (80, 128), "shirt", f0=2, f1=-12)
    cap(TORSO, 0.55 * L0, 0.66 * L0, (8, 55, 20), (8, 50, 20), "print", f0=96, f1=98, hl=False)
    # Neck, head and hair (hair sits higher and further back, so it shows on top and behind).
    cap(HEAD, -30, 0.4 * L17, (46, 50), (44, 48), "skin")
    cap(HEAD, L17 - 115, L17 - 115, (98, 80, 115), (98, 80, 115), "skin", f0=12, f1=12)
    cap(HEAD, L17 - 100, L17 - 100, (92, 84, 104), (92, 84, 104), "hair", f0=-14, f1=-14, hl=False)
    # Whatever the girth, the skull reaches the model's head top (the ground-truth marker) and no further.
    for k, inset in ((-2, 0.97), (-1, 0.85)):
        limb_k, c0, c1, r0, r1, mat, hl = parts[k]
        a = L17 - inset * r0[2]
        parts[k] = (limb_k, (c0[0], c0[1], a), (c1[0], c1[1], a), r0, r1, mat, hl)
    for side, (thigh, shin, uarm, farm) in ((1, (L_THIGH, L_SHIN, L_UARM, L_FARM)),
                                            (-1, (R_THIGH, R_SHIN, R_UARM, R_FARM))):
        Lt, Ls = L[2 if side > 0 else 6], L[3 if side > 0 else 7]
        Lu, Lf = L[10 if side > 0 else 14], L[11 if side > 0 else 15]
        foot = L[4 if side > 0 else 8]
        cap(thigh, 0, 0.4 * Lt, (84, 84), (70, 70), "trousers", s0=side * 8)
        cap(thigh, 0.4 * Lt, Lt, (70, 70), (50, 50), "trousers")
        ball(thigh, Lt, 52, "trousers", f=6)
        cap(shin, 0, 0.3 * Ls, (50, 50), (53, 53), "trousers", f1=-10)
        cap(shin, 0.3 * Ls, Ls, (53, 53), (37, 37), "trousers", f0=-10)
        ball(shin, Ls, 40, "shoes")
        # Foot: heel to toe, in the shin's frame (the Brown model has no ankle DOF).
        cap(shin, Ls + 42, Ls + 56, (40, 40, 38), (30, 46, 26), "shoes", f0=-40, f1=0.8 * foot)
        ball(uarm, 0, 60, "shirt", hl=True)
        cap(uarm, 0, 0.45 * Lu, (52, 52), (47, 47), "shirt")
        cap(uarm, 0.45 * Lu, 0.8 * Lu, (46, 46), (44, 44), "shirt")
        cap(uarm, 0.8 * Lu, Lu, (40, 40), (37, 37), "skin")
        ball(uarm, Lu, 38, "skin")
        cap(farm, 0, 0.35 * Lf, (39, 40), (41, 42), "skin")
        cap(farm, 0.35 * Lf, Lf, (41, 42), (26, 30), "skin")
        hand = L[12 if side > 0 else 16]
        cap(farm, Lf + 0.25 * hand, Lf + 0.6 * hand, (22, 44, 50), (18, 40, 40), "skin", f0=8, f1=12)

    axes = canonical_axes(BodyModel(default.limbs, L, default.motion_std, default.lower, default.upper))
    limb = np.array([p[0] for p in parts])
    A = axes[limb]                                        # (P, 3, 3) canonical -> local
    c0 = np.einsum("pij,pj->pi", A, np.array([p[1] for p in parts]))
    c1 = np.einsum("pij,pj->pi", A, np.array([p[2] for p in parts]))
    # Radii are along canonical axes; canonical axes are the local ones up to a rotation about the limb, so
    # map the radii onto local x, y by the alignment of f with local x.
    fx = np.abs(A[:, 0, 0])
    def local_radii(r):
        r = np.array(r)
        rx = fx * r[:, 0] + (1 - fx) * r[:, 1]
        ry = fx * r[:, 1] + (1 - fx) * r[:, 0]
        return np.stack([rx, ry, r[:, 2]], axis=1)
    r0 = local_radii([p[3] for p in parts])
    r1 = local_radii([p[4] for p in parts])
    material = np.array([MATERIALS.index(p[5]) for p in parts])
    highlight = np.array([p[6] for p in parts], dtype=bool)

    # The tracker's cone model of this person: the same lengths, radii roughly matching the parts.
    limbs = default.limbs.copy()
    limbs[:, :2] *= g
    if body is not None:
        motion_std, lower, upper = body.motion_std, body.lower, body.upper
    else:
        motion_std, lower, upper = default.motion_std, default.lower, default.upper
    model = BodyModel(limbs, L, motion_std, lower, upper)
    colours = _clothing_colours(rng)
    return Subject(model, limb, c0, c1, r0, r1, material, colours, highlight)


def _clothing_colours(rng) -> dict:
    """Distinct-looking clothing; `scene.camouflage` later pulls some of it towards the background."""
    skin = np.array([224.0, 172, 140]) * rng.uniform(0.7, 1.05)
    shirt = rng.uniform(30, 230, 3)
    trousers = rng.uniform(20, 120, 3)
    shoes = rng.uniform(10, 60, 3)
    hair = np.array([60.0, 42, 28]) * rng.uniform(0.4, 1.6)
    # The print contrasts with the shirt so the torso has an edge inside it.
    printc = 255.0 - shirt
    return {"skin": np.clip(skin, 0, 255), "shirt": shirt, "trousers": trousers, "shoes": shoes,
            "hair": np.clip(hair, 0, 255), "print": printc}


def part_points(subject: Subject, frames: np.ndarray, n_sphere=20, shrink=1.0, shift=None):
    """World points outlining each part: (P, 2 * n_sphere, 3) for limb frames (10, 4, 4) of one pose.

    shrink scales the radii and `shift` (P, 3) moves the local centres (used for the lit highlight).
    """
    u = _sphere_points(n_sphere)                                     # (K, 3)
    c0, c1 = subject.c0, subject.c1
    if shift is not None:
        c0, c1 = c0 + shift, c1 + shift
    local = np.concatenate([c0[:, None, :] + u[None] * subject.r0[:, None, :] * shrink,
                            c1[:, None, :] + u[None] * subject.r1[:, None, :] * shrink], axis=1)
    F = frames[subject.limb]                                         # (P, 4, 4)
    return np.einsum("pij,pkj->pki", F[:, :3, :3], local) + F[:, None, :3, 3]


_SPHERES = {}


def _sphere_points(n):
    """n nearly uniform unit vectors (Fibonacci lattice), cached."""
    if n not in _SPHERES:
        k = np.arange(n) + 0.5
        z = 1 - 2 * k / n
        phi = np.pi * (1 + 5 ** 0.5) * k
        r = np.sqrt(1 - z * z)
        _SPHERES[n] = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    return _SPHERES[n]
