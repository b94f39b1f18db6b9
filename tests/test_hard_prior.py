"""The hard prior's diagnostics and remedies: limb pairs named with their depth, the self-intersection
tolerance, the nearest valid start pose, and `swarmtrack track --fix-initial`."""
import json
import re

import numpy as np
import pytest

import swarmtrack as st
from conftest import look_at_camera, random_poses, random_valid_poses
from swarmtrack import dataspec
from swarmtrack.body import write_poses
from swarmtrack.cli import main
from swarmtrack.datasets import ours
from swarmtrack.datasets.motion_prior import MotionPrior
from swarmtrack.hard_prior import diagnose, fix_pose, start_pose

TORSO_FOREARM = (0, 6)


def forearm_in_torso(body):
    """The default stance with the left upper arm swung into the chest and the elbow bent: only the left
    forearm's base is inside the torso (about 34 mm deep), every DOF within its limits."""
    q = body.default_pose()
    q[16], q[19] = -0.3, -1.0
    return q


def test_forearm_in_torso_is_refused_naming_both_limbs_and_the_depth(body):
    q = forearm_in_torso(body)
    depths = body.pair_depths(q)
    depth = depths[body.tested_pairs.index(TORSO_FOREARM)]
    assert 25 < depth < 45 and np.sum(depths > 0) == 1 and body.within_limits(q)
    cams, prior = [look_at_camera(np.random.default_rng(1))], MotionPrior.from_std(body.motion_std)
    tracker = st.APF(st.Likelihood(body, cams), prior, st.ApfOptions())
    with pytest.raises(ValueError) as info:
        tracker.initialise(q)
    text = str(info.value)
    assert f"torso and left forearm interpenetrate by {depth:.4g} mm" in text, text
    tolerance = float(re.search(r"self_intersection_tolerance_mm = ([\d.]+) would accept it", text).group(1))
    assert depth < tolerance < depth + 0.11
    assert body.with_self_intersection_tolerance(tolerance).is_valid(q)
    st.APF(st.Likelihood(body.with_self_intersection_tolerance(tolerance), cams), prior, st.ApfOptions()).initialise(q)
    found = diagnose(body, q)
    assert found["intersections"] == [{"limbs": ["torso", "left forearm"], "depth_mm": depth}] and not found["limits"]
    assert not found["valid"] and found["message"] == body.hard_prior_failure(q)
    assert diagnose(body.with_self_intersection_tolerance(tolerance), q)["intersections"] == []


def test_every_dof_outside_its_limits_is_named_with_value_and_limits(body):
    q = body.default_pose()
    q[9], q[19], q[28] = 0.3, -3.0, 0.9
    found = diagnose(body, q)
    assert [v["dof"] for v in found["limits"]] == [9, 19, 28]
    for d, name in ((9, "left knee"), (19, "left elbow"), (28, "head x")):
        assert f"DOF {d} ({name}) = {q[d]:g} is outside its limits [{body.lower[d]:g}, {body.upper[d]:g}]" \
            in found["message"], found["message"]


def test_tolerance_zero_is_todays_test_and_a_tolerance_accepts_exactly_the_shallower_pairs(body):
    rng = np.random.default_rng(11)
    q = random_poses(body, 3000, rng)
    same = st.BodyModel(body.limbs, body.lengths, body.motion_std, body.lower, body.upper,
                        self_intersection_tolerance_mm=0.0)
    np.testing.assert_array_equal(same.self_intersecting(q), body.self_intersecting(q))
    depth = body.pair_depths(q).max(axis=1)
    assert np.mean(depth > 0) > 0.1
    np.testing.assert_array_equal(body.self_intersecting(q), depth > 0)
    for tol in (5.0, 20.0):
        loose = body.with_self_intersection_tolerance(tol)
        clear = np.abs(depth - tol) > 1e-6              # away from the boundary, where rounding decides
        np.testing.assert_array_equal(loose.self_intersecting(q)[clear], (depth > tol)[clear])
        np.testing.assert_array_equal(loose.self_intersecting(q, threads=1), loose.self_intersecting(q, threads=2))
    with pytest.raises(ValueError, match="self_intersection_tolerance_mm"):
        body.with_self_intersection_tolerance(-1)


def test_fix_pose_finds_a_valid_pose_nearby_and_leaves_valid_poses_alone(body):
    q = forearm_in_torso(body)
    q[9] = 0.2                                           # and the knee a little beyond its limit
    fixed, report = fix_pose(body, q)
    assert body.is_valid(fixed) and report["dofs_clamped"] == [9]
    assert fixed[9] == body.upper[9] and report["steps"] >= 1
    moved = np.linalg.norm(body.markers(fixed) - body.markers(q), axis=1)
    assert report["moved_mm_max"] == pytest.approx(moved.max()) and 0 < report["moved_mm_mean"] < 30
    assert np.array_equal(fixed[:6], q[:6])             # the global pose stays
    valid = random_valid_poses(body, 3, np.random.default_rng(2))[0]
    again, report = start_pose(body, valid, fix=True)
    assert report is None and np.array_equal(again, valid)


def test_start_pose_error_says_what_lets_the_run_go_on(body):
    with pytest.raises(ValueError) as info:
        start_pose(body, forearm_in_torso(body))
    text = str(info.value)
    assert "torso and left forearm" in text and "--self-intersection-tolerance" in text and "--fix-initial" in text
    q = body.default_pose()
    q[9] = 0.3
    with pytest.raises(ValueError) as info:              # a limit: no tolerance helps
        start_pose(body, q)
    assert "--fix-initial" in str(info.value) and "tolerance" not in str(info.value)


@pytest.fixture(scope="module")
def bad_start_folder(tmp_path_factory):
    seq = dataspec.open_dataset("synthetic:backgrounds=4,frames=3,height=244,width=322")
    folder = ours.write(seq, tmp_path_factory.mktemp("bad-start") / "seq")
    write_poses(folder / "InitialPose.txt", forearm_in_torso(seq.body))
    return folder


def test_track_refuses_the_bad_start_pose_in_one_line(bad_start_folder, tmp_path, capsys):
    argv = ["track", str(bad_start_folder), "-a", "apf", "--budget", "40", "--threads", "1", "--quiet",
            "--no-plots", "--out", str(tmp_path / "run")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "torso and left forearm interpenetrate by" in err[0] and "--fix-initial" in err[0]


def test_track_with_fix_initial_tracks_it_and_says_how_far_the_pose_moved(bad_start_folder, tmp_path, capsys):
    argv = ["track", str(bad_start_folder), "-a", "apf", "--budget", "40", "--threads", "1", "--no-plots",
            "--out", str(tmp_path / "run"), "--fix-initial"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    moved = re.search(r"--fix-initial: .*markers moved by ([\d.]+) mm on average, ([\d.]+) mm at most", out)
    assert moved and 0 < float(moved.group(1)) <= float(moved.group(2)), out
    result = json.loads((tmp_path / "run" / "result.json").read_text())
    assert result["config"]["hard_prior"] == {"fix_initial": True} and result["n_frames"] == 3
    assert result["initial_fix"]["moved_mm_max"] == pytest.approx(float(moved.group(2)), abs=0.05)
    assert main(argv[:-1] + ["--out", str(tmp_path / "loose"), "--self-intersection-tolerance", "80"]) == 0
