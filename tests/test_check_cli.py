"""`swarmtrack check`: a good synth folder and Brown folder pass; each broken copy gets one problem line naming
the file and the problem, and exit status 2."""
import json
import shutil

import numpy as np
import pytest

from swarmtrack.body import write_poses
from swarmtrack.cli import main
from swarmtrack.datasets import brown, ours
from swarmtrack.datasets.bmp import write_grey_bmp
from swarmtrack.synth import make_sequence


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    seq = make_sequence(frames=4, seed=0, width=96, height=72, backgrounds=3)
    root = tmp_path_factory.mktemp("check")
    return ours.write(seq, root / "synth"), brown.export_brown(seq, root / "brown")


def _check(capsys, folder, *extra):
    status = main(["check", str(folder), *extra])
    return status, capsys.readouterr().out


def test_good_folders_can_be_tracked(folders, capsys):
    for folder, layout, silhouettes in zip(folders, ("ours", "brown"), ("background model", "ready-made")):
        status, out = _check(capsys, folder)
        assert status == 0 and out.strip().endswith("can be tracked"), out
        assert f"({layout}), 4 cameras, 4 frames" in out and f"silhouettes: {silhouettes}" in out
        assert out.count("start pelvis at") == 4 and "OUTSIDE" not in out and "initial pose: valid" in out
        assert "poses out of the limits: 0, self-intersecting: 0" in out and "problem" not in out
    status, out = _check(capsys, folders[1], "--json")
    report = json.loads(out)
    assert status == 0 and report["trackable"] and report["problems"] == []
    assert report["folders"]["CAM2"] == {"frames": 4, "gaps": []} and report["folders"]["FG4"]["frames"] == 4
    assert [c["width"] for c in report["cameras"]] == [96] * 4 and all(c["pelvis_inside"] for c in report["cameras"])


def _truncate(path):
    path.write_bytes(path.read_bytes()[:700])


def _nan_in_calibration(path):
    numbers = path.read_text().split()
    numbers[2] = "nan"                                  # cx
    path.write_text(" ".join(numbers))


BREAKS = {
    "missing camera file": ("CALIB/Camera2.cal", lambda p: p.unlink(), "file not found"),
    "truncated image": ("CAM3/image0002.bmp", _truncate, "not a readable image"),
    "frame gap": ("CAM2/image0001.bmp", lambda p: p.unlink(), "frame 1 is missing"),
    "NaN in a calibration": ("CALIB/Camera1.cal", _nan_in_calibration, "is not finite"),
    "mask of the wrong size": ("FG4/image0003.bmp", lambda p: write_grey_bmp(p, np.zeros((10, 12), np.uint8)),
                               "image is 12 x 10"),
}


@pytest.mark.parametrize("name", BREAKS)
def test_each_broken_copy_gets_one_line_naming_the_file_and_the_problem(folders, tmp_path, capsys, name):
    relative, damage, problem = BREAKS[name]
    copy = shutil.copytree(folders[1], tmp_path / "copy")
    damage(copy / relative)
    status, out = _check(capsys, copy)
    lines = [line for line in out.splitlines() if line.startswith("problem:")]
    assert status == 2 and len(lines) == 1, out
    assert relative in lines[0] and problem in lines[0], lines[0]
    assert out.strip().endswith("cannot be tracked: 1 problem(s)")
    report = json.loads(_check(capsys, copy, "--json")[1])
    assert not report["trackable"] and report["problems"] == [lines[0][len("problem: "):]]


def test_an_invalid_start_pose_is_a_problem_with_its_diagnosis(folders, tmp_path, capsys):
    copy = shutil.copytree(folders[0], tmp_path / "copy")
    q = np.loadtxt(copy / "InitialPose.txt")
    q[9] = 0.4                                           # the left knee bent backwards
    write_poses(copy / "InitialPose.txt", q)
    status, out = _check(capsys, copy)
    assert status == 2 and "initial pose: INVALID: DOF 9 (left knee) = 0.4 is outside its limits" in out
    assert "--fix-initial" in out


def test_humaneva_root(tmp_path, body, capsys):
    from test_humaneva import build_tree
    build_tree(tmp_path, body)
    status, out = _check(capsys, tmp_path, "--json", "--subject", "S1", "--action", "Walking", "--trial", "1")
    report = json.loads(out)
    assert (report["layout"] == "humaneva" and report["n_cameras"] == 3
            and report["readable_frames"] == report["n_frames"])
    assert report["ground_truth"]["frames"] == report["n_frames"] and not report["ground_truth"]["poses"]
    assert report["silhouettes"] == "background model" and report["background_frames"] == [3, 3, 3]
    assert status == (0 if report["trackable"] else 2)
