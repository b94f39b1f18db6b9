"""Reading frames fast: GreyBmpReader gives OpenCV's values for every BMP (its own path for the grey layout,
OpenCV for the rest), the Brown loader's read_into gives what frames() and masks() give, and the tracking
loop's ObservationPipeline gives the same results as the plain loop, with reading errors at their frame."""
import dataclasses
import shutil
import struct

import cv2
import numpy as np
import pytest

import swarmtrack as st
from swarmtrack.datasets import brown
from swarmtrack.datasets.bmp import GreyBmpReader, encode_grey_bmp, read_bmp
from swarmtrack.read_ahead import ObservationPipeline
from swarmtrack.synth import make_sequence
from swarmtrack.tracking import poses_of, track_sequence

W, H = 37, 22      # an odd width: rows padded to 40 bytes


@pytest.fixture
def image():
    return np.random.default_rng(0).integers(0, 256, (H, W), dtype=np.uint8)


def _variants(image):
    """name -> BMP bytes: ours, top-down, colour, another palette, fewer palette entries."""
    ours = encode_grey_bmp(image)
    top_down = bytearray(ours[:1078]) + b"".join(ours[1078 + r * 40:1078 + (r + 1) * 40] for r in reversed(range(H)))
    struct.pack_into("<i", top_down, 22, -H)                     # a negative height: rows stored top-down
    ok, colour = cv2.imencode(".bmp", np.dstack([image, 255 - image, image // 2]))
    inverted = bytearray(ours)
    palette = np.frombuffer(ours[54:1078], np.uint8).reshape(256, 4).copy()
    palette[:, :3] = 255 - palette[:, :3]
    inverted[54:1078] = palette.tobytes()
    tinted = bytearray(ours)
    palette[:, :3] = np.arange(256)[:, None] // np.array([1, 2, 3])
    tinted[54:1078] = palette.tobytes()
    reserved = bytearray(ours)
    reserved[54 + 3:1078:4] = b"\xff" * 256                        # the palette's fourth bytes filled
    return {"ours": bytes(ours), "top-down": bytes(top_down), "colour": colour.tobytes(),
            "inverted palette": bytes(inverted), "tinted palette": bytes(tinted), "reserved bytes": bytes(reserved)}


def test_the_reader_gives_opencvs_values_for_every_kind_of_bmp(tmp_path, image):
    reader = GreyBmpReader()
    for name, data in _variants(image).items():
        path = tmp_path / f"{name}.bmp"
        path.write_bytes(data)
        expected = read_bmp(path)
        assert np.array_equal(reader.read(path), expected), name
        out = np.full((H, W), 7, np.uint8)
        assert reader.read(path, out) is out and np.array_equal(out, expected), name
        assert np.array_equal(reader.read(path, threshold=127),
                              np.where(expected > 127, 255, 0).astype(np.uint8)), name
    for name in ("ours", "top-down", "reserved bytes"):    # the fast path's files
        assert reader._pixels(tmp_path / f"{name}.bmp") is not None and np.array_equal(
            reader.read(tmp_path / f"{name}.bmp"), image)
    assert reader._pixels(tmp_path / "tinted palette.bmp") is None            # OpenCV's


def test_the_reader_names_the_file_that_is_wrong(tmp_path, image):
    reader = GreyBmpReader()
    path = tmp_path / "a.bmp"
    path.write_bytes(encode_grey_bmp(image))
    with pytest.raises(st.FormatError, match=r"a\.bmp: image is 37 x 22, expected 36 x 22"):
        reader.read(path, np.empty((H, W - 1), np.uint8))
    path.write_bytes(encode_grey_bmp(image)[:1500])                 # truncated in the pixels
    with pytest.raises(st.FormatError, match=r"a\.bmp: not a readable image"):
        reader.read(path)
    with pytest.raises(st.FormatError, match=r"b\.bmp: file not found"):
        reader.read(tmp_path / "b.bmp")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    seq = make_sequence(frames=6, seed=2, noise="clean", backgrounds=2)
    return brown.export_brown(seq, tmp_path_factory.mktemp("brown"))


def test_read_into_gives_what_frames_and_masks_give(folder):
    seq = brown.load(folder)
    images, masks = seq.frame_buffers()
    for t in range(len(seq)):
        seq.read_into(t, images, masks)
        assert all(np.array_equal(a, b) for a, b in zip(images, seq.images(t)))
        assert all(np.array_equal(a, b) for a, b in zip(masks, seq.foreground_masks(t)))
    fx = seq.feature_extractor()
    obs = seq.observation(3)
    plain = fx.extract(seq.images(3), seq.foreground_masks(3))
    for c in range(len(seq.cameras)):
        assert np.array_equal(obs.edge_map(c), plain.edge_map(c))
        assert np.array_equal(obs.silhouette_map(c), plain.silhouette_map(c))


def test_the_pipeline_gives_the_plain_loops_results(folder, tmp_path):
    seq = brown.load(folder)
    for algorithm in ("apsopf", "apf"):
        runs = [track_sequence(seq, algorithm, seed=3, progress=False, plots=False, exports=False, read_ahead=ahead,
                               out_dir=tmp_path / f"{algorithm}-{ahead}") for ahead in (False, True)]
        assert np.array_equal(poses_of(runs[0]), poses_of(runs[1]))
        assert (tmp_path / f"{algorithm}-True" / "progress.jsonl").read_text().count("\n") == len(seq) + 1


def test_the_pipeline_raises_a_reading_error_at_its_frame(folder, tmp_path):
    broken = tmp_path / "broken"
    shutil.copytree(folder, broken)
    bad = broken / "CAM2" / "image0003.bmp"
    bad.write_bytes(bad.read_bytes()[:3000])
    seq = brown.load(broken)
    with ObservationPipeline(seq, 0, len(seq)) as pipe:
        for t in range(3):
            obs, seconds = pipe.next()
            assert obs.cameras == len(seq.cameras) and seconds >= 0
            pipe.stepped()
        with pytest.raises(st.FormatError, match=r"CAM2/image0003\.bmp: not a readable image"):
            pipe.next()
    with pytest.raises(st.FormatError, match=r"image0003\.bmp"):
        track_sequence(seq, "apsopf", progress=False, plots=False, exports=False, out_dir=tmp_path / "run")
    log = (tmp_path / "run" / "progress.jsonl").read_text().splitlines()
    assert len(log) == 1 + 3                        # the configuration and frames 0-2, then the error


@pytest.mark.parametrize("reader", ["core", "python"])
def test_a_pipeline_left_early_stops_its_thread(folder, reader):
    seq = brown.load(folder)
    if reader == "python":
        seq = dataclasses.replace(seq, frame_files=None)
    pipe = ObservationPipeline(seq, 0, len(seq))
    assert (pipe._reader is not None) == (reader == "core")
    pipe.next()
    pipe.close()                                    # without stepped(): its thread waits for that, and stops
    if reader == "python":
        assert not pipe._thread.is_alive()
    else:                                           # joined by close(); a closed reader gives no more frames
        with pytest.raises(RuntimeError, match="closed"):
            pipe.stepped()
            pipe._reader.next()
