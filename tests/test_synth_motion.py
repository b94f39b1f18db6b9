"""Real motion for the generator: a DeepMimic clip made into a sequence, and BVH files, retargeted onto the
Brown model (the DeepMimic clips' own fits: test_deepmimic_clips.py)."""
from pathlib import Path

import numpy as np
import pytest

from swarmtrack.synth.retarget import J

pybullet_data = pytest.importorskip("pybullet_data")
pytest.importorskip("bvhio")
MOTIONS = Path(pybullet_data.getDataPath()) / "data" / "motions"


def test_looping_clip_resampled_to_a_sequence():
    from swarmtrack.synth.generate import make_sequence
    # 90 frames (1.5 s, over the walk's 1.27 s cycle boundary): the fits of the sequence and its training
    # motion are most of the test's time, 11.6 s CPU against 17.0 s for 150 frames (make_sequence under
    # time.process_time, two runs each, on a busy 2-core machine).
    seq = make_sequence(frames=90, seed=1, motion=str(MOTIONS / "humanoid3d_walk.txt"), noise=0.3,
                        backgrounds=0)
    q = seq.ground_truth.poses
    assert seq.metadata["retarget_error_mm"] < 20
    assert seq.body.within_limits(q).all()
    # Continuous across the cycle boundary, kept inside the capture volume.
    step = np.linalg.norm(np.diff(seq.ground_truth.markers, axis=0), axis=2).max(axis=1)
    assert step.max() < 60
    assert np.abs(q[:, 3:5]).max() < 1600
    uv, front = seq.cameras[0].project(seq.ground_truth.markers[75])
    assert front.all() and np.all((uv > 0) & (uv < [644, 488]))


# ---- BVH -----------------------------------------------------------------------------------------------
# A small skeleton shaped like the Brown model, y up, in centimetres; channels Zrotation Xrotation Yrotation.
SKELETON = [  # name, parent, offset (cm)
    ("Hips", None, (0, 0, 0)),
    ("LeftUpLeg", "Hips", (0, 0, -9.0)), ("LeftLeg", "LeftUpLeg", (0, -43, 0)), ("LeftFoot", "LeftLeg", (0, -42, 0)),
    ("RightUpLeg", "Hips", (0, 0, 9.0)), ("RightLeg", "RightUpLeg", (0, -43, 0)),
    ("RightFoot", "RightLeg", (0, -42, 0)),
    ("Neck", "Hips", (0, 51, 0)), ("Head", "Neck", (0, 0, 0)),
    ("LeftArm", "Neck", (0, 0, -18)), ("LeftForeArm", "LeftArm", (0, -29, 0)), ("LeftHand", "LeftForeArm", (0, -26, 0)),
    ("RightArm", "Neck", (0, 0, 18)), ("RightForeArm", "RightArm", (0, -29, 0)),
    ("RightHand", "RightForeArm", (0, -26, 0)),
]
END_SITES = {"LeftFoot": (8, -6, 0), "RightFoot": (8, -6, 0), "Head": (0, 22, 0), "LeftHand": (0, -8, 0),
             "RightHand": (0, -8, 0)}


