"""HumanEva-I/II: small trees written here in the official formats (.cal, .ofs, AVI, image folders, .mat, .c3d)
from a synthetic subject, loaded back: cameras, frames, synchronisation, markers, missing data, bad input."""
import shutil

import cv2
import numpy as np
import pytest

import swarmtrack as st
from conftest import look_at_camera, random_valid_poses
from swarmtrack import evaluation as ev
from swarmtrack.datasets import humaneva, humaneva_index, mocap
from swarmtrack.datasets.humaneva_sync import merge, read_ofs, write_ofs

W, H = 48, 40
N_VIDEO, N_MOCAP, RATE = 16, 40, 2.0
# camera -> (.ofs numbers or None); video frame im_st shows mocap frame mc_st.
OFS = {"C1": (3, 10, RATE), "C2": (5, 10, RATE), "BW1": (1, 8, RATE), "BW2": None}
# By the official rule: common mocap time 8, starts C1 2, C2 4, BW1 1; last usable dataset frame 16 - 4 + 1.
EXPECTED_START, EXPECTED_T0, LAST = {"C1": 2, "C2": 4, "BW1": 1}, 8.0, 13
MISSING_PHYSICAL, MISSING_JOINT = 20, 28   # mocap frames where a marker drops out -> dataset frames 7 and 11


def stripe(position):
    """The grey level that marks a frame showing mocap frame `position` (a timestamp in the image)."""
    return (7 * position) % 256


def labelled_points(body, poses):
    """Plug-in-Gait-style labelled points made from our body's endpoints, plus two physical markers."""
    e = ev.body_endpoints(body, poses)
    g = {n: e[:, k] for k, n in enumerate(ev.ENDPOINT_NAMES)}
    unit = lambda v: v / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
    pts = {"PELO": g["torsoDistal"], "PELP": g["torsoDistal"] + 100 * unit(g["torsoProximal"] - g["torsoDistal"]),
           "TRXO": g["headProximal"], "HEDO": g["headProximal"],
           "HEDP": g["headProximal"] + 100 * unit(g["headDistal"] - g["headProximal"])}
    for s in "LR":
        pts.update({f"{s}CLO": g[f"upper{s}ArmProximal"], f"{s}HUO": g[f"lower{s}ArmProximal"],
                    f"{s}RAO": g[f"lower{s}ArmDistal"], f"{s}FEP": g[f"upper{s}LegProximal"],
                    f"{s}FEO": g[f"lower{s}LegProximal"], f"{s}TIO": g[f"lower{s}LegDistal"]})
    pts["STRN"] = g["headProximal"] + [80.0, 0, -150]
    pts["C7"] = g["headProximal"] + [-60.0, 0, 0]
    labels = [("S1:" + n if n in ("STRN", "LHUO") else n) for n in pts]    # prefixes, found by suffix
    return labels, np.stack(list(pts.values()), axis=1)


def write_video(path, frames, grey):
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 60, (W, H))
    assert w.isOpened(), "this OpenCV build cannot write FFV1 AVI"
    for f in frames:
        w.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR) if grey else cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    w.release()


def camera_frames(rng, cam, ofs):
    """N_VIDEO frames; frame v (1-based) carries the stripe of the mocap frame it shows."""
    grey = cam.startswith("BW")
    out = []
    for v in range(1, N_VIDEO + 1):
        img = rng.integers(0, 256, (H, W) if grey else (H, W, 3), dtype=np.uint8)
        if ofs is not None:
            img[:4] = stripe(int(ofs[1] + (v - ofs[0]) * ofs[2]))
        out.append(img)
    return out


