"""A Pose2Sim project written here (a rendered walk as MP4 videos, Qualisys or Pose2Sim calibration), loaded
from nothing but the folder: cameras, working resolution, foreground, shape and first pose."""
import cv2
import numpy as np
import pytest

import swarmtrack as st
from swarmtrack.datasets import pose2sim
from swarmtrack.errors import FormatError
from swarmtrack.synth.generate import make_sequence

W, H, FRAMES, STEP = 320, 240, 14, 6      # every 6th frame of a walk: the subject crosses the room


@pytest.fixture(scope="module")
def synthetic():
    return make_sequence(frames=FRAMES * STEP, seed=2, noise=0, colour=True, backgrounds=0, width=W, height=H)


def _truth(seq, k):
    """The truth of video frame k."""
    return seq.ground_truth.poses[k * STEP]


def _write_project(root, seq, calibration="qca", sizes=None):
    """videos/camNN.mp4 and calibration/ for every STEP-th frame of seq; sizes: per camera the (w, h) a video
    is rewritten at instead."""
    pose2sim.export(seq, root, frames=range(0, FRAMES * STEP, STEP), calibration=calibration)
    for c, size in (sizes or {}).items():
        path = root / "videos" / f"cam{c + 1:02d}.mp4"
        src = cv2.VideoCapture(str(path))
        frames = [cv2.resize(img, size, interpolation=cv2.INTER_AREA) for ok, img in iter(src.read, (False, None))]
        src.release()
        out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 60.0, size)
        for img in frames:
            out.write(img)
        out.release()
    return root


def _iou(a, b):
    a, b = a > 0, b > 0
    return (a & b).sum() / max(1, (a | b).sum())


