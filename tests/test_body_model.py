"""The C++ body model against the NumPy reference, the Brown files, and bad input at the boundary."""
import numpy as np
import pytest

import swarmtrack as st
from conftest import random_poses, random_valid_poses
from swarmtrack.body import read_poses, write_poses
from swarmtrack.reference import body as ref

# C++ and NumPy evaluate the same products in a different order: agreement to 1e-9 mm on positions
# of about 2000 mm (float64 rounding is about 1e-12 relative).
TOL_MM = 1e-9


def test_forward_kinematics_matches_reference(body):
    rng = np.random.default_rng(0)
    q = random_valid_poses(body, 3000, rng)
    frames = body.limb_frames(q)
    assert frames.shape == (3000, 10, 4, 4)
    np.testing.assert_allclose(frames, ref.limb_frames(q, body.lengths), atol=TOL_MM)
    np.testing.assert_allclose(body.joint_centres(q), ref.joint_centres(q, body.lengths), atol=TOL_MM)
    np.testing.assert_allclose(body.markers(q), ref.markers(q, body.lengths), atol=TOL_MM)
    np.testing.assert_allclose(body.cone_lengths, ref.limb_lengths(body.lengths))


def test_marker_order_is_humaneva(body):
    m = body.markers(body.default_pose())
    names = st.body.MARKER_NAMES
    assert m.shape == (15, 3)
    assert m[names.index("head_top"), 2] > m[names.index("neck"), 2] > m[names.index("pelvis"), 2]
    assert m[names.index("left_ankle"), 2] < m[names.index("left_knee"), 2] < m[names.index("left_hip"), 2]
    assert m[names.index("left_shoulder"), 1] > 0 > m[names.index("right_shoulder"), 1]


def test_limits_and_self_intersection_match_reference(body):
    rng = np.random.default_rng(1)
    # 150 poses (was 400): the reference's brute-force segment distances take ~0.05 s CPU a pose; half of
    # them intersect (asserted below: both outcomes must be present).
    q = random_poses(body, 150, rng, spread=2.5)
    q[::7, 9] = 0.4  # some knees out of limits
    np.testing.assert_array_equal(body.within_limits(q), ref.within_limits(q, body.lower, body.upper))
    cpp = body.self_intersecting(q)
    numpy = ref.self_intersecting(q, body.limbs, body.lengths)
    assert 0.05 < cpp.mean() < 0.95, "the sample should contain both outcomes"
    np.testing.assert_array_equal(cpp, numpy)
    np.testing.assert_array_equal(body.is_valid(q), body.within_limits(q) & ~cpp)


def test_every_non_adjacent_pair_is_tested(body):
    pairs = {tuple(p) for p in body.tested_pairs}
    assert len(pairs) == 45 - len(ref.ADJACENT_LIMBS)
    assert pairs.isdisjoint(ref.ADJACENT_LIMBS)
    assert (1, 3) in pairs and (6, 0) not in pairs and (0, 6) in pairs  # thighs; forearm vs torso


def test_threads_do_not_change_results(body):
    q = random_valid_poses(body, 5000, np.random.default_rng(2))
    np.testing.assert_array_equal(body.markers(q, threads=1), body.markers(q, threads=2))
    np.testing.assert_array_equal(body.is_valid(q, threads=1), body.is_valid(q, threads=2))


def test_single_pose_and_dtype_conversion(body):
    q = body.default_pose()
    assert body.markers(q).shape == (15, 3)
    assert body.is_valid(q)
    np.testing.assert_allclose(body.markers(q.astype(np.float32)[None]),
                               body.markers(q.astype(np.float32).astype(float)[None]))
    np.testing.assert_array_equal(body.markers(np.zeros((2, 31), dtype=np.int32)), body.markers(np.zeros((2, 31))))


def test_any_array_like_of_poses_gives_the_contiguous_copys_numbers(body):
    q = random_valid_poses(body, 6, np.random.default_rng(7))
    views = {"transposed": q.T.copy().T, "strided": np.repeat(q, 2, 0)[::2],
             "column slice": np.hstack([q, q])[:, :31], "list": q.tolist(), "float32": q.astype(np.float32)}
    for name, view in views.items():
        exact = np.ascontiguousarray(view, dtype=float)
        assert view is not exact, name
        for method in (body.limb_frames, body.markers, body.is_valid, body.joint_centres, body.pair_depths):
            np.testing.assert_array_equal(method(view), method(exact), err_msg=f"{name}: {method.__name__}")
    ints = np.rint(q * 100).astype(np.int64)
    np.testing.assert_array_equal(body.markers(ints.T.copy().T), body.markers(ints.astype(float)))


@pytest.mark.parametrize("bad, fragment", [
    (np.zeros((3, 30)), "shape (n, 31)"),
    (np.zeros((2, 3, 31)), "shape (n, 31)"),
    (np.array([["a"] * 31]), "numeric"),
    (np.full((2, 31), np.nan), "NaN"),
    (np.full((2, 31), np.inf), "NaN or inf"),
    ([[0.0] * 31, [0.0] * 30], "not an array of numbers"),
    (np.zeros((2, 31), dtype=complex), "numeric"),
])
def test_bad_poses_raise_value_error_naming_the_argument(body, bad, fragment):
    for method in (body.limb_frames, body.markers, body.is_valid, body.joint_centres):
        with pytest.raises(ValueError, match="poses") as info:
            method(bad)
        assert fragment in str(info.value)


def test_default_subject_is_valid_and_realistic(body):
    m = body.markers(body.default_pose())
    height = m[14, 2] - m[10, 2] + 80  # ankle to head top, plus the foot
    assert 1500 < height < 1950
    assert body.is_valid(body.default_pose())


def test_brown_files_round_trip(tmp_path, body):
    body.write_brown_files(tmp_path)
    again = st.BodyModel.from_brown_files(tmp_path / "BodyShapeParameters.txt", tmp_path / "PoseParameters.txt")
    for name in ("limbs", "lengths", "motion_std", "lower", "upper"):
        np.testing.assert_array_equal(getattr(again, name), getattr(body, name))
    poses = random_poses(body, 7, np.random.default_rng(3))
    write_poses(tmp_path / "poses.txt", poses)
    np.testing.assert_array_equal(read_poses(tmp_path / "poses.txt"), poses)
    write_poses(tmp_path / "InitialPose.txt", poses[0])
    np.testing.assert_array_equal(read_poses(tmp_path / "InitialPose.txt"), poses[:1])
    assert len((tmp_path / "poses.txt").read_text().splitlines()) == 7


def test_brown_shape_file_without_pose_parameters_uses_defaults(tmp_path, body):
    body.write_brown_files(tmp_path)
    b = st.BodyModel.from_brown_files(tmp_path / "BodyShapeParameters.txt")
    np.testing.assert_array_equal(b.upper, body.upper)