def build_tree(root, body, seed=0, subject="S1", mocap_format="mat", image_folder_cams=(), drop_labels=()):
    rng = np.random.default_rng(seed)
    sdir = root / subject
    for sub in ("Calibration_Data", "Image_Data", "Mocap_Data", "Sync_Data"):
        (sdir / sub).mkdir(parents=True, exist_ok=True)
    (root / "Background").mkdir(exist_ok=True)
    cams, frames = {}, {}
    for name, ofs in OFS.items():
        cams[name] = look_at_camera(rng, width=W, height=H)
        cams[name].to_cal(sdir / "Calibration_Data" / f"{name}.cal")
        frames[name] = camera_frames(rng, name, ofs)
        if name in image_folder_cams:                           # HumanEva-II: a folder of numbered images
            folder = sdir / "Image_Data" / f"Walking_1_({name})"
            folder.mkdir()
            for v, f in enumerate(frames[name], start=1):
                cv2.imwrite(str(folder / f"frame_{v:04d}.png"), f if f.ndim == 2 else f[..., ::-1])
        else:
            write_video(sdir / "Image_Data" / f"Walking_1_({name}).avi", frames[name], name.startswith("BW"))
        if ofs is not None:
            write_ofs(sdir / "Sync_Data" / f"Walking_1_({name}).ofs", *ofs)
        write_video(root / "Background" / f"Background_1_({name}).avi",
                    [f for f in camera_frames(rng, name, None)[:3]], name.startswith("BW"))
    a, b = random_valid_poses(body, 2, rng)
    s = np.linspace(0, 1, N_MOCAP)[:, None]
    poses = (1 - s) * a + s * b                                 # mocap frame m is poses[m - 1]
    labels, points = labelled_points(body, poses)
    points[MISSING_PHYSICAL - 1, labels.index("S1:STRN")] = 0.0     # exact zeros: missing
    points[MISSING_JOINT - 1, labels.index("S1:LHUO")] = 0.0
    keep = [i for i, l in enumerate(labels) if l.split(":")[-1] not in drop_labels]
    labels, points = [labels[i] for i in keep], points[:, keep]
    writer = mocap.write_mat if mocap_format == "mat" else mocap.write_c3d
    writer(sdir / "Mocap_Data" / f"Walking_1.{mocap_format}", labels, points, rate=120.0)
    return cams, frames, poses


@pytest.fixture(scope="module")
def tree(tmp_path_factory, body):
    root = tmp_path_factory.mktemp("humaneva")
    cams, frames, poses = build_tree(root, body)
    return root, cams, frames, poses


def test_sync_rule_by_hand():
    s = merge([("C1", OFS["C1"]), ("C2", OFS["C2"]), ("BW1", OFS["BW1"]), ("BW2", None)])
    assert s.start == EXPECTED_START and s.mocap_start == EXPECTED_T0 and s.mocap_step == RATE
    # A camera that starts before the mocap: the common time is clamped to 1 and the starts move on.
    s = merge([("C1", (1, 3, 2.0)), ("C2", (10, 20, 2.0))])
    # C2 start: 10 + (3 - 20) / 2 = 1.5; min 1 -> ct 3, starts 1 and 1.5; ct stays >= 1; rounding 1.5 -> 2
    assert s.start == {"C1": 1, "C2": 2} and s.mocap_start == 3.0
    s = merge([("C1", (5, 1, 2.0))])          # ct = 1 - 2 * 4 < 1 -> starts + 4.5 -> ct 1
    assert s.start == {"C1": 5} and s.mocap_start == 1.0
    with pytest.raises(ValueError, match="no camera"):
        merge([("C1", None)])


def test_index(tree):
    root = tree[0]
    assert humaneva.detect(root) and not humaneva.detect(root / "S1")
    (t,) = humaneva_index.trials(root)
    assert (t.subject, t.action, t.trial) == ("S1", "Walking", 1) and t.cameras == ["C1", "C2", "BW1", "BW2"]
    assert [r[4:] for r in humaneva_index.partitions("validate", "s1", "walking")] == [(6, 590, "Validate")]
    assert {r[1] for r in humaneva_index.partitions("Validate", action="Walking")} == {"S1", "S2", "S3"}
    assert humaneva_index.partitions("Train", "S1", "Walking", 1)[0][4:6] == (591, 1203)
    assert all(r[3] == 2 for r in humaneva_index.partitions("Test") if r[0] == "HumanEvaI")


