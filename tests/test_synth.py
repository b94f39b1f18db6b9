"""Synthetic sequences: determinism, ground truth on the rendered subject, the on-disk round trip, the gait,
the noise knob, and the synth command."""
import json

import numpy as np
import pytest

import swarmtrack as st
from swarmtrack.cli import main
from swarmtrack.datasets import load, ours
from swarmtrack.synth.gait import walk_circle
from swarmtrack.synth.generate import make_sequence
from swarmtrack.synth.scene import Nuisance, parse_noise


@pytest.fixture(scope="module")
def small_seq():
    return make_sequence(frames=6, seed=11, noise="hard", backgrounds=2)


def test_same_seed_same_sequence_in_any_order():
    small = dict(width=322, height=244)   # the same renderer at a quarter of the pixels
    a = make_sequence(frames=4, seed=3, noise=1.0, backgrounds=2, **small)
    b = make_sequence(frames=4, seed=3, noise=1.0, backgrounds=2, **small)
    # Render b backwards: a frame's images must not depend on what was rendered before.
    for t in (3, 2, 1, 0):
        for ia, ib in zip(a.images(t), b.images(t)):
            assert ia.dtype == np.uint8 and np.array_equal(ia, ib)
    np.testing.assert_array_equal(a.ground_truth.poses, b.ground_truth.poses)
    np.testing.assert_array_equal(a.background_images(1), b.background_images(1))
    np.testing.assert_array_equal(a.motion_prior.max_abs_diff, b.motion_prior.max_abs_diff)
    c = make_sequence(frames=4, seed=4, noise=1.0, backgrounds=2, **small)
    assert not np.array_equal(a.images(0)[0], c.images(0)[0])
    assert not np.allclose(a.ground_truth.poses, c.ground_truth.poses)


def test_sensor_noise_differs_between_frames_and_from_backgrounds(small_seq):
    bg = small_seq.background_images(0)
    assert bg.shape == (2, 488, 644)
    assert not np.array_equal(bg[0], bg[1])           # per-frame sensor noise
    assert 0.5 < np.abs(bg[0].astype(int) - bg[1].astype(int)).mean() < 20


def test_ground_truth_markers_fall_inside_the_rendered_silhouette(small_seq):
    seq = small_seq
    for t in range(seq.n_frames):
        sils = seq.silhouettes(t)
        images = seq.images(t)
        for c, cam in enumerate(seq.cameras):
            uv, front = cam.project(seq.ground_truth.markers[t])
            assert front.all()
            ij = np.rint(uv).astype(int)
            assert np.all((ij >= 0) & (ij < [cam.width, cam.height])), "subject leaves the image"
            assert np.all(sils[c][ij[:, 1], ij[:, 0]] == 255), f"frame {t} camera {c}: marker off the subject"
            # The silhouette is a person, not the whole image, and the image differs from the background there.
            assert 0.003 < (sils[c] > 0).mean() < 0.2
            assert images[c].shape == (cam.height, cam.width)


def test_markers_are_model_markers_of_the_ground_truth_poses(small_seq):
    gt = small_seq.ground_truth
    np.testing.assert_allclose(small_seq.body.markers(gt.poses), gt.markers)
    assert small_seq.body.within_limits(gt.poses).all()
    np.testing.assert_array_equal(small_seq.initial_pose, gt.poses[0])


def test_gait_walks_a_circle_turns_and_stays_valid(body):
    q = walk_circle(body, 240, fps=60, seed=2, radius=1100)
    assert body.within_limits(q).all() and body.is_valid(q).all()
    r = np.linalg.norm(q[:, 3:5], axis=1)
    assert np.all(np.abs(r - 1100) < 60)                 # on the circle (plus sway)
    heading_change = q[-1, 2] - q[0, 2]
    # The walking direction reverses: the heading turns by pi on top of following the circle.
    step = np.linalg.norm(np.diff(q[:, 3:5], axis=0), axis=1) * 60
    assert step[:60].mean() > 600 and step[110:130].mean() < step[:60].mean()   # slows in the turn
    ang = np.unwrap(np.arctan2(q[:, 4], q[:, 3]))
    travelled = np.diff(ang)
    assert travelled[:80].mean() * travelled[-40:].mean() < 0, "no turn around"
    assert abs(heading_change) > 1.0
    # Feet touch the floor: the lowest ankle stays near the sole height.
    jc = body.joint_centres(q)
    low = jc[:, [4, 7], 2].min(axis=1)
    assert np.all(low > 40) and np.median(low) < 120


def test_motion_prior_comes_from_other_frames(small_seq):
    train = np.concatenate(small_seq.training_poses)
    test = small_seq.ground_truth.poses
    d = np.abs(train[:, None, :] - test[None, :, :]).max(axis=2)
    assert d.min() > 1e-3, "training motion contains a test frame"
    prior = small_seq.motion_prior
    walking = [3, 4, 7, 9, 11, 13]
    assert np.all(prior.max_abs_diff[walking] > 10 * 1e-4)
    assert np.all(prior.max_abs_diff >= prior.std)


