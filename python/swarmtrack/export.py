"""Export tracked motion: BVH (for Blender and other animation tools) and the 15 markers as CSV / NPZ.

BVH. The Brown chain has joints whose centres move relative to their parent limb (the thorax tilts with
q26-27 relative to the pelvis, the clavicles with q14-15 and q20-21), so the BVH hierarchy has a joint for
each of those rotation centres as well: Hips > Spine > Neck > {Head, Left/RightShoulder > Arm > ForeArm >
Hand}, Hips > Left/RightUpLeg > Leg > Foot. Each BVH joint's orientation is its Brown frame's, re-based so
that the default standing pose (facing +x) is the BVH rest pose; offsets are then constant, as BVH needs.
Axes: BVH is y up, ours z up: (x, y, z) -> (x, z, -y). Units: centimetres. Channels: root XYZ position and
ZXY rotation (degrees), every other joint ZXY rotation; hands and feet carry no Brown DOF (zero channels).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from swarmtrack.body import MARKER_NAMES
from swarmtrack.reference.body import kinematic_frames, translation
from swarmtrack.textfiles import write_atomically

MM_PER_UNIT = 10.0                                            # centimetres
W = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])        # z up -> y up, right-handed

# (BVH name, parent, Brown frame) in writing order; "foot"/"hand" frames are the shin/forearm frames.
JOINTS = [("Hips", None, "P"),
          ("LeftUpLeg", "Hips", "Lth"), ("LeftLeg", "LeftUpLeg", "Lsh"), ("LeftFoot", "LeftLeg", "Lft"),
          ("RightUpLeg", "Hips", "Rth"), ("RightLeg", "RightUpLeg", "Rsh"), ("RightFoot", "RightLeg", "Rft"),
          ("Spine", "Hips", "Sp"), ("Neck", "Spine", "Th"), ("Head", "Neck", "Hd"),
          ("LeftShoulder", "Neck", "Lco"), ("LeftArm", "LeftShoulder", "Lua"), ("LeftForeArm", "LeftArm", "Lfa"),
          ("LeftHand", "LeftForeArm", "Lhd"),
          ("RightShoulder", "Neck", "Rco"), ("RightArm", "RightShoulder", "Rua"),
          ("RightForeArm", "RightArm", "Rfa"), ("RightHand", "RightForeArm", "Rhd")]


def _frames(poses, lengths):
    """All BVH joint frames (n, 4, 4) world_from_joint, and end-site points (n, 3), mm, z up."""
    L = lengths
    f = kinematic_frames(poses, L)
    # Rotation centres of the thorax and clavicles (the frames before their translations).
    f["Sp"] = f["Th"] @ translation(0, 0, L[0])
    f["Lco"] = f["Lcl"] @ translation(0, 0, L[9])
    f["Rco"] = f["Rcl"] @ translation(0, 0, L[13])
    # Ankles and wrists: no DOF, so the shin / forearm orientation at the joint.
    f["Lft"] = f["Lsh"] @ translation(0, 0, L[3])
    f["Rft"] = f["Rsh"] @ translation(0, 0, L[7])
    f["Lhd"] = f["Lfa"] @ translation(0, 0, -L[11])
    f["Rhd"] = f["Rfa"] @ translation(0, 0, -L[15])
    pt = lambda k, z: f[k][:, :3, 3] + z * f[k][:, :3, 2]  # noqa: E731 - a point on a frame's z axis
    # End sites: head top; feet and hands continue their limb by the foot / hand length (L[4], L[8], L[12], L[16]).
    ends = {"Head": pt("Hd", L[17]), "LeftFoot": pt("Lft", L[4]), "RightFoot": pt("Rft", L[8]),
            "LeftHand": pt("Lhd", -L[12]), "RightHand": pt("Rhd", -L[16])}
    return f, ends


def _zxy_degrees(R):
    """R (n, 3, 3) = Rz(a) Rx(b) Ry(c) -> (n, 3) [a, b, c] in degrees, unwrapped over frames."""
    b = np.arcsin(np.clip(R[:, 2, 1], -1, 1))
    c = np.arctan2(-R[:, 2, 0], R[:, 2, 2])
    a = np.arctan2(-R[:, 0, 1], R[:, 1, 1])
    return np.degrees(np.unwrap(np.stack([a, b, c], axis=1), axis=0))


def bvh_text(body, poses, fps=60.0, rest_pose=None) -> str:
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    L = np.asarray(body.lengths, dtype=float)
    rest = np.asarray(body.default_pose() if rest_pose is None else rest_pose, dtype=float)
    f, ends = _frames(poses, L)
    f_rest, _ = _frames(rest[None], L)
    # BVH orientation of joint j: W G_j C_j W^T with C_j = G_j(rest)^T, so the rest pose has identity rotations.
    rot = {name: W @ f[key][:, :3, :3] @ f_rest[key][0, :3, :3].T @ W.T for name, _, key in JOINTS}
    # Root translation: the pelvis in BVH axes and units.
    pos = {name: f[key][:, :3, 3] @ W.T / MM_PER_UNIT for name, _, key in JOINTS}
    children = {name: [c for c, p, _ in JOINTS if p == name] for name, _, _ in JOINTS}
    # Offsets: in the parent's re-based frame they are constant, and at the rest pose (identity rotations)
    # they are simply the world differences.
    rest_pos = {name: f_rest[key][0, :3, 3] @ W.T / MM_PER_UNIT for name, _, key in JOINTS}
    _, rest_ends = _frames(rest[None], L)
    rest_end = {name: p[0] @ W.T / MM_PER_UNIT for name, p in rest_ends.items()}

    lines = ["HIERARCHY"]

    def write(name, depth):
        pad = "  " * depth
        parent = next(p for n, p, _ in JOINTS if n == name)
        if parent is None:
            lines.append(f"ROOT {name}")
            off = np.zeros(3)
            channels = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        else:
            lines.append(f"{pad}JOINT {name}")
            off = rest_pos[name] - rest_pos[parent]
            channels = "CHANNELS 3 Zrotation Xrotation Yrotation"
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {off[0]:.6f} {off[1]:.6f} {off[2]:.6f}")
        lines.append(f"{pad}  {channels}")
        for child in children[name]:
            write(child, depth + 1)
        if not children[name]:
            e = rest_end[name] - rest_pos[name]
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {e[0]:.6f} {e[1]:.6f} {e[2]:.6f}",
                          f"{pad}  }}"])
        lines.append(pad + "}")

    write("Hips", 0)
    columns = []
    for name, parent, _ in JOINTS:
        local = rot[name] if parent is None else np.einsum("nji,njk->nik", rot[parent], rot[name])
        if parent is None:
            columns.append(pos[name])
        columns.append(_zxy_degrees(local))
    motion = np.concatenate(columns, axis=1)
    lines += ["MOTION", f"Frames: {len(poses)}", f"Frame Time: {1.0 / float(fps):.8f}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in motion]
    return "\n".join(lines) + "\n"


def write_bvh(path, body, poses, fps=60.0) -> None:
    """BVH of a pose track (T, 31) (see the module's notes), written atomically."""
    write_atomically(path, bvh_text(body, poses, fps))


def write_markers(stem, body, poses, frames=None, truth=None) -> None:
    """stem.csv and stem.npz: the 15 markers (mm) of a pose track, with the ground truth's when given.

    CSV: one row per frame: frame, then x, y, z of each marker (columns named NAME_x ...), then the truth's
    (true_NAME_x ...). NPZ: markers (T, 15, 3), frames (T,), marker_names, poses (T, 31), true_markers."""
    stem = Path(stem)
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    frames = np.arange(len(poses)) if frames is None else np.asarray(frames, dtype=int)
    markers = np.asarray(body.markers(np.ascontiguousarray(poses)))
    columns = ["frame"] + [f"{m}_{a}" for m in MARKER_NAMES for a in "xyz"]
    table = [frames[:, None].astype(float), markers.reshape(len(poses), -1)]
    arrays = {"markers": markers, "frames": frames, "marker_names": np.array(MARKER_NAMES), "poses": poses}
    if truth is not None:
        true = np.asarray(truth.markers)[frames]
        columns += [f"true_{m}_{a}" for m in MARKER_NAMES for a in "xyz"]
        table.append(true.reshape(len(poses), -1))
        arrays["true_markers"] = true
    rows = np.concatenate(table, axis=1)
    text = ",".join(columns) + "\n" + "".join(
        str(int(r[0])) + "," + ",".join("" if not np.isfinite(v) else f"{v:.3f}" for v in r[1:]) + "\n" for r in rows)
    write_atomically(stem.with_suffix(".csv"), text)
    tmp = stem.with_name(f".{stem.name}.tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(stem.with_suffix(".npz"))
