"""Qualisys .qca.txt and Pose2Sim calibration .toml: files written here by hand, read as our cameras."""
import re

import cv2
import numpy as np
import pytest

from conftest import look_at_camera
from swarmtrack.camera import Camera
from swarmtrack.datasets.pose2sim_toml import read_calibration_toml, write_calibration_toml
from swarmtrack.datasets.qualisys import read_qca, write_qca
from swarmtrack.errors import FormatError

POINTS = np.array([[0.0, 0.0, 0.0], [300.0, -200.0, 1700.0], [-500.0, 400.0, 900.0], [100.0, 100.0, 50.0]])


def _opencv_pixels(K, dist, R, T, points):
    uv, _ = cv2.projectPoints(points, cv2.Rodrigues(np.asarray(R))[0], np.asarray(T), np.asarray(K), np.asarray(dist))
    return uv.reshape(-1, 2)


def _rig(rng, n=3):
    return [look_at_camera(rng, width=1088, height=1920) for _ in range(n)]


def _qca_camera(serial, cam, left=0, top=0, subpixels=64, extra=""):
    """A <camera> element as QTM writes it: centre (mm), M = rows of the camera's axes (looking down -z, y up),
    intrinsics in sub-pixels relative to the sensor (the recorded window starts at left, top)."""
    M = np.diag([1.0, -1.0, -1.0]) @ cam.R
    c = [float(v) for v in cam.centre]
    r = " ".join(f'r{i + 1}{j + 1}="{float(M[i, j])!r}"' for i in range(3) for j in range(3))
    w, h = cam.width, cam.height
    k1, k2, p1, p2, k3 = (float(v) for v in cam.dist)
    return (f'<camera active="1" serial="{serial}" viewrotation="0" {extra}>'
            f'<fov_video left="{left}" top="{top}" right="{left + w - 1}" bottom="{top + h - 1}"/>'
            f'<fov_video_max left="0" top="0" right="{left + w - 1 + 16}" bottom="{top + h - 1}"/>'
            f'<transform x="{c[0]!r}" y="{c[1]!r}" z="{c[2]!r}" {r}/>'
            f'<intrinsic focalLengthU="{cam.fx * subpixels!r}" focalLengthV="{cam.fy * subpixels!r}" '
            f'centerPointU="{(cam.cx + left) * subpixels!r}" centerPointV="{(cam.cy + top) * subpixels!r}" '
            f'sensorMinU="0" sensorMaxU="{(left + w - 1 + 16) * subpixels}" sensorMinV="0" '
            f'sensorMaxV="{(top + h - 1) * subpixels}" skew="0" radialDistortion1="{k1!r}" '
            f'radialDistortion2="{k2!r}" radialDistortion3="{k3!r}" tangentalDistortion1="{p1!r}" '
            f'tangentalDistortion2="{p2!r}"/></camera>')


def _write_qca(path, cameras_xml):
    path.write_text("<?xml version='1.0' encoding='ASCII'?>\n<calibration type=\"regular\"><cameras>"
                    + "".join(cameras_xml) + "</cameras></calibration>\n")
    return path


def test_qualisys_file_projects_as_opencv(tmp_path):
    rng = np.random.default_rng(3)
    rig = _rig(rng)
    path = _write_qca(tmp_path / "Calib.qca.txt", [_qca_camera(f"cam0{i + 1}", c, left=8 * i)
                                                    for i, c in enumerate(rig)])
    read = read_qca(path)
    assert [nc.name for nc in read] == ["cam01", "cam02", "cam03"]
    for nc, truth in zip(read, rig):
        assert nc.size == (1088, 1920)
        uv, front = nc.camera.project(POINTS)
        assert front.all()
        np.testing.assert_allclose(uv, _opencv_pixels(truth.K, truth.dist, truth.R, truth.T, POINTS), atol=1e-6)
        np.testing.assert_allclose(nc.camera.centre, truth.centre, atol=1e-6)


def test_qualisys_subpixel_scale_comes_from_the_sensor(tmp_path):
    rng = np.random.default_rng(4)
    cam = _rig(rng, 1)[0]
    path = _write_qca(tmp_path / "c.qca.txt", [_qca_camera("a", cam, subpixels=16)])
    np.testing.assert_allclose(read_qca(path)[0].camera.K, cam.K, atol=1e-9)


def test_qualisys_round_trip_and_inactive_cameras(tmp_path):
    rng = np.random.default_rng(5)
    rig = _rig(rng)
    path = _write_qca(tmp_path / "c.qca.txt", [_qca_camera("a", rig[0]), _qca_camera("b", rig[1]).replace(
        'active="1"', 'active="0"'), _qca_camera("c", rig[2])])
    read = read_qca(path)
    assert [nc.name for nc in read] == ["a", "c"]
    write_qca(tmp_path / "again.qca.txt", read)
    again = read_qca(tmp_path / "again.qca.txt")
    for a, b in zip(read, again):
        np.testing.assert_allclose(a.camera.project(POINTS)[0], b.camera.project(POINTS)[0], atol=1e-6)


