"""The report: figures decode, the video opens with the right frame count, BVH parses and round-trips,
marker exports and tables agree with the cell results."""
import json
import math

import cv2
import numpy as np
import pytest

from swarmtrack import dataspec
from swarmtrack import experiments as E
from swarmtrack import report as R
from swarmtrack.body import MARKER_NAMES
from swarmtrack.cli import main
from swarmtrack.tracking import poses_of

FRAMES = 5
SPEC = f"synthetic:backgrounds=4,frames={FRAMES},height=244,width=322"


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    """`swarmtrack compare` on all four strategies, 2 seeds, plus both sweeps on two strategies."""
    out = tmp_path_factory.mktemp("report")
    code = main(["compare", SPEC, "--seeds", "2", "--budget", "60", "--workers", "1", "--quiet", "--out", str(out),
                 "--noise-levels", "0,1", "--budgets", "60,120", "--algorithms", "pf", "apf", "psopf", "apsopf"])
    assert code == 0
    seq = dataspec.open_dataset(SPEC)
    cells = E.comparison_cells(SPEC, seeds=2, budget=60)
    results = E.run_cells(cells, out, progress=False)          # all done: loaded from disk
    return out, seq, results


def test_report_files_and_figures_decode(compared):
    out, _, _ = compared
    for name in ("error_curves.png", "mean_error.png", "poses.png", "likelihood.png", "robustness.png",
                 "budget_curve.png"):
        img = cv2.imread(str(out / name))
        assert img is not None and img.shape[0] > 100 and img.shape[1] > 100, name
        assert img.std() > 5, f"{name} is blank"
    text = (out / "report.md").read_text()
    for alg in ("PF", "APF", "PSOPF", "APSOPF"):
        assert f"| {alg} |" in text
    assert "## Robustness to image noise" in text and "## Budget curve" in text
    for link in ("error_curves.png", "mean_error.png", "poses.png", "likelihood.png", "overlay.mp4"):
        assert f"({link})" in text


def test_table_numbers_are_the_cells_numbers(compared):
    out, _, results = compared
    summary = json.loads((out / "summary.json").read_text())
    rows = {r["algorithm"]: r for r in summary["strategies"]}
    assert list(rows) == ["pf", "apf", "psopf", "apsopf"]
    for alg, row in rows.items():
        mine = [r for c, r in results.items() if c.algorithm == alg]
        values = [r["mean_error_weighted_mm"] for r in mine]
        assert row["error_weighted_mm"] == pytest.approx(np.mean(values))
        assert row["error_weighted_std_mm"] == pytest.approx(np.std(values, ddof=1))
        assert row["evaluations"] == pytest.approx(np.mean([r["mean_evaluations"] for r in mine]))
        assert row["iterations"] == pytest.approx(np.mean([r["mean_iterations"] for r in mine]))
        assert f"| {alg.upper()} | {row['error_weighted_mm']:.1f} |" in (out / "report.md").read_text()
    assert rows["pf"]["iterations"] == 1 and rows["apf"]["iterations"] == 5
    sweep = summary["budget_sweep"]
    assert sweep["values"] == [60, 120]


def test_overlay_video_opens_with_one_frame_per_tracked_frame(compared):
    out, seq, _ = compared
    cap = cv2.VideoCapture(str(out / "overlay.mp4"))
    assert cap.isOpened()
    n = 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        n += 1
        # 2 x 2 views at half size.
        assert frame.shape[:2] == (seq.cameras[0].height, seq.cameras[0].width)
    cap.release()
    assert n == FRAMES


def test_bvh_parses_and_reproduces_the_tracked_joints(compared):
    bvhio = pytest.importorskip("bvhio")
    out, seq, results = compared
    path = out / "exports" / "apsopf-seed0.bvh"
    bvh = bvhio.readAsBvh(str(path))
    assert bvh.FrameCount == FRAMES
    from swarmtrack.synth.bvh import bvh_positions
    pos, names, frame_time = bvh_positions(path)
    assert frame_time == pytest.approx(1 / seq.fps)
    poses = poses_of(next(r for c, r in results.items() if c.algorithm == "apsopf" and c.seed == 0))
    from swarmtrack.body import JOINT_NAMES
    joints = seq.body.joint_centres(poses)
    world = pos * 10.0 @ np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])      # cm, y up -> mm, z up
    pairs = {"Hips": "pelvis", "LeftLeg": "left_knee", "RightFoot": "right_ankle", "LeftForeArm": "left_elbow",
             "RightHand": "right_wrist", "Head": "neck", "Head_end": "head_top", "LeftArm": "left_shoulder"}
    for bvh_name, joint in pairs.items():
        err = np.abs(world[:, names.index(bvh_name)] - joints[:, JOINT_NAMES.index(joint)]).max()
        assert err < 0.01, (bvh_name, err)


def test_marker_exports(compared):
    out, seq, results = compared
    poses = poses_of(next(r for c, r in results.items() if c.algorithm == "pf" and c.seed == 0))
    lines = (out / "exports" / "pf-seed0-markers.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header[0] == "frame" and header[1] == f"{MARKER_NAMES[0]}_x" and len(header) == 1 + 45 + 45
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    assert rows.shape == (FRAMES, 91)
    np.testing.assert_allclose(rows[:, 1:46].reshape(-1, 15, 3), seq.body.markers(poses), atol=1e-3)
    np.testing.assert_allclose(rows[:, 46:].reshape(-1, 15, 3), seq.ground_truth.markers[:FRAMES], atol=1e-3)
    npz = np.load(out / "exports" / "pf-seed0-markers.npz")
    np.testing.assert_allclose(npz["markers"], seq.body.markers(poses))
    assert list(npz["marker_names"]) == list(MARKER_NAMES) and npz["poses"].shape == (FRAMES, 31)


def test_statistics():
    mean, std, ci = R._stats([1.0, 2.0, 3.0])
    assert (mean, std) == (2.0, 1.0)
    assert ci == pytest.approx(4.302652729911275 / math.sqrt(3))
    assert math.isnan(R._stats([5.0])[2]) and R._stats([5.0])[0] == 5.0
    fake = {("a", 0): {"frames": [{"frame": t, "error_weighted_mm": e} for t, e in enumerate([1, 9, 2, 3, 1, 1])]}}
    centre, shown = R.hardest_frames(fake, n_around=3, step=1)
    assert (centre, shown) == (1, [1, 2, 3])