def test_load_synchronises_cameras_frames_and_mocap(tree, body):
    root, cams, frames, poses = tree
    seq = st.datasets.load(root)
    assert seq.metadata["layout"] == "humaneva" and seq.metadata["camera_names"] == ["C1", "C2", "BW1"]
    assert seq.metadata["disabled_cameras"] == ["BW2"]                 # no .ofs
    assert list(seq.frame_numbers) == list(range(6, LAST + 1))          # frames 1-5 skipped
    for c, name in enumerate(["C1", "C2", "BW1"]):
        assert seq.cameras[c] == cams[name].with_size(W, H)
    for t, F in enumerate(seq.frame_numbers):
        position = int(EXPECTED_T0 + (F - 1) * RATE)
        imgs = seq.images(t)
        assert imgs[0].shape == (H, W, 3) and imgs[2].shape == (H, W)
        for c, name in enumerate(["C1", "C2", "BW1"]):
            assert np.all(imgs[c][:4] == stripe(position)), (name, F)   # every camera shows the same instant
            np.testing.assert_array_equal(imgs[c], frames[name][EXPECTED_START[name] + F - 2])   # lossless FFV1
    gt = seq.ground_truth
    positions = (EXPECTED_T0 + (seq.frame_numbers - 1) * RATE).astype(int)
    expected_valid = ~np.isin(positions, [MISSING_PHYSICAL, MISSING_JOINT])
    assert list(gt.valid) == list(expected_valid) and not expected_valid.all()
    assert np.isnan(gt.markers[~expected_valid]).all()                # missing frames flagged, not guessed
    truth = body.markers(poses[positions - 1])
    # The official head length (316 mm) is not our model's: all but the head top match exactly.
    np.testing.assert_allclose(gt.markers[expected_valid, :14], truth[expected_valid, :14], atol=1e-6)
    head_top = gt.markers[expected_valid, 14] - gt.endpoints[expected_valid, ev.ENDPOINT_NAMES.index("headProximal")]
    np.testing.assert_allclose(np.linalg.norm(head_top, axis=1), mocap.HEAD_LENGTH_MM)
    e = ev.body_endpoints(body, poses[positions - 1])
    head = ev.ENDPOINT_NAMES.index("headDistal")
    others = [k for k in range(20) if k != head]
    np.testing.assert_allclose(gt.endpoints[expected_valid][:, others], e[expected_valid][:, others], atol=1e-6)
    bg = seq.background_images(0)
    assert bg.shape == (3, H, W, 3) and seq.background_images(2).shape == (3, H, W)
    # Scoring the true poses: only the head top (316 mm official head against our 230 mm) differs.
    s = ev.score_poses(body, poses[positions - 1], gt)
    assert s.n_missing == 2 and s.mean == pytest.approx((mocap.HEAD_LENGTH_MM - body.lengths[17]) / 15)
    np.testing.assert_allclose(seq.initial_pose[3:6], truth[0, 1], atol=1e-6)


def test_head_length_and_camera_choice(tree, body):
    root, _, _, poses = tree
    seq = humaneva.load(root, subject="s1", action="WALKING", trial=1, cameras=["bw1", "C2"],
                        head_length_mm=body.lengths[17], frames=(6, 8))
    assert seq.metadata["camera_names"] == ["BW1", "C2"] and len(seq) == 3
    positions = (EXPECTED_T0 + (seq.frame_numbers - 1) * RATE).astype(int)
    np.testing.assert_allclose(seq.ground_truth.endpoints[0], ev.body_endpoints(body, poses[positions[0] - 1]),
                               atol=1e-6)
    for rule in ("official", "markers"):
        s = ev.score_poses(body, poses[positions - 1], seq.ground_truth, rule=rule)
        assert s.mean == pytest.approx(0.0, abs=1e-6) and s.n_missing == 1


def test_c3d_and_image_folders(tmp_path, body):
    cams, frames, poses = build_tree(tmp_path, body, seed=4, mocap_format="c3d", image_folder_cams=("C1", "BW1"))
    seq = humaneva.load(tmp_path, head_length_mm=body.lengths[17])
    assert seq.metadata["mocap"].endswith("Walking_1.c3d")
    for t, F in enumerate(seq.frame_numbers):
        for c, name in enumerate(["C1", "C2", "BW1"]):
            np.testing.assert_array_equal(seq.images(t)[c], frames[name][EXPECTED_START[name] + F - 2])
    positions = (EXPECTED_T0 + (seq.frame_numbers - 1) * RATE).astype(int)
    valid = seq.ground_truth.valid
    assert not valid.all()
    # c3d stores float32: agreement to a few hundredths of a mm
    np.testing.assert_allclose(seq.ground_truth.markers[valid], body.markers(poses[positions - 1])[valid], atol=0.05)


def test_interpolation_between_mocap_frames(tmp_path):
    pts = np.array([[[0.0, 0, 10]], [[10.0, 0, 10]], [[0.0, 0, 0]], [[30.0, 0, 10]]])   # frame 3 missing
    mocap.write_mat(tmp_path / "m.mat", ["RL:PELO"], pts)
    m = mocap.read_mocap(tmp_path / "m.mat")
    assert m.labels == ["RL:PELO"] and np.isnan(m.points[2]).all()
    out = m.sample([1.0, 1.5, 1.25, 2.0, 4.0, 2.5, 3.0, 4.5, 0.5], ["PELO"])[:, 0]
    np.testing.assert_allclose(out[:5], [[0, 0, 10], [5, 0, 10], [2.5, 0, 10], [10, 0, 10], [30, 0, 10]])
    assert np.isnan(out[5:]).all()          # a missing bracket, the missing frame, past the end, before the start


