"""Projection against the NumPy reference and OpenCV; .cal files in both forms."""
import cv2
import numpy as np
import pytest

import swarmtrack as st
from conftest import look_at_camera, random_valid_poses
from swarmtrack.reference import camera as ref


def _reference(cam, points):
    return ref.project(points, cam.fx, cam.fy, cam.cx, cam.cy, cam.alpha, cam.dist, cam.R, cam.T)


def test_projection_matches_reference_on_random_cameras(body):
    rng = np.random.default_rng(0)
    points = body.markers(random_valid_poses(body, 2000, rng)).reshape(-1, 3)
    for _ in range(20):
        cam = look_at_camera(rng, skew=rng.uniform(-0.01, 0.01))
        uv, front = cam.project(points)
        uv_ref, front_ref = _reference(cam, points)
        np.testing.assert_array_equal(front, front_ref)
        # 1e-9 px: both evaluate the same polynomial in float64.
        np.testing.assert_allclose(uv, uv_ref, atol=1e-9)


def test_projection_matches_opencv_with_distortion_and_skew(body):
    rng = np.random.default_rng(1)
    points = body.markers(random_valid_poses(body, 500, rng)).reshape(-1, 3)
    for _ in range(10):
        cam = look_at_camera(rng, skew=rng.uniform(0.002, 0.01))
        rvec = cv2.Rodrigues(cam.R)[0]
        # OpenCV's projectPoints ignores K[0, 1]; take its distorted normalised coordinates (K = I)
        # and apply the full camera matrix, skew included.
        xd = cv2.projectPoints(points[:, None, :], rvec, cam.T, np.eye(3), np.asarray(cam.dist))[0][:, 0, :]
        uv_cv = (np.c_[xd, np.ones(len(xd))] @ cam.K.T)[:, :2]
        uv, front = cam.project(points)
        assert front.all()
        np.testing.assert_allclose(uv, uv_cv, atol=1e-6)  # OpenCV works partly in float32-safe steps
        # And with zero skew, OpenCV's own K path.
        cam0 = st.Camera(fx=cam.fx, fy=cam.fy, cx=cam.cx, cy=cam.cy, dist=cam.dist, R=cam.R, T=cam.T)
        uv_cv0 = cv2.projectPoints(points[:, None, :], rvec, cam.T, cam0.K, np.asarray(cam.dist))[0][:, 0, :]
        np.testing.assert_allclose(cam0.project(points)[0], uv_cv0, atol=1e-6)


def test_points_behind_the_camera_are_flagged_and_finite():
    cam = look_at_camera(np.random.default_rng(2))
    behind = cam.centre - 1000 * cam.R[2]  # 1 m behind, on the optical axis
    on_centre = cam.centre
    uv, front = cam.project(np.stack([behind, on_centre, np.zeros(3)]))
    assert list(front) == [False, False, True]
    assert np.all(np.isfinite(uv))
    assert np.all(uv[:2] == ref.BEHIND)


@pytest.mark.parametrize("with_omc", [False, True])
def test_cal_round_trip(tmp_path, with_omc):
    cam = look_at_camera(np.random.default_rng(3), skew=0.004)
    path = tmp_path / "Camera1.cal"
    cam.to_cal(path, with_omc=with_omc)
    assert len(path.read_text().split()) == (25 if with_omc else 22)
    again = st.Camera.from_cal(path, width=cam.width, height=cam.height)
    assert again == cam


def _write(path, numbers):
    path.write_text(" ".join(str(x) for x in numbers) + "\n")
    return path


def _numbers(cam):
    return [cam.fx, cam.fy, cam.cx, cam.cy, cam.alpha, *cam.dist, *cam.R.ravel(), *cam.T]


def test_malformed_cal_files_name_the_file_and_problem(tmp_path):
    cam = look_at_camera(np.random.default_rng(4))
    good = _numbers(cam)
    cases = {
        "short.cal": (good[:21], "found 21"),
        "text.cal": (good[:5] + ["k1"] + good[6:], "not a number"),
        "nan.cal": (good[:3] + ["nan"] + good[4:], "not finite"),
        "skewR.cal": (good[:10] + [1, 0.3, 0, 0, 1, 0, 0, 0, 1] + good[19:], "not a rotation"),
        "omc.cal": (good + [0.3, 0.2, 0.1], "omc disagrees"),
    }
    for name, (numbers, fragment) in cases.items():
        path = _write(tmp_path / name, numbers)
        with pytest.raises(ValueError, match=name) as info:
            st.Camera.from_cal(path)
        assert fragment in str(info.value), str(info.value)
    with pytest.raises(st.FormatError, match="not found"):
        st.Camera.from_cal(tmp_path / "missing.cal")


@pytest.mark.parametrize("bad, fragment", [
    (np.zeros((3, 2)), "shape (n, 3)"),
    (np.full((2, 3), np.nan), "NaN"),
    (np.array([["x", "y", "z"]]), "numeric"),
    ([[1.0, 2.0, 3.0], [1.0, 2.0]], "not an array of numbers"),
])
def test_bad_points_raise_value_error(bad, fragment):
    cam = look_at_camera(np.random.default_rng(5))
    with pytest.raises(ValueError, match="points") as info:
        cam.project(bad)
    assert fragment in str(info.value)


def test_points_of_any_layout_or_dtype_project_as_their_contiguous_copy():
    cam = look_at_camera(np.random.default_rng(6))
    pts = np.random.default_rng(7).normal(0, 300, (8, 3)) + [0, 0, 900]
    views = {"transposed": pts.T.copy().T, "column slice": np.hstack([pts, pts])[:, 1:4],
             "strided": np.repeat(pts, 3, 0)[::3], "list": pts.tolist(), "float32": pts.astype(np.float32),
             "int": np.rint(pts).astype(np.int32).T.copy().T}
    for name, view in views.items():
        exact = np.ascontiguousarray(view, dtype=float)
        for got, want in zip(cam.project(view), cam.project(exact)):
            np.testing.assert_array_equal(got, want, err_msg=name)
        np.testing.assert_array_equal(cam.p_in_cam(view), cam.p_in_cam(exact), err_msg=name)
