"""Learned person masks and the model cache without weights (crops mapped to the image, the cache's checks,
fetch-models from a wheel file); with weights (swarmtrack fetch-models), the selfie network's plumbing."""
import hashlib
import zipfile

import numpy as np
import pytest

from swarmtrack import models, segmentation
from swarmtrack.cli import main
from swarmtrack.keypoints import Keypoints2D
from swarmtrack.segmentation import SIZE, PersonMasks


def _square(value=255):
    crop = np.zeros((SIZE, SIZE), np.uint8)
    crop[64:192, 64:192] = value
    return crop


def test_crops_map_to_the_image_through_their_affine():
    crops = np.stack([np.stack([_square(), _square(100)])])         # 1 view, 2 frames
    A = np.array([[0.5, 0, 10], [0, 0.5, 20]])                      # crop pixel (x, y) -> (10 + x/2, 20 + y/2)
    affines = np.stack([np.stack([A, np.full((2, 3), np.nan)])])
    pm = PersonMasks(crops, affines, [(200, 150)])
    m = pm(0)[0]
    assert m.shape == (150, 200) and m.dtype == np.uint8 and set(np.unique(m)) == {0, 255}
    ys, xs = np.nonzero(m)
    assert (xs.min(), xs.max(), ys.min(), ys.max()) == (42, 105, 52, 115)
    assert not pm(1)[0].any()                                        # no person found: empty mask
    assert PersonMasks(crops[:, :1] // 3, affines[:, :1], [(200, 150)], threshold=0.3)(0)[0].any()
    assert not PersonMasks(crops[:, :1] // 3, affines[:, :1], [(200, 150)])(0)[0].any()
    with pytest.raises(IndexError, match="out of range"):
        pm(2)
    half = pm.rescaled([(100, 75)])(0)[0]                            # the tracker's half resolution
    ys, xs = np.nonzero(half)
    assert half.shape == (75, 100) and (xs.min(), xs.max(), ys.min(), ys.max()) == (21, 52, 26, 57)
    with pytest.raises(ValueError, match="sizes for"):
        pm.rescaled([(1, 1), (2, 2)])


def test_person_masks_reject_bad_input():
    crops, affines = np.zeros((2, 1, SIZE, SIZE), np.uint8), np.zeros((2, 1, 2, 3))
    with pytest.raises(ValueError, match="image sizes"):
        PersonMasks(crops, affines, [(10, 10)])
    with pytest.raises(ValueError, match="must be"):
        PersonMasks(crops[..., :8], affines, [(10, 10)] * 2)
    with pytest.raises(ValueError, match="threshold"):
        PersonMasks(crops, affines, [(10, 10)] * 2, threshold=1.5)
    kp = Keypoints2D(np.zeros((2, 1, 33, 2)), np.zeros((2, 1, 33)), np.zeros((2, 1)), np.zeros((2, 1), bool))
    with pytest.raises(ValueError, match="no segmentation"):
        PersonMasks.from_keypoints(kp, [None, None])


def _fake_wheel(path, payload=None, skip=None):
    with zipfile.ZipFile(path, "w") as z:
        for name, (inner, _) in models.MODELS.items():
            if name != skip:
                z.writestr(inner, payload if payload is not None else name.encode())
        z.writestr("mediapipe-0.10.14.dist-info/LICENSE", "Apache License 2.0")
    return path


def test_model_cache_checks_what_it_extracts(tmp_path, monkeypatch):
    with pytest.raises(FileNotFoundError, match="swarmtrack fetch-models"):
        models.model_path("pose_detection", tmp_path)
    with pytest.raises(ValueError, match="unknown"):
        models.model_path("yolo", tmp_path)
    with pytest.raises(ValueError, match="holds no"):
        models.extract_models(_fake_wheel(tmp_path / "a.whl", skip="pose_detection"), tmp_path / "m")
    with pytest.raises(ValueError, match="SHA-256"):
        models.extract_models(_fake_wheel(tmp_path / "b.whl"), tmp_path / "m")
    assert not models.available(folder=tmp_path / "m")
    # With the expected hashes of these small payloads, the files land in the cache with the licence.
    fake = {n: (inner, hashlib.sha256(n.encode()).hexdigest()) for n, (inner, _) in models.MODELS.items()}
    monkeypatch.setattr(models, "MODELS", fake)
    monkeypatch.setenv("SWARMTRACK_MODELS", str(tmp_path / "cache"))
    assert main(["fetch-models", "--wheel", str(_fake_wheel(tmp_path / "c.whl"))]) == 0
    assert models.available() and (tmp_path / "cache" / "LICENSE").read_text() == "Apache License 2.0"
    assert models.model_path("selfie_segmentation").read_bytes() == b"selfie_segmentation"


def test_fetch_models_reports_a_bad_wheel_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.whl"
    bad.write_text("not a zip")
    with pytest.raises(zipfile.BadZipFile):
        models.extract_models(bad, tmp_path)
    assert main(["fetch-models", "--dir", str(tmp_path), "--wheel", str(tmp_path / "missing.whl")]) == 2
    assert "missing.whl" in capsys.readouterr().err


@pytest.mark.skipif(not models.available(("selfie_segmentation",)), reason=f"models not in {models.cache_dir()}: "
                    "`swarmtrack fetch-models` downloads them (the tests above need none)")
def test_selfie_network_gives_a_mask_per_view_and_frame():
    from swarmtrack.reference.scene import look_at_camera
    cams = [look_at_camera(np.random.default_rng(0), width=120, height=200)]
    frames = [[np.full((200, 120, 3), 90, np.uint8)], [np.full((200, 120), 200, np.uint8)]]
    pm = segmentation.selfie_masks(frames, cams)
    assert pm.crops.shape == (1, 2, SIZE, SIZE) and pm.source == "selfie" and pm.seconds > 0
    assert pm(1)[0].shape == (200, 120)