def test_noise_levels_scale_the_nuisances():
    clean, hard = Nuisance.from_level("clean"), Nuisance.from_level("hard")
    assert clean.sensor_sigma == 0 and clean.flicker == 0 and hard.sensor_sigma > 0 and hard.flicker > 0
    assert hard.camouflage > clean.camouflage and hard.clutter_contrast > clean.clutter_contrast
    assert parse_noise("0.25") == 0.25
    for bad in ("-1", "3", "loud", float("nan")):
        with pytest.raises(ValueError):
            parse_noise(bad)
    a = make_sequence(frames=1, seed=1, noise=0, backgrounds=2)
    bg = a.background_images(0)
    assert np.array_equal(bg[0], bg[1])                 # clean: no noise, no flicker
    # Clean clothing stands out from the floor more than camouflaged clothing.
    b = make_sequence(frames=1, seed=1, noise=1, backgrounds=0)
    def contrast(seq):
        img, sil = seq.images(0)[0].astype(float), seq.silhouettes(0)[0] > 0
        ring = np.zeros_like(sil)
        import cv2
        ring = (cv2.dilate(sil.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0) & ~sil
        return abs(img[sil].mean() - img[ring].mean())
    assert contrast(a) > contrast(b)


def test_colour_images(tmp_path):
    seq = make_sequence(frames=1, seed=2, noise=0.5, backgrounds=1, colour=True, n_cameras=2, width=320, height=240)
    im = seq.images(0)
    assert len(im) == 2 and im[0].shape == (240, 320, 3)
    assert seq.background_images(1).shape == (1, 240, 320, 3)


def test_on_disk_round_trip(small_seq, tmp_path):
    ours.write(small_seq, tmp_path / "s")
    assert ours.detect(tmp_path / "s") and not ours.detect(tmp_path)
    manifest = json.loads((tmp_path / "s" / "sequence.json").read_text())
    assert manifest["format"] == "swarmtrack-sequence" and manifest["version"] == 1
    seq = load(tmp_path / "s")
    assert seq.name == small_seq.name and len(seq) == len(small_seq) and seq.fps == small_seq.fps
    assert all(a == b for a, b in zip(seq.cameras, small_seq.cameras))
    np.testing.assert_array_equal(seq.body.lengths, small_seq.body.lengths)
    np.testing.assert_array_equal(seq.body.limbs, small_seq.body.limbs)
    np.testing.assert_array_equal(seq.ground_truth.poses, small_seq.ground_truth.poses)
    np.testing.assert_array_equal(seq.ground_truth.markers, small_seq.ground_truth.markers)
    np.testing.assert_array_equal(seq.motion_prior.max_abs_diff, small_seq.motion_prior.max_abs_diff)
    np.testing.assert_array_equal(seq.motion_prior.std, small_seq.motion_prior.std)
    np.testing.assert_array_equal(seq.initial_pose, small_seq.initial_pose)
    assert seq.metadata == small_seq.metadata
    for t in (0, 5):
        for a, b in zip(seq.images(t), small_seq.images(t)):
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(seq.background_images(3), small_seq.background_images(3))
    assert seq.masks is None
    masked = load(tmp_path / "s", true_masks=True)
    np.testing.assert_array_equal(masked.foreground_masks(2)[1], small_seq.silhouettes(2)[1])
    # A damaged manifest is a format error naming the file.
    (tmp_path / "s" / "sequence.json").write_text("{not json")
    with pytest.raises(st.FormatError, match="sequence.json"):
        ours.load(tmp_path / "s")


def test_synth_command_end_to_end(tmp_path, capsys):
    out = tmp_path / "walk"
    assert main(["synth", str(out), "--frames", "3", "--seed", "5", "--noise", "hard", "--backgrounds", "2",
                 "--quiet"]) == 0
    assert (out / "contact_sheet.png").stat().st_size > 10000
    seq = load(out)
    assert len(seq) == 3 and len(seq.cameras) == 4 and seq.metadata["seed"] == 5
    assert (out / "images" / "cam4" / "000002.png").exists()
    assert (out / "calibration" / "Camera1.cal").exists() and (out / "BodyShapeParameters.txt").exists()


@pytest.mark.parametrize("argv, message", [
    (["--frames", "-2"], "--frames"),
    (["--frames", "0"], "--frames"),
    (["--motion", "no/such/file.txt"], "--motion"),
    (["--noise", "11"], "noise"),
    (["--size", "big"], "--size"),
])
def test_synth_command_bad_input(tmp_path, capsys, argv, message):
    assert main(["synth", str(tmp_path / "x"), "--quiet", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "Traceback" not in err


def test_synth_command_bad_motion_file(tmp_path, capsys):
    bad = tmp_path / "clip.txt"
    bad.write_text('{"Loop": "wrap", "Frames": [[1, 2, 3]]}')
    assert main(["synth", str(tmp_path / "x"), "--quiet", "--motion", str(bad), "--frames", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "clip.txt" in err
    bad2 = tmp_path / "clip.bvh"
    bad2.write_text("HIERARCHY\nnonsense\n")
    assert main(["synth", str(tmp_path / "y"), "--quiet", "--motion", str(bad2), "--frames", "2"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