@pytest.mark.parametrize("mutate, message", [
    (lambda s: s.replace('focalLengthU="', 'focalLengthX="'), "lacks the attribute focalLengthU"),
    (lambda s: re.sub(r'r11="[^"]*"', 'r11="2.0"', s), "not a rotation matrix"),
    (lambda s: s.replace('viewrotation="0"', 'viewrotation="90"'), "viewrotation=90"),
    (lambda s: s.replace('x="', 'x="abc'), "is not a number"),
    (lambda s: s.replace("<transform", "<transformX"), "no <transform> element"),
])
def test_qualisys_errors_name_the_file_and_the_camera(tmp_path, mutate, message):
    cam = _rig(np.random.default_rng(6), 1)[0]
    path = _write_qca(tmp_path / "bad.qca.txt", [mutate(_qca_camera("cam01", cam))])
    with pytest.raises(FormatError, match=message) as err:
        read_qca(path)
    assert str(path) in str(err.value)


def test_qualisys_not_xml(tmp_path):
    path = tmp_path / "x.qca.txt"
    path.write_text("fx = 3\n")
    with pytest.raises(FormatError, match="not valid XML"):
        read_qca(path)


def _pose2sim_toml(cameras, sizes):
    """The file as Pose2Sim's toml_write formats it (metres, Rodrigues vector, 4 distortions)."""
    out = ""
    for name, cam, (w, h) in zip(("cam01", "cam02", "cam03"), cameras, sizes):
        K, d = cam.K, cam.dist
        r = cv2.Rodrigues(cam.R)[0].ravel()
        t = cam.T / 1000
        out += (f'[{name}]\nname = "{name}"\nsize = [ {float(w)}, {float(h)}]\n'
                f'matrix = [ [ {K[0, 0]}, 0.0, {K[0, 2]}], [ 0.0, {K[1, 1]}, {K[1, 2]}], [ 0.0, 0.0, 1.0]]\n'
                f'distortions = [ {d[0]}, {d[1]}, {d[2]}, {d[3]}]\nrotation = [ {r[0]}, {r[1]}, {r[2]}]\n'
                f'translation = [ {t[0]}, {t[1]}, {t[2]}]\nfisheye = false\n\n')
    return out + "[metadata]\nadjusted = false\nerror = 0.0\n"


def test_pose2sim_toml_projects_as_opencv(tmp_path):
    rng = np.random.default_rng(7)
    rig = [look_at_camera(rng, width=1080, height=1920) for _ in range(3)]
    rig = [Camera(fx=c.fx, fy=c.fy, cx=c.cx, cy=c.cy, alpha=0.0, dist=[*c.dist[:4], 0.0], R=c.R, T=c.T,
                  width=c.width, height=c.height) for c in rig]     # Pose2Sim writes 4 coefficients: no k3
    path = tmp_path / "Calib_scene.toml"
    path.write_text(_pose2sim_toml(rig, [(1080, 1920)] * 3))
    read = read_calibration_toml(path)
    assert [nc.name for nc in read] == ["cam01", "cam02", "cam03"]
    for nc, truth in zip(read, rig):
        assert nc.size == (1080, 1920)
        np.testing.assert_allclose(nc.camera.project(POINTS)[0],
                                   _opencv_pixels(truth.K, truth.dist[:4], truth.R, truth.T, POINTS), atol=1e-5)
    write_calibration_toml(tmp_path / "again.toml", read)
    again = read_calibration_toml(tmp_path / "again.toml")
    for a, b in zip(read, again):
        np.testing.assert_allclose(a.camera.project(POINTS)[0], b.camera.project(POINTS)[0], atol=1e-6)


@pytest.mark.parametrize("mutate, message", [
    (lambda s: s.replace("fisheye = false", "fisheye = true", 1), "fisheye"),
    (lambda s: s.replace("rotation = [", "rotation = [ 0.0,", 1), "'rotation' has shape 4"),
    (lambda s: s.replace("translation =", "translationX =", 1), "no 'translation' entry"),
    (lambda s: s.replace("size = [", "size = [ 'a',", 1), "not valid TOML|must hold numbers"),
    (lambda s: s.replace("[cam01]", "[cam01", 1), "not valid TOML"),
])
def test_pose2sim_toml_errors(tmp_path, mutate, message):
    rig = [look_at_camera(np.random.default_rng(8))]
    path = tmp_path / "Calib.toml"
    path.write_text(mutate(_pose2sim_toml(rig, [(644, 488)])))
    with pytest.raises(FormatError, match=message) as err:
        read_calibration_toml(path)
    assert str(path) in str(err.value)