def _rot(axis, deg):
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    return {"X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def _write_bvh(path, frames):
    """frames: list of dicts name -> (z, x, y) degrees, plus 'root' -> position (cm). Returns expected
    world positions {name: (T, 3)} computed by our own forward kinematics (intrinsic Z, then X, then Y)."""
    children = {n: [c for c, p, _ in SKELETON if p == n] for n, _, _ in SKELETON}
    offsets = {n: np.array(o, float) for n, _, o in SKELETON}
    lines = ["HIERARCHY"]

    def emit(name, depth):
        pad = "  " * depth
        kind = "ROOT" if depth == 0 else "JOINT"
        lines.append(f"{pad}{kind} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {' '.join(f'{v:.6f}' for v in offsets[name])}")
        if depth == 0:
            lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(f"{pad}  CHANNELS 3 Zrotation Xrotation Yrotation")
        for c in children[name]:
            emit(c, depth + 1)
        if name in END_SITES:
            lines.append(f"{pad}  End Site")
            lines.append(pad + "  {")
            lines.append(f"{pad}    OFFSET {' '.join(f'{v:.6f}' for v in END_SITES[name])}")
            lines.append(pad + "  }")
        lines.append(pad + "}")

    emit("Hips", 0)
    order = []
    def collect(n):
        order.append(n)
        for c in children[n]:
            collect(c)
    collect("Hips")
    lines += ["MOTION", f"Frames: {len(frames)}", "Frame Time: 0.033333"]
    expected = {n: [] for n in order}
    expected.update({n + "_end": [] for n in END_SITES})
    for f in frames:
        vals = list(f["root"])
        world = {}
        for n in order:
            z, x, y = f.get(n, (0, 0, 0))
            vals += [z, x, y]
            R_local = _rot("Z", z) @ _rot("X", x) @ _rot("Y", y)
            parent = next(p for c, p, _ in SKELETON if c == n)
            if parent is None:
                world[n] = (R_local, np.array(f["root"], float))
            else:
                Rp, pp = world[parent]
                world[n] = (Rp @ R_local, pp + Rp @ offsets[n])
            expected[n].append(world[n][1])
            if n in END_SITES:
                expected[n + "_end"].append(world[n][1] + world[n][0] @ np.array(END_SITES[n], float))
        lines.append(" ".join(f"{v:.6f}" for v in vals))
    Path(path).write_text("\n".join(lines) + "\n")
    return {k: np.array(v) for k, v in expected.items()}


def _frames(n, rng):
    out = []
    for t in range(n):
        s = np.sin(2 * np.pi * t / n)
        f = {"root": (3 * t, 90 + 2 * s, 1.5 * t), "Hips": (3 * s, 5 * s, 40 + 60 * t / n)}
        f["LeftUpLeg"] = (25 * s, 0, 0)          # hip flexion about the lateral (z) axis
        f["LeftLeg"] = (-30 - 20 * s, 0, 0)
        f["RightUpLeg"] = (-25 * s, 3, 0)
        f["RightLeg"] = (-30 + 20 * s, 0, 0)
        f["LeftArm"] = (-15 * s, -10, 0)
        f["LeftForeArm"] = (20, 0, 0)
        f["RightArm"] = (15 * s, 10, 0)
        f["RightForeArm"] = (20, 0, 0)
        f["Neck"] = (3, 0, 5 * s)
        out.append(f)
    return out


def test_bvh_reader_matches_independent_forward_kinematics(tmp_path):
    from swarmtrack.synth.bvh import bvh_positions, read_bvh
    expected = _write_bvh(tmp_path / "walk.bvh", _frames(12, np.random.default_rng(0)))
    pos, names, frame_time = bvh_positions(tmp_path / "walk.bvh")
    assert abs(frame_time - 0.033333) < 1e-9
    for name, want in expected.items():
        np.testing.assert_allclose(pos[:, names.index(name)], want, atol=1e-4, err_msg=name)
    clip = read_bvh(tmp_path / "walk.bvh")
    # Centimetres detected from the leg length; y up became z up; left is +y.
    hips = clip.positions[:, J["pelvis"]]
    np.testing.assert_allclose(hips[0], np.array([0.0, 0.0, 900.0]) + [0, 0, 0], atol=25)
    assert np.all(clip.positions[:, J["head_top"], 2] > hips[:, 2] + 600)
    np.testing.assert_allclose(clip.positions[:, J["left_ankle"]], expected["LeftFoot"] @
                               np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]).T * 10, atol=1e-3)
    fit = clip.retarget()
    assert fit.mean_error_mm < 10.0, f"BVH retargeting error {fit.mean_error_mm:.1f} mm"


def test_bvh_without_needed_joints_is_a_format_error(tmp_path):
    import swarmtrack as st
    from swarmtrack.synth.bvh import read_bvh
    p = tmp_path / "arm.bvh"
    p.write_text("HIERARCHY\nROOT Arm\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
                 "  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n1 1 1\n")
    with pytest.raises(st.FormatError, match="cannot find joints"):
        read_bvh(p)
