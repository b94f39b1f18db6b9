"""The hard prior from the user's side: why a pose fails it, and the nearest pose that passes.

A real start pose (a hand-made InitialPose.txt, a mocap frame) often fails the prior by a little: a joint
a hair beyond its limit, a forearm resting on the torso. `diagnose` names every DOF out of its limits and
every interpenetrating limb pair with its depth; `fix_pose` clamps to the limits, then pushes the
penetrating pairs apart by Newton steps on their summed depth, and says how far the markers moved.
"""
from __future__ import annotations

import numpy as np

from swarmtrack.body import DOF_NAMES, LIMB_NAMES

# How far fix_pose pushes limbs beyond the rejection threshold: the test's sqrt-free comparison and the
# reported depths can differ by rounding, and a pose on the boundary would be refused on the next check.
FIX_MARGIN_MM = 0.5
_JOINTS = np.arange(6, 31)       # the global pose (0-5) moves the body rigidly: it never changes a depth
_STEP = 1e-4                      # rad, for the central differences of the depths


def _limb(k):
    return LIMB_NAMES[k].replace("_", " ")


def diagnose(body, pose) -> dict:
    """{"valid", "limits": [{dof, name, value, lower, upper}], "intersections": [{limbs, depth_mm}],
    "message"} of one pose (31,); message is "" when the pose is valid."""
    q = np.asarray(pose, dtype=float)
    limits = [{"dof": d, "name": DOF_NAMES[d], "value": value, "lower": lower, "upper": upper}
              for d, value, lower, upper in body.limit_violations(q)]
    intersections = [{"limbs": [_limb(a), _limb(b)], "depth_mm": depth}
                     for a, b, depth in (body.limb_penetrations(q) if np.all(np.isfinite(q)) else [])]
    message = body.hard_prior_failure(q)
    return {"valid": not message, "limits": limits, "intersections": intersections, "message": message}


def _excess(body, poses, target):
    """Summed depth beyond target (mm) of each pose (n, 31)."""
    return np.maximum(body.pair_depths(poses) - target, 0).sum(axis=1)


def fix_pose(body, pose, max_steps=200):
    """(the nearest valid pose found, a report) for one pose (31,); ValueError when none is found.

    The report: dofs_clamped (indices), steps (Newton steps), moved_mm_mean / moved_mm_max (the 15
    markers' displacement from the given pose)."""
    q0 = np.asarray(pose, dtype=float)
    if q0.shape != (31,) or not np.all(np.isfinite(q0)):
        raise ValueError(f"pose: expected 31 finite numbers, got shape {q0.shape}")
    periodic = np.asarray(body.periodic, dtype=bool)
    lower = np.where(periodic, -np.inf, body.lower)        # a periodic DOF has no limits to clamp to
    upper = np.where(periodic, np.inf, body.upper)
    q = np.clip(q0, lower, upper)
    clamped = [int(d) for d in np.flatnonzero(q != q0)]
    target = body.self_intersection_tolerance_mm - FIX_MARGIN_MM
    excess = _excess(body, q[None], target)[0]
    steps = 0
    while excess > 0 and steps < max_steps:
        probes = np.repeat(q[None], 2 * len(_JOINTS), axis=0)
        probes[np.arange(len(_JOINTS)), _JOINTS] += _STEP
        probes[len(_JOINTS) + np.arange(len(_JOINTS)), _JOINTS] -= _STEP
        e = _excess(body, probes, target)
        grad = np.zeros(31)
        grad[_JOINTS] = (e[:len(_JOINTS)] - e[len(_JOINTS):]) / (2 * _STEP)
        if not np.any(grad):
            break
        # The smallest step (in radians) that would zero the excess were it linear; halved until it helps.
        step = -excess * grad / grad.dot(grad)
        for _ in range(20):
            trial = np.clip(q + step, lower, upper)
            e_trial = _excess(body, trial[None], target)[0]
            if e_trial < excess:
                break
            step /= 2
        else:
            break
        q, excess, steps = trial, e_trial, steps + 1
    if not body.is_valid(q):
        raise ValueError(f"no valid pose found near the given one after {steps} steps "
                         f"({body.hard_prior_failure(q)})")
    moved = np.linalg.norm(body.markers(q) - body.markers(q0), axis=1)
    return q, {"dofs_clamped": clamped, "steps": steps, "moved_mm_mean": float(moved.mean()),
               "moved_mm_max": float(moved.max())}


def start_pose(body, pose, fix=False, what="initial pose"):
    """The pose a run starts from: pose itself when valid; with fix, the nearest valid pose (and the
    fix_pose report); else ValueError saying what fails and what would let the run go on."""
    found = diagnose(body, pose)
    if found["valid"]:
        return np.asarray(pose, dtype=float), None
    if fix:
        return fix_pose(body, pose)
    remedies = ["start from the nearest valid pose (fix_initial=True; swarmtrack track --fix-initial)"]
    if found["intersections"] and not found["limits"]:
        remedies.insert(0, "let limbs touch (self_intersection_tolerance_mm; swarmtrack track "
                           "--self-intersection-tolerance MM)")
    raise ValueError(f"{what} fails the hard prior: {found['message']}; to track it anyway, {' or '.join(remedies)}")