def test_project_loads_from_nothing(tmp_path, synthetic):
    root = _write_project(tmp_path / "proj", synthetic)
    assert pose2sim.detect(root)
    seq = st.datasets.load(root, scale=1.0)
    assert seq.metadata["layout"] == "pose2sim" and len(seq) == FRAMES and seq.fps == 60.0
    for cam, truth in zip(seq.cameras, synthetic.cameras):
        assert (cam.width, cam.height) == (W, H)
        np.testing.assert_allclose(cam.K, truth.K, atol=1e-6)
    # The foreground against the true silhouettes (the walk leaves every pixel free most of the time).
    ious = [_iou(m, s) for k in (0, FRAMES // 2, FRAMES - 1)
            for m, s in zip(seq.masks(k), synthetic.silhouettes(k * STEP))]
    assert np.mean(ious) > 0.7, ious
    # Shape from the hull's height: the subject's size within a tenth.
    true_height = synthetic.body.joint_centres(_truth(synthetic, 0))[15, 2]
    assert abs(seq.metadata["start"]["height_mm"] - true_height) < 0.1 * true_height
    # The first pose: the pelvis where the subject is.
    pelvis = seq.body.joint_centres(seq.initial_pose)[0]
    true_pelvis = synthetic.body.joint_centres(_truth(synthetic, 0))[0]
    assert np.linalg.norm(pelvis[:2] - true_pelvis[:2]) < 150, (pelvis, true_pelvis)
    assert seq.body.is_valid(seq.initial_pose)


def test_a_later_start_searches_its_own_first_pose(tmp_path, synthetic):
    from swarmtrack.tracking import track_sequence
    seq = st.datasets.load(_write_project(tmp_path / "proj", synthetic), scale=1.0, refine=False)
    result = track_sequence(seq, "apf", frames=(6, 9), budget=200, progress=False, plots=False, exports=False)
    assert result["frames_without_truth"] == [6, 7, 8]
    pelvis = seq.body.joint_centres(np.asarray(result["frames"][0]["mean_pose"]))[0]
    true_pelvis = synthetic.body.joint_centres(_truth(synthetic, 6))[0]
    assert np.linalg.norm(pelvis[:2] - true_pelvis[:2]) < 200, (pelvis, true_pelvis)


def test_working_scale_and_a_cropped_video(tmp_path, synthetic):
    root = _write_project(tmp_path / "proj", synthetic, sizes={1: (W - 8, H)})
    seq = st.datasets.load(root, scale=0.5, refine=False)
    assert [(c.width, c.height) for c in seq.cameras] == [(W // 2, H // 2), ((W - 8) // 2, H // 2),
                                                           (W // 2, H // 2), (W // 2, H // 2)]
    assert [im.shape for im in seq.images(0)][:2] == [(H // 2, W // 2, 3), (H // 2, (W - 8) // 2, 3)]
    full = synthetic.cameras[0]
    # u' = (u + 0.5) s - 0.5: the same world point lands on the same spot of the shrunk image.
    p = np.array([[100.0, -50.0, 1000.0]])
    np.testing.assert_allclose(seq.cameras[0].project(p)[0], (full.project(p)[0] + 0.5) * 0.5 - 0.5, atol=1e-9)


def test_working_scale_matches_the_brown_pixel_count():
    from swarmtrack.datasets.resolution import BROWN_PIXELS, working_scale
    s = working_scale([(1080, 1920), (1088, 1920)])
    assert abs(1080 * 1920 * s * s / BROWN_PIXELS - 1) < 0.01
    assert working_scale([(320, 240)]) == 1.0


def test_given_shape_and_initial_pose_and_a_toml_calibration(tmp_path, synthetic):
    root = _write_project(tmp_path / "proj", synthetic, "toml")
    synthetic.body.write_brown_files(tmp_path)
    st.body.write_poses(tmp_path / "InitialPose.txt", synthetic.ground_truth.poses[0])
    seq = st.datasets.load(root, shape=tmp_path / "BodyShapeParameters.txt",
                           initial_pose=tmp_path / "InitialPose.txt", refine=False)
    np.testing.assert_allclose(seq.body.lengths, synthetic.body.lengths)
    np.testing.assert_allclose(seq.initial_pose, synthetic.ground_truth.poses[0])
    assert seq.metadata["start"]["initial_pose"].startswith("given")
    assert seq.metadata["calibration"].endswith("Calib.toml")
    for cam, truth in zip(seq.cameras, synthetic.cameras):
        np.testing.assert_allclose(cam.project(np.array([[0.0, 0.0, 900.0]]))[0],
                                   truth.project(np.array([[0.0, 0.0, 900.0]]))[0], atol=1e-6)


def test_video_and_calibration_mismatch_errors(tmp_path, synthetic):
    root = _write_project(tmp_path / "proj", synthetic, sizes={2: (W // 2, H // 3)})
    with pytest.raises(FormatError, match=r"cam03\.mp4: frames are 160 x 80, camera 'cam03' was calibrated at"):
        st.datasets.load(root)
    (root / "videos" / "cam03.mp4").write_bytes(b"not a video")
    with pytest.raises(FormatError, match=r"cam03\.mp4: not a readable video"):
        st.datasets.load(root)
    (root / "videos" / "cam03.mp4").unlink()
    (root / "videos" / "other.mp4").write_bytes(b"")
    (root / "videos" / "x.mp4").write_bytes(b"")
    with pytest.raises(FormatError, match="4 cameras .* but 5 videos"):
        st.datasets.load(root)
    (root / "calibration" / "Calib.qca.txt").write_text("<calibration><cameras/></calibration>")
    with pytest.raises(FormatError, match=r"Calib\.qca\.txt: not a Qualisys calibration"):
        st.datasets.load(root)


def test_cli_refuses_video_options_for_other_layouts(tmp_path, capsys):
    from swarmtrack.cli import main
    assert main(["track", "synthetic:frames=3", "-a", "pf", "--scale", "0.5", "--out", str(tmp_path / "r")]) == 2
    assert "--scale: video-project options do not apply" in capsys.readouterr().err
    brown = tmp_path / "brown"
    st.datasets.brown.export_brown(make_sequence(frames=2, width=64, height=48, backgrounds=2), brown)
    assert main(["track", str(brown), "-a", "pf", "--shape", str(brown / "BodyShapeParameters.txt"),
                 "--out", str(tmp_path / "r")]) == 2
    assert "--shape: a video-project option, but" in capsys.readouterr().err


def test_person_masks_are_added_to_the_subject_masks():
    class Subject:
        def __call__(self, t):
            return [np.array([[0, 255], [0, 0]], np.uint8)]

        def position(self, t):
            return np.array([1.0, 2.0, 3.0])

    person = lambda t: [np.array([[0, 0], [255, 0]], np.uint8)]  # noqa: E731
    both = pose2sim.WithPersonMasks(Subject(), person)
    np.testing.assert_array_equal(both(0)[0], [[0, 255], [255, 0]])
    np.testing.assert_array_equal(both.position(0), [1, 2, 3])   # the rest is the subject masks'


def test_keypoints_come_from_the_detector_when_asked(tmp_path, synthetic, monkeypatch):
    from swarmtrack import keypoints as kp
    from swarmtrack.joint_keypoints import LIMB_JOINTS
    root = _write_project(tmp_path / "proj", synthetic)
    calls = []

    def fake_detect(frames, cameras, n_frames=None, keep_masks=True, **_):
        calls.append(keep_masks)
        V = len(cameras)
        conf = np.zeros((V, n_frames, 33))
        conf[:, :, list(LIMB_JOINTS.values())] = 0.9
        uv = np.full((V, n_frames, 33, 2), 50.0)
        return kp.Keypoints2D(uv, conf, np.ones((V, n_frames)), np.zeros((V, n_frames), bool))

    monkeypatch.setattr(kp, "detect_keypoints", fake_detect)
    monkeypatch.setattr(pose2sim, "keypoints_available", lambda: True)
    loaded = pose2sim.load(root, scale=1.0, refine=False, keypoints=True)
    assert calls == [False] and loaded.keypoints is not None
    assert loaded.metadata["keypoints"]["found_share"] == 1.0
    assert len(loaded.observation(1).keypoints) == len(loaded.cameras)
    assert pose2sim.load(root, scale=1.0, refine=False, keypoints=False).keypoints is None


def test_asking_for_keypoints_without_the_models_is_one_line(tmp_path, synthetic, monkeypatch, capsys):
    from swarmtrack.cli import main
    root = _write_project(tmp_path / "proj", synthetic)
    monkeypatch.setattr(pose2sim, "keypoints_available", lambda: False)
    assert main(["track", str(root), "-a", "apsopf", "--keypoints", "--out", str(tmp_path / "r"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "swarmtrack fetch-models" in err[0] and "--keypoints" in err[0]
    assert not (tmp_path / "r").exists()


def test_check_says_whether_keypoints_are_used(tmp_path, synthetic, monkeypatch, capsys):
    from swarmtrack.cli import main
    root = _write_project(tmp_path / "proj", synthetic)
    monkeypatch.setattr(pose2sim, "keypoints_available", lambda: False)
    assert main(["check", str(root)]) == 0
    out = capsys.readouterr().out
    assert "silhouettes: estimated from the videos" in out and "keypoints: none (needs `swarmtrack fetch-models`" in out
    assert main(["check", str(root), "--no-keypoints"]) == 0
    assert "keypoints: none (--no-keypoints; docs/real-video.md)" in capsys.readouterr().out
