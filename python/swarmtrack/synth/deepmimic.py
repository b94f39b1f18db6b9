"""DeepMimic motion clips (docs/data-formats.md#motion-files) and their humanoid skeleton.

A clip is JSON `{"Loop": "wrap"|"none", "Frames": [[duration, root pos (3, m, y up), root quat (w,x,y,z),
chest quat, neck quat, right hip quat, right knee angle, right ankle quat, right shoulder quat, right elbow
angle, left hip quat, left knee, left ankle quat, left shoulder quat, left elbow], ...]}`. The skeleton
is pybullet's `humanoid/humanoid.urdf` (offsets at 4x scale, used at 0.25): its joint origins are read from
the URDF and the forward kinematics is computed here. Positions come out in our world frame: mm, z up,
x forward, y left ((x, y, z)_deepmimic -> (x, -z, y)).
"""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from swarmtrack.errors import FormatError
from swarmtrack.synth.retarget import J, SkeletonClip

URDF_SCALE = 0.25
# Clip layout: name -> (start, kind) with kind "q" (quaternion w, x, y, z) or "a" (revolute angle, rad).
LAYOUT = {"chest": (8, "q"), "neck": (12, "q"), "right_hip": (16, "q"), "right_knee": (20, "a"),
          "right_ankle": (21, "q"), "right_shoulder": (25, "q"), "right_elbow": (29, "a"),
          "left_hip": (30, "q"), "left_knee": (34, "a"), "left_ankle": (35, "q"),
          "left_shoulder": (39, "q"), "left_elbow": (43, "a")}
FRAME_LENGTH = 44
# Head top: the top of the neck link's collision sphere (centre 0.7, radius 0.41 at 4x scale, along y).
HEAD_TOP_LOCAL = np.array([0.0, 0.7 + 0.41, 0.0])
_TO_WORLD = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])   # deepmimic (y up) -> ours (z up)


def default_urdf() -> Path:
    import pybullet_data
    return Path(pybullet_data.getDataPath()) / "humanoid" / "humanoid.urdf"


def read_urdf_joints(urdf=None) -> dict:
    """joint name -> (parent joint name or None, origin xyz (3,) at URDF scale, axis (3,))."""
    path = default_urdf() if urdf is None else Path(urdf)
    try:
        # pybullet's copy ends with a NUL byte: strip it before parsing.
        root = ET.fromstring(path.read_bytes().rstrip(b"\x00\r\n \t"))
    except (ET.ParseError, OSError) as exc:
        raise FormatError(path, f"cannot read URDF: {exc}") from None
    child_of = {}
    joints = {}
    for j in root.iter("joint"):
        parent = j.find("parent").get("link")
        child = j.find("child").get("link")
        origin = j.find("origin")
        xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()]) if origin is not None else np.zeros(3)
        axis_el = j.find("axis")
        axis = (np.array([float(v) for v in axis_el.get("xyz").split()]) if axis_el is not None
                else np.array([0, 0, 1.0]))
        joints[j.get("name")] = (parent, child, xyz, axis)
        child_of[child] = j.get("name")
    out = {}
    for name, (parent_link, child, xyz, axis) in joints.items():
        out[name] = (child_of.get(parent_link), xyz, axis)
    return out


def forward_kinematics(frames, urdf=None):
    """Joint positions (T, n, 3) in metres, deepmimic axes, and the names, for clip frames (T, 44)."""
    frames = np.asarray(frames, dtype=float)
    joints = read_urdf_joints(urdf)
    T = len(frames)
    pos = {"root": frames[:, 1:4]}
    rot = {"root": Rotation.from_quat(frames[:, [5, 6, 7, 4]])}
    order = ["chest", "neck", "right_hip", "right_knee", "right_ankle", "right_shoulder", "right_elbow",
             "right_wrist", "left_hip", "left_knee", "left_ankle", "left_shoulder", "left_elbow", "left_wrist"]
    for name in order:
        parent, xyz, axis = joints[name]
        parent = parent or "root"
        pos[name] = pos[parent] + rot[parent].apply(np.tile(xyz * URDF_SCALE, (T, 1)))
        if name in LAYOUT:
            start, kind = LAYOUT[name]
            if kind == "q":
                local = Rotation.from_quat(frames[:, [start + 1, start + 2, start + 3, start]])
            else:
                local = Rotation.from_rotvec(frames[:, start:start + 1] * axis[None, :])
            rot[name] = rot[parent] * local
        else:
            rot[name] = rot[parent]
    pos["head_top"] = pos["neck"] + rot["neck"].apply(np.tile(HEAD_TOP_LOCAL * URDF_SCALE, (T, 1)))
    return pos


def read_deepmimic(path, urdf=None) -> SkeletonClip:
    """A DeepMimic clip as joint positions in our world frame (mm, z up), Brown joint order."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        frames = np.array(data["Frames"], dtype=float)
        loop = str(data.get("Loop", "none")).lower() == "wrap"
    except FileNotFoundError:
        raise FormatError(path, "file not found") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise FormatError(path, f"not a DeepMimic motion clip: {exc}") from None
    if frames.ndim != 2 or frames.shape[1] != FRAME_LENGTH or len(frames) < 2:
        raise FormatError(path, f"expected at least 2 frames of {FRAME_LENGTH} numbers, got shape {frames.shape}")
    if not np.all(np.isfinite(frames)):
        raise FormatError(path, "non-finite numbers in the frames")
    dur = frames[:-1, 0]
    if np.any(dur <= 0):
        raise FormatError(path, "frame durations must be positive")
    times = np.concatenate([[0.0], np.cumsum(dur)])
    pos = forward_kinematics(frames, urdf)
    mapping = {"pelvis": "root", "thorax": "neck", "left_hip": "left_hip", "left_knee": "left_knee",
               "left_ankle": "left_ankle", "right_hip": "right_hip", "right_knee": "right_knee",
               "right_ankle": "right_ankle", "left_shoulder": "left_shoulder", "left_elbow": "left_elbow",
               "left_wrist": "left_wrist", "right_shoulder": "right_shoulder", "right_elbow": "right_elbow",
               "right_wrist": "right_wrist", "head_top": "head_top"}
    out = np.full((len(frames), 16, 3), np.nan)
    for brown, dm in mapping.items():
        out[:, J[brown]] = pos[dm] @ _TO_WORLD.T * 1000.0
    return SkeletonClip(out, times, loop, path.stem)
