"""The Brown/PARSEC layout: byte-exact greyscale BMPs, export of any Sequence, loading it back, bad input."""
import struct

import cv2
import numpy as np
import pytest

import swarmtrack as st
from conftest import look_at_camera, random_valid_poses
from swarmtrack.body import write_poses
from swarmtrack.datasets import GroundTruth, Sequence, brown
from swarmtrack.datasets.bmp import encode_grey_bmp, read_bmp, write_grey_bmp

W, H, T = 37, 22, 4      # an odd width exercises the row padding


def test_bmp_header_bytes(tmp_path):
    img = np.arange(W * H, dtype=np.uint8).reshape(H, W)
    data = encode_grey_bmp(img)
    stride = 40                                        # 37 rounded up to a multiple of 4
    assert data[:2] == b"BM"
    size, r1, r2, offset = struct.unpack("<IHHI", data[2:14])
    assert (size, r1, r2, offset) == (1078 + stride * H, 0, 0, 1078) and len(data) == size
    fields = struct.unpack("<IiiHHIIiiII", data[14:54])
    assert fields == (40, W, H, 1, 8, 0, stride * H, 0, 0, 256, 0)   # biClrUsed = 256
    palette = np.frombuffer(data[54:1078], dtype=np.uint8).reshape(256, 4)
    assert np.array_equal(palette[:, 0], np.arange(256)) and np.array_equal(palette[:, 1], np.arange(256))
    assert np.array_equal(palette[:, 2], np.arange(256)) and not palette[:, 3].any()
    rows = np.frombuffer(data[1078:], dtype=np.uint8).reshape(H, stride)
    assert np.array_equal(rows[0, :W], img[-1])         # bottom-up
    assert not rows[:, W:].any()                        # zero padding
    write_grey_bmp(tmp_path / "a.bmp", img)
    assert (tmp_path / "a.bmp").read_bytes() == data
    assert np.array_equal(read_bmp(tmp_path / "a.bmp"), img)
    assert np.array_equal(cv2.imread(str(tmp_path / "a.bmp"), cv2.IMREAD_UNCHANGED), img)
    with pytest.raises(ValueError, match="uint8"):
        encode_grey_bmp(img.astype(np.float32))


def make_sequence(body, with_masks=True, seed=0):
    rng = np.random.default_rng(seed)
    cams = [look_at_camera(rng, width=W, height=H) for _ in range(3)]
    poses = random_valid_poses(body, T, rng)
    colour = rng.integers(0, 256, (T, H, W, 3), dtype=np.uint8)   # camera 0 in colour, the others grey
    grey = rng.integers(0, 256, (T, 2, H, W), dtype=np.uint8)
    masks = np.where(rng.uniform(size=(T, 3, H, W)) > 0.5, 255, 0).astype(np.uint8)
    bg = rng.integers(0, 256, (3, 5, H, W), dtype=np.uint8)
    markers = body.markers(poses)
    markers[2, 7] = np.nan                                        # a missing truth marker survives the trip
    seq = Sequence(name="synthetic", cameras=cams, body=body, n_frames=T,
                   frames=lambda t: [colour[t], grey[t, 0], grey[t, 1]],
                   backgrounds=lambda c: bg[c], masks=(lambda t: list(masks[t])) if with_masks else None,
                   ground_truth=GroundTruth(markers=markers, poses=poses), initial_pose=poses[0])
    return seq, colour, grey, masks


@pytest.fixture(scope="module")
def exported(tmp_path_factory, body):
    folder = tmp_path_factory.mktemp("brown")
    seq, colour, grey, masks = make_sequence(body)
    brown.export_brown(seq, folder)
    return folder, seq, colour, grey, masks


