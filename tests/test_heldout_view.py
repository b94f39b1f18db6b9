"""Held-out-view IoU on a synthetic scene: the true pose fills the painted person, a wrong one does not, and
the driver tracks without the held-out camera."""
import dataclasses

import cv2
import numpy as np
import pytest

from swarmtrack.datasets.sequence import Sequence
from swarmtrack.heldout_view import held_out_views, mask_iou, silhouette_iou, views_subset
from swarmtrack.model_silhouette import cone_outline_points, model_silhouette
from swarmtrack.reference.scene import Scene, paint_body


@pytest.fixture(scope="module")
def scene(body):
    return Scene(body, seed=2, width=320, height=240)


def _true_mask(scene, pose, cam):
    return paint_body(np.zeros((cam.height, cam.width), np.uint8), scene.body, pose, cam, 255)


def test_silhouette_covers_the_cones_and_nothing_far_from_them(scene):
    body = scene.body
    rng = np.random.default_rng(0)
    for cam in scene.cameras:
        ours = model_silhouette(body, cam, scene.pose) > 0
        quads = _true_mask(scene, scene.pose, cam) > 127         # the likelihood's outline (antialiased), no caps
        assert (ours & quads).sum() >= 0.97 * quads.sum()
        assert ours.sum() < 1.2 * quads.sum()
        # Points anywhere on the cones' surfaces (an independent sampling) land inside, 1 px slack.
        rings = cone_outline_points(body, scene.pose, samples=64)                     # (10, 128, 3)
        t = rng.uniform(size=(10, 64, 1))
        surface = (1 - t) * rings[:, :64] + t * rings[:, 64:]                         # along the cone sides
        uv, front = cam.project(np.ascontiguousarray(surface.reshape(-1, 3)))
        uv = np.round(uv[front]).astype(int)
        inside = (uv[:, 0] >= 0) & (uv[:, 0] < cam.width) & (uv[:, 1] >= 0) & (uv[:, 1] < cam.height)
        grown = cv2.dilate(ours.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        assert grown[uv[inside, 1], uv[inside, 0]].mean() > 0.995
        moved = scene.pose.copy()
        moved[3:6] += 250.0 * np.asarray(cam.R)[0]               # 25 cm to the side, as this camera sees it
        assert mask_iou(model_silhouette(body, cam, moved), ours) < 0.6


def test_mask_iou_and_bad_input(body, scene):
    a = np.zeros((4, 4), np.uint8)
    b = a.copy()
    a[:2], b[1:3] = 255, 1
    assert mask_iou(a, b) == pytest.approx(1 / 3)
    assert np.isnan(mask_iou(np.zeros((3, 3)), np.zeros((3, 3))))
    with pytest.raises(ValueError, match="differ"):
        mask_iou(a, np.zeros((3, 3)))
    cam = scene.cameras[0]
    with pytest.raises(ValueError, match="camera's resolution"):
        silhouette_iou(body, scene.pose[None], cam, np.zeros((1, 10, 10), np.uint8))


def _sequence(scene, T=3):
    poses = np.repeat(scene.pose[None], T, axis=0)
    poses[:, 3] += np.arange(T) * 40.0                            # walking along x
    masks = [[model_silhouette(scene.body, c, p) for c in scene.cameras] for p in poses]
    return Sequence("synthetic", scene.cameras, scene.body, T, frames=lambda t: [m.copy() for m in masks[t]],
                    masks=lambda t: masks[t]), poses


def test_held_out_views_tracks_without_the_scored_camera(scene):
    seq, truth = _sequence(scene)
    seen = []

    def track(sub):
        seen.append([tuple(np.round(c.centre.ravel())) for c in sub.cameras])
        assert len(sub.cameras) == 3 and len(sub.images(0)) == 3 and len(sub.foreground_masks(0)) == 3
        return truth

    out = held_out_views(seq, track)
    assert sorted(out["views"]) == ["1", "2", "3", "4"] and len(seen) == 4
    for h, r in out["views"].items():
        held = tuple(np.round(scene.cameras[int(h) - 1].centre.ravel()))
        assert held not in seen[int(h) - 1]
        assert r["tracked_with"] == [v for v in (1, 2, 3, 4) if v != int(h)]
        assert r["per_frame"] == [1.0, 1.0, 1.0]
    wrong = held_out_views(seq, lambda sub: truth + np.r_[0, 0, 0, 300.0, np.zeros(27)], views=[0],
                           all_view_poses=truth)
    assert wrong["views"]["1"]["mean_iou"] < out["views"]["1"]["mean_iou"] - 0.3
    assert list(wrong["views"]) == ["1"] and wrong["views"]["1"]["in_sample_mean_iou"] == 1.0
    assert out["mean_iou"] == pytest.approx(np.mean([r["mean_iou"] for r in out["views"].values()]), abs=1e-4)


def test_held_out_views_refuses_what_it_cannot_score(scene):
    seq, truth = _sequence(scene)
    with pytest.raises(ValueError, match="expected"):
        held_out_views(seq, lambda sub: truth[:2])
    with pytest.raises(ValueError, match="foreground masks"):
        held_out_views(dataclasses.replace(seq, masks=None), lambda s: truth)
    with pytest.raises(ValueError, match="at least 3 cameras"):
        held_out_views(views_subset(seq, [0, 1]), lambda s: truth)
    with pytest.raises(ValueError, match="distinct camera indices"):
        views_subset(seq, [0, 0])


def test_views_share_the_learned_background_models():
    # The subset's extractor is the whole sequence's, cut to its cameras: the same maps, nothing learned again.
    from swarmtrack.synth.generate import make_sequence
    seq = make_sequence(frames=2, backgrounds=3, width=200, height=150)
    whole = seq.observation(1)
    sub = views_subset(seq, [2, 0])
    sub.backgrounds = None                   # so that learning them again would fail
    fx = sub.feature_extractor()
    assert fx.has_background(0) and fx.has_background(1)
    part = sub.observation(1)
    for i, c in enumerate([2, 0]):
        assert np.array_equal(part.silhouette_map(i), whole.silhouette_map(c))
        assert np.array_equal(part.edge_map(i), whole.edge_map(c))
    one_thread = seq.feature_extractor().views([3, 1], threads=1).extract([seq.images(1)[3], seq.images(1)[1]])
    assert np.array_equal(one_thread.edge_map(1), whole.edge_map(1))
    assert np.array_equal(one_thread.silhouette_map(0), whole.silhouette_map(3))
    with pytest.raises(ValueError, match="cameras: 4 out of range 0..3"):
        seq.feature_extractor().views([1, 4])