def test_xml_export_round_trip(tree, body, tmp_path):
    root, _, _, poses = tree
    seq = humaneva.load(root)
    positions = (EXPECTED_T0 + (seq.frame_numbers - 1) * RATE).astype(int)
    track = poses[positions - 1].copy()
    track[:, 3] += 10.0                                          # 1 cm off along x
    humaneva.export_results(tmp_path / "result.xml", seq, track)
    r = humaneva.read_results_xml(tmp_path / "result.xml")
    assert r["attributes"]["SubjectName"] == "S1" and r["attributes"]["ActionType"] == "Walking"
    assert r["attributes"]["Trial"] == "1" and r["attributes"]["FrameStart"] == "6" and r["camera"] == "N/A"
    assert list(r["frames"]) == list(seq.frame_numbers)
    np.testing.assert_allclose(r["endpoints"], ev.body_endpoints(body, track), atol=1e-6)   # %f: 6 decimals
    assert r["enabled"].all()
    valid = seq.ground_truth.valid
    assert np.isnan(r["errors"][~valid]).all()                   # N/A where the truth is missing
    np.testing.assert_allclose(r["errors"][valid], ev.official_error(ev.body_endpoints(body, track),
                                                                       seq.ground_truth.endpoints)[valid], atol=1e-5)
    text = (tmp_path / "result.xml").read_text()
    assert "<Name>torsoProximal</Name>" in text and "<Error>N/A</Error>" in text


def copy_tree(tree, tmp_path):
    dst = tmp_path / "he"
    shutil.copytree(tree[0], dst)
    return dst


def test_bad_calibration_is_named(tree, tmp_path):
    root = copy_tree(tree, tmp_path)
    (root / "S1" / "Calibration_Data" / "C2.cal").write_text(" ".join(["1.5"] * 21))
    with pytest.raises(st.FormatError, match=r"C2\.cal: expected 22 .* found 21"):
        humaneva.load(root)


def test_truncated_video_is_named(tree, tmp_path):
    root = copy_tree(tree, tmp_path)
    video = root / "S1" / "Image_Data" / "Walking_1_(C2).avi"
    data = video.read_bytes()
    video.write_bytes(data[: len(data) // 3])
    with pytest.raises(st.FormatError, match=r"Walking_1_\(C2\)\.avi: .*(frame|readable)"):
        humaneva.load(root)


def test_missing_camera_files_are_named(tree, tmp_path):
    root = copy_tree(tree, tmp_path)
    with pytest.raises(st.FormatError, match=r"Walking_1_\(BW2\)\.ofs: file not found"):
        humaneva.load(root, cameras=["C1", "BW2"])
    (root / "S1" / "Calibration_Data" / "C1.cal").unlink()
    with pytest.raises(st.FormatError, match=r"C1\.cal: file not found"):
        humaneva.load(root)
    # A camera whose video is gone still counts for the synchronisation (its .ofs is there).
    (root / "S1" / "Image_Data" / "Walking_1_(C1).avi").unlink()
    seq = humaneva.load(root)
    assert seq.metadata["camera_names"] == ["C2", "BW1"] and seq.metadata["sync"]["start"] == EXPECTED_START


def test_mocap_without_needed_labels_is_named(tmp_path, body):
    build_tree(tmp_path, body, drop_labels=("LHUO", "RTIO"))
    with pytest.raises(st.FormatError, match=r"Walking_1\.mat: mocap labels missing: LHUO, RTIO"):
        humaneva.load(tmp_path)
    bad = tmp_path / "S1" / "Mocap_Data" / "Walking_1.mat"
    import scipy.io
    scipy.io.savemat(str(bad), {"Markers": np.zeros((3, 2, 3))})
    with pytest.raises(st.FormatError, match=r"Walking_1\.mat: no 'ParameterGroup'"):
        humaneva.load(tmp_path)


def test_partition_needs_its_frames(tree):
    with pytest.raises(st.FormatError, match=r"partition Validate needs dataset frames up to 590"):
        humaneva.load(tree[0], partition="Validate")
    with pytest.raises(st.FormatError, match=r"no HumanEva trial matching subject=S2"):
        humaneva.load(tree[0], subject="S2")
    assert read_ofs(tree[0] / "S1" / "Sync_Data" / "Walking_1_(C1).ofs") == OFS["C1"]
