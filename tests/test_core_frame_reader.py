"""The core's frame path (bmp_file.hpp, FeatureExtractor.extract_files, frame_reader.hpp): BMP files read
straight into the maps give OpenCV's values and the same observations as the Python reader; every other
file goes to the Python reader, which gives the same values and the same one-line errors as before."""
import dataclasses
import shutil
import struct

import cv2
import numpy as np
import pytest

import swarmtrack as st
from swarmtrack import _core
from swarmtrack.datasets import brown
from swarmtrack.datasets.bmp import encode_grey_bmp, read_bmp
from swarmtrack.read_ahead import ObservationPipeline
from swarmtrack.synth import make_sequence
from swarmtrack.tracking import poses_of, track_sequence

W, H = 37, 22      # an odd width: 8-bit rows padded to 40 bytes, 24-bit rows (111 bytes) to 112


def _rle8(image):
    """An 8-bit run-length encoded (BI_RLE8) BMP of image with the grey-ramp palette: the core leaves it to
    OpenCV."""
    h, w = image.shape
    runs = bytearray()
    for row in image[::-1]:
        for v in row:
            runs += bytes([1, int(v)])
        runs += b"\x00\x00"
    runs += b"\x00\x01"
    palette = (np.repeat(np.arange(256, dtype=np.uint8), 4).reshape(256, 4) * np.uint8([1, 1, 1, 0])).tobytes()
    head = struct.pack("<IiiHHIIiiII", 40, w, h, 1, 8, 1, len(runs), 0, 0, 256, 0)
    return struct.pack("<2sIHHI", b"BM", 14 + 40 + 1024 + len(runs), 0, 0, 14 + 40 + 1024) + head + palette + runs


