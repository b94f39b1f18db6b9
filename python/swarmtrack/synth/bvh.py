"""BVH motion files (read with the `bvhio` library) as joint positions for retargeting.

bvhio parses the hierarchy and the per-frame channels (rotations as quaternions in each joint's channel
order); the forward kinematics over frames is done here with NumPy. Joints are matched to the Brown joint
set by name (CMU, Mixamo and similar conventions, case-insensitive, namespace prefixes like `mixamorig:`
ignored). Units are guessed from the leg length (metres, centimetres, inches or millimetres) unless
`scale` (mm per file unit) is given; BVH is y up and becomes our z up by (x, y, z) -> (x, -z, y).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from swarmtrack.errors import FormatError
from swarmtrack.synth.retarget import J, SkeletonClip

# Brown joint -> candidate BVH names (normalised: lower case, no separators), in order of preference.
CANDIDATES = {
    "pelvis": ["hips", "pelvis", "hip", "root"],
    "thorax": ["neck", "neck1", "lowerneck", "neckbase", "spine3", "chest2"],
    "head_top": ["headend", "headtopend", "headtop", "headsite", "headnub", "head"],
    "left_hip": ["leftupleg", "lupleg", "leftthigh", "lthigh", "lefthip", "lhip", "lfemur"],
    "left_knee": ["leftleg", "lleg", "leftknee", "lknee", "leftshin", "lshin", "lefttibia", "ltibia", "leftlowleg"],
    "left_ankle": ["leftfoot", "lfoot", "leftankle", "lankle"],
    "left_shoulder": ["leftarm", "larm", "leftupperarm", "luparm", "lhumerus", "leftshoulder", "lshoulder"],
    "left_elbow": ["leftforearm", "lforearm", "leftlowerarm", "lelbow", "leftelbow", "lradius"],
    "left_wrist": ["lefthand", "lhand", "leftwrist", "lwrist"],
}
for _k in [k for k in CANDIDATES if k.startswith("left_")]:
    CANDIDATES["right_" + _k[5:]] = [("right" + n[4:]) if n.startswith("left") else ("r" + n[1:])
                                     for n in CANDIDATES[_k]]
_UNITS = {"m": 1000.0, "cm": 10.0, "inch": 25.4, "mm": 1.0}


def _norm(name):
    name = name.split(":")[-1].split("|")[-1]
    return re.sub(r"[^a-z0-9]", "", name.lower())


def _quat_to_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def bvh_positions(path):
    """All joints' world positions (T, n, 3) in file units and axes, the names, and the frame time (s).

    End sites are included as '<joint>_end'."""
    import bvhio
    path = Path(path)
    try:
        bvh = bvhio.readAsBvh(str(path))
    except FileNotFoundError:
        raise FormatError(path, "file not found") from None
    except (SyntaxError, ValueError, IndexError, AttributeError) as exc:
        raise FormatError(path, f"not a readable BVH file: {exc}") from None
    T = int(bvh.FrameCount)
    if T < 2:
        raise FormatError(path, f"need at least 2 frames, found {T}")
    names, positions = [], []

    def walk(joint, parent_R, parent_p):
        keys = joint.Keyframes
        if len(keys) != T:
            raise FormatError(path, f"joint {joint.Name}: {len(keys)} keyframes for {T} frames")
        local_p = np.array([[k.Position.x, k.Position.y, k.Position.z] for k in keys])
        local_R = np.array([_quat_to_matrix(k.Rotation.w, k.Rotation.x, k.Rotation.y, k.Rotation.z) for k in keys])
        p = parent_p + np.einsum("tij,tj->ti", parent_R, local_p)
        R = np.einsum("tij,tjk->tik", parent_R, local_R)
        names.append(joint.Name)
        positions.append(p)
        if not joint.Children:
            tip = np.array([joint.EndSite.x, joint.EndSite.y, joint.EndSite.z])
            names.append(joint.Name + "_end")
            positions.append(p + np.einsum("tij,j->ti", R, tip))
        for child in joint.Children:
            walk(child, R, p)

    walk(bvh.Root, np.tile(np.eye(3), (T, 1, 1)), np.zeros((T, 3)))
    return np.stack(positions, axis=1), names, float(bvh.FrameTime)


def read_bvh(path, scale=None, loop=False) -> SkeletonClip:
    """A BVH file as joint positions in our world frame (mm, z up), Brown joint order."""
    path = Path(path)
    pos, names, frame_time = bvh_positions(path)
    if not frame_time > 0:
        raise FormatError(path, f"frame time must be positive, got {frame_time}")
    lookup = {}
    for i, n in enumerate(names):
        lookup.setdefault(_norm(n), i)
    out = np.full((len(pos), 16, 3), np.nan)
    found = {}
    for brown, cands in CANDIDATES.items():
        for c in cands:
            if c in lookup:
                found[brown] = lookup[c]
                break
    # A head joint with a child (e.g. HeadTop_End as a joint) is matched through the child instead.
    missing = [b for b in ("pelvis", "left_hip", "right_hip", "thorax", "left_knee", "right_knee")
               if b not in found]
    if missing:
        raise FormatError(path, f"cannot find joints for {', '.join(missing)} among: {', '.join(names[:40])}")
    for brown, i in found.items():
        out[:, J[brown]] = pos[:, i]
    if scale is None:
        leg = np.nanmedian(np.linalg.norm(out[:, J["left_hip"]] - out[:, J["left_knee"]], axis=1))
        if "left_ankle" in found:
            leg += np.nanmedian(np.linalg.norm(out[:, J["left_knee"]] - out[:, J["left_ankle"]], axis=1))
        else:
            leg *= 2
        # The unit whose leg length is nearest (in log) to an adult's 850 mm.
        scale = min(_UNITS.values(), key=lambda s: abs(np.log(leg * s / 850.0)))
    to_world = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    out = out @ to_world.T * float(scale)
    times = np.arange(len(out)) * frame_time
    return SkeletonClip(out, times, loop, path.stem)