def test_export_writes_the_layout(exported):
    folder, seq, *_ = exported
    for c in (1, 2, 3):
        assert (folder / "CALIB" / f"Camera{c}.cal").read_text().split().__len__() == 25
        assert sorted(p.name for p in (folder / f"CAM{c}").iterdir()) == [f"image{i:04d}.bmp" for i in range(T)]
        assert len(list((folder / f"FG{c}").iterdir())) == T
        data = (folder / f"CAM{c}" / "image0000.bmp").read_bytes()
        assert struct.unpack("<HI", data[28:30] + data[46:50]) == (8, 256)   # biBitCount, biClrUsed
    for name in ("BodyShapeParameters.txt", "PoseParameters.txt", "InitialPose.txt"):
        assert (folder / name).is_file()


def test_load_gives_back_the_sequence(exported):
    folder, seq, colour, grey, masks = exported
    assert brown.detect(folder)
    back = st.datasets.load(folder)
    assert back.metadata["layout"] == "brown" and len(back) == T
    for a, b in zip(back.cameras, seq.cameras):
        assert a == b                                  # exact through the 25-number files, size from the BMPs
    for t in range(T):
        imgs = back.images(t)
        assert np.array_equal(imgs[0], cv2.cvtColor(colour[t], cv2.COLOR_RGB2GRAY))
        assert np.array_equal(imgs[1], grey[t, 0]) and np.array_equal(imgs[2], grey[t, 1])
        assert all(np.array_equal(m, masks[t, c]) for c, m in enumerate(back.foreground_masks(t)))
    np.testing.assert_array_equal(back.body.lengths, seq.body.lengths)
    np.testing.assert_array_equal(back.body.limbs, seq.body.limbs)
    np.testing.assert_array_equal(back.initial_pose, seq.initial_pose)
    np.testing.assert_array_equal(back.ground_truth.poses, seq.ground_truth.poses)
    np.testing.assert_array_equal(back.ground_truth.markers, seq.ground_truth.markers)   # NaN included
    assert list(back.ground_truth.valid) == [True, True, False, True]
    np.testing.assert_allclose(back.motion_prior.std, seq.body.motion_std)               # from PoseParameters


def test_tracker_results_read_back(exported, tmp_path):
    folder, seq, *_ = exported
    write_poses(tmp_path / "poses.txt", seq.ground_truth.poses)
    np.testing.assert_array_equal(brown.read_results(tmp_path), seq.ground_truth.poses)


def test_masks_from_backgrounds_when_the_sequence_has_none(tmp_path, body):
    seq, *_ = make_sequence(body, with_masks=False)
    brown.export_brown(seq, tmp_path, frames=[1, 3])
    back = brown.load(tmp_path)
    assert len(back) == 2
    expected = brown._background_difference_masks(seq, 30)(3)
    assert all(np.array_equal(a, b) for a, b in zip(back.foreground_masks(1), expected))
    np.testing.assert_array_equal(back.ground_truth.poses, seq.ground_truth.poses[[1, 3]])


def test_frame_count_is_the_frames_present_in_every_camera(exported, tmp_path):
    import shutil
    folder = tmp_path / "copy"
    shutil.copytree(exported[0], folder)
    (folder / "CAM2" / f"image{T - 1:04d}.bmp").unlink()
    assert len(brown.load(folder)) == T - 1


def test_missing_files_are_named(exported, tmp_path):
    import shutil
    folder = tmp_path / "copy"
    shutil.copytree(exported[0], folder)
    (folder / "CAM3" / "image0001.bmp").unlink()
    with pytest.raises(st.FormatError, match=r"CAM3/image0001\.bmp: file not found \(frame 1 is missing"):
        brown.load(folder)
    shutil.copy(folder / "CAM3" / "image0000.bmp", folder / "CAM3" / "image0001.bmp")
    (folder / "CALIB" / "Camera2.cal").unlink()
    with pytest.raises(st.FormatError, match=r"CALIB/Camera2\.cal: file not found"):
        brown.load(folder)
    (folder / "CALIB" / "Camera2.cal").write_text(" ".join(["1"] * 21))
    with pytest.raises(st.FormatError, match=r"Camera2\.cal: expected 22 .* found 21"):
        brown.load(folder)