def _variants(image):
    """name -> (BMP bytes, whether the core's reader takes it)."""
    ours = encode_grey_bmp(image)
    top_down = bytearray(ours[:1078]) + b"".join(ours[1078 + r * 40:1078 + (r + 1) * 40] for r in reversed(range(H)))
    struct.pack_into("<i", top_down, 22, -H)                     # a negative height: rows stored top-down
    colour = cv2.imencode(".bmp", np.dstack([image, 255 - image, image // 2]))[1].tobytes()   # 24 bits
    colour_top_down = bytearray(colour[:54]) + b"".join(colour[54 + r * 112:54 + (r + 1) * 112]
                                                         for r in reversed(range(H)))
    struct.pack_into("<i", colour_top_down, 22, -H)
    palette = np.frombuffer(ours[54:1078], np.uint8).reshape(256, 4).copy()
    inverted = bytearray(ours)
    inverted[54:1078] = (255 - palette).tobytes()
    tinted = bytearray(ours)
    palette[:, :3] = np.arange(256)[:, None] // np.array([1, 2, 3])
    tinted[54:1078] = palette.tobytes()
    reserved = bytearray(ours)
    reserved[54 + 3:1078:4] = b"\xff" * 256                        # the palette's fourth bytes filled
    short_palette = bytearray(ours)                               # 16 entries given; the rest read as black
    struct.pack_into("<I", short_palette, 46, 16)
    bgra = cv2.imencode(".bmp", np.dstack([image, image, image, image]))[1].tobytes()
    return {"ours": (bytes(ours), True), "top-down": (bytes(top_down), True), "colour": (colour, True),
            "colour top-down": (bytes(colour_top_down), True), "inverted palette": (bytes(inverted), True),
            "tinted palette": (bytes(tinted), True), "reserved bytes": (bytes(reserved), True),
            "short palette": (bytes(short_palette), True), "rle8": (_rle8(image), False),
            "32 bits": (bgra, bgra[28] == 24)}


@pytest.fixture
def image():
    return np.random.default_rng(0).integers(0, 256, (H, W), dtype=np.uint8)


def test_the_core_reads_what_opencv_reads(tmp_path, image):
    for name, (data, taken) in _variants(image).items():
        path = tmp_path / f"{name}.bmp"
        path.write_bytes(data)
        expected = read_bmp(path)                                # OpenCV's grey values
        status, grey = _core.read_grey_bmp(str(path), W, H)
        assert (status == "taken") == taken, (name, status)
        if not taken:
            assert status == "another BMP layout" and grey is None, name
            if name == "rle8":
                assert np.array_equal(expected, image)                # (the encoder above is right)
            continue
        assert np.array_equal(grey, expected), name
        for threshold in (0, 127, 254):
            status, mask = _core.read_grey_bmp(str(path), W, H, threshold)
            assert np.array_equal(mask, np.where(expected > threshold, 255, 0).astype(np.uint8)), (name, threshold)


def test_the_core_leaves_bad_files_to_the_general_reader(tmp_path, image):
    path = tmp_path / "a.bmp"
    data = encode_grey_bmp(image)
    path.write_bytes(data)
    assert _core.read_grey_bmp(str(path), W - 1, H)[0] == "another size"
    assert _core.read_grey_bmp(str(path), W, H + 1)[0] == "another size"
    path.write_bytes(data[:1500])
    assert _core.read_grey_bmp(str(path), W, H) == ("truncated", None)
    path.write_bytes(data[:40])
    assert _core.read_grey_bmp(str(path), W, H)[0] == "another BMP layout"
    path.write_bytes(b"P5\n37 22\n255\n" + image.tobytes())
    assert _core.read_grey_bmp(str(path), W, H)[0] == "another BMP layout"
    assert _core.read_grey_bmp(str(tmp_path / "missing.bmp"), W, H) == ("unreadable", None)
    assert _core.read_grey_bmp(str(tmp_path), W, H) == ("unreadable", None)      # a folder
    with pytest.raises(ValueError, match="threshold"):
        _core.read_grey_bmp(str(path), W, H, 256)


def test_extract_files_gives_extract_of_the_files_contents(tmp_path, image):
    """Two cameras of different sizes; images and masks in every layout the core takes; one camera on its
    background model."""
    rng = np.random.default_rng(1)
    sizes = [(W, H), (64, 48)]
    other = rng.integers(0, 256, (48, 64), dtype=np.uint8)
    backgrounds = [rng.integers(0, 256, (3, h, w), dtype=np.uint8) for w, h in sizes]
    fx = st.FeatureExtractor(sizes)
    for c, bg in enumerate(backgrounds):
        fx.learn_background(c, bg)
    cv2.imwrite(str(tmp_path / "b.bmp"), other)
    (tmp_path / "bmask.bmp").write_bytes(encode_grey_bmp(np.where(other > 100, 200, 3).astype(np.uint8)))
    recycled = st.Observation()
    for name, (data, taken) in _variants(image).items():
        if not taken:
            continue
        (tmp_path / "a.bmp").write_bytes(data)
        (tmp_path / "amask.bmp").write_bytes(data)             # the same file as a mask: grey > 127
        images = [read_bmp(tmp_path / "a.bmp"), read_bmp(tmp_path / "b.bmp")]
        for masks, mask_arrays in (
                ([str(tmp_path / "amask.bmp"), str(tmp_path / "bmask.bmp")],
                 [np.where(images[0] > 127, 255, 0).astype(np.uint8), (read_bmp(tmp_path / "bmask.bmp") > 127) * 255]),
                ([None, str(tmp_path / "bmask.bmp")], [None, (read_bmp(tmp_path / "bmask.bmp") > 127) * 255]),
                (None, None)):
            if mask_arrays is not None:
                mask_arrays = [None if m is None else m.astype(np.uint8) for m in mask_arrays]
            expected = fx.extract(images, mask_arrays)
            got = fx.extract_files([str(tmp_path / "a.bmp"), str(tmp_path / "b.bmp")], masks, 127, out=recycled)
            assert got is recycled, name
            for c in range(2):
                assert np.array_equal(got.edge_map(c), expected.edge_map(c)), (name, c)
                assert np.array_equal(got.silhouette_map(c), expected.silhouette_map(c)), (name, c)
    (tmp_path / "a.bmp").write_bytes(_rle8(image))               # refused: None, for the general path
    assert fx.extract_files([str(tmp_path / "a.bmp"), str(tmp_path / "b.bmp")]) is None
    with pytest.raises(ValueError, match="expected 2 paths"):
        fx.extract_files([str(tmp_path / "b.bmp")])


@pytest.fixture(scope="module", params=[161, 164])
def folder(tmp_path_factory, request):
    """A Brown folder of odd width (161: rows padded to 164 bytes) or not (164), frames in several BMP
    layouts."""
    width = request.param
    seq = make_sequence(frames=5, seed=4, noise="clean", backgrounds=2, width=width, height=122)
    root = brown.export_brown(seq, tmp_path_factory.mktemp("brown"))
    top_down = root / "CAM4" / "image0002.bmp"
    data = bytearray(top_down.read_bytes())
    stride = (width + 3) // 4 * 4
    rows = [data[1078 + r * stride:1078 + (r + 1) * stride] for r in range(122)]
    data[1078:] = b"".join(reversed(rows))
    struct.pack_into("<i", data, 22, -122)                                      # rows stored top-down
    top_down.write_bytes(bytes(data))
    cam, fg = root / "CAM2" / "image0001.bmp", root / "FG3" / "image0002.bmp"
    cv2.imwrite(str(cam), np.dstack([read_bmp(cam)] * 3))                     # 24 bits
    data = bytearray(fg.read_bytes())
    data[54:1078] = bytes(np.repeat(255 - np.arange(256, dtype=np.uint8), 4))   # an inverted palette
    fg.write_bytes(bytes(data))
    cam = root / "CAM1" / "image0003.bmp"
    cam.write_bytes(_rle8(read_bmp(cam)))                                       # left to OpenCV
    return root


@pytest.mark.parametrize("options", [None, st.FeatureOptions(mask_edges_with_silhouette=True, mask_dilation_px=2)])
def test_brown_observations_are_the_python_readers(folder, options):
    seq = brown.load(folder)
    assert seq.frame_files is not None
    fx = seq.feature_extractor(options)
    for t in range(len(seq)):
        fast, general = seq.observation(t, options), seq.general_observation(t, options)
        plain = fx.extract(seq.images(t), seq.foreground_masks(t))
        for c in range(len(seq.cameras)):
            for obs in (fast, general):
                assert np.array_equal(obs.edge_map(c), plain.edge_map(c)), (t, c)
                assert np.array_equal(obs.silhouette_map(c), plain.silhouette_map(c)), (t, c)
    images, masks, threshold = seq.frame_files(3)
    assert fx.extract_files(images, masks, threshold) is None                  # frame 3's RLE file


def test_the_core_reader_gives_the_python_readers_track(folder, tmp_path):
    seq = brown.load(folder)
    python = dataclasses.replace(seq, frame_files=None)                         # the Python thread's pipeline
    with ObservationPipeline(seq, 0, len(seq)) as pipe:
        assert pipe._reader is not None
    # On 2 threads the next frame is read after each step, on 1 beside it (the loop's threads leave a core).
    ways = [(python, False, 2), (python, True, 2), (seq, True, 2), (seq, False, 2), (python, True, 1), (seq, True, 1)]
    for algorithm in ("apsopf", "pf"):
        runs = [track_sequence(s, algorithm, seed=5, threads=threads, progress=False, plots=False, exports=False,
                               read_ahead=ahead, out_dir=tmp_path / f"{algorithm}-{k}")
                for k, (s, ahead, threads) in enumerate(ways)]
        for run in runs[1:]:
            assert np.array_equal(poses_of(runs[0]), poses_of(run)), algorithm


@pytest.mark.parametrize("damage, message", [
    ("truncate", r"CAM2/image0003\.bmp: not a readable image"),
    ("delete", r"CAM2/image0003\.bmp: file not found"),
    ("resize", r"CAM2/image0003\.bmp: image is {w1} x 122, the camera's first frame is {w} x 122"),
    ("garbage", r"CAM2/image0003\.bmp: not a readable image"),
])
def test_bad_files_get_the_python_readers_errors_at_their_frame(folder, tmp_path, damage, message):
    broken = tmp_path / "broken"
    shutil.copytree(folder, broken)
    bad = broken / "CAM2" / "image0003.bmp"
    seq = brown.load(broken)
    if damage == "truncate":
        bad.write_bytes(bad.read_bytes()[:3000])
    elif damage == "delete":
        bad.unlink()
    elif damage == "resize":
        bad.write_bytes(encode_grey_bmp(read_bmp(bad)[:, :-1]))
    else:
        bad.write_bytes(b"BM" + bytes(5000))
    message = message.format(w=seq.cameras[1].width, w1=seq.cameras[1].width - 1)
    with pytest.raises(st.FormatError, match=message):
        seq.general_observation(3)
    with pytest.raises(st.FormatError, match=message):
        seq.observation(3)
    with ObservationPipeline(seq, 0, len(seq)) as pipe:
        for t in range(3):
            obs, seconds = pipe.next()
            assert obs.cameras == len(seq.cameras) and seconds >= 0
            pipe.stepped()
        with pytest.raises(st.FormatError, match=message):
            pipe.next()
