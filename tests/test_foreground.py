"""Foreground without a clean plate (temporal background, shadows, holes) and the visual hull that keeps the
subject's silhouette apart from a bystander's."""
import cv2
import numpy as np

from swarmtrack.foreground import ForegroundOptions, foreground_mask, learn_background
from swarmtrack.model_silhouette import model_silhouette
from swarmtrack.subject_masks import fill_holes
from swarmtrack.synth.rig import default_rig
from swarmtrack.visual_hull import VoxelGrid


def _scene(rng, n=20, h=60, w=80):
    """A still textured room with noise; a block of varying skin-like shading over the left half in 70% of the
    frames (a subject who mostly stays), elsewhere a block that moves across."""
    room = rng.integers(40, 220, size=(h, w, 3)).astype(np.uint8)
    room = cv2.GaussianBlur(room, (5, 5), 0)
    frames = np.repeat(room[None], n, 0).astype(np.int16) + rng.integers(-2, 3, size=(n, h, w, 3))
    for t in range(n):
        if t < 0.7 * n:                                     # stays: shading drifts from frame to frame
            frames[t, 10:50, 5:35] = np.array([200, 150, 120]) + rng.normal(0, 12, size=(40, 30, 3))
        x = 40 + (t * 2) % 30                               # moves: every pixel free most of the time
        frames[t, 20:40, x:x + 6] = 30
    return room, np.clip(frames, 0, 255).astype(np.uint8)


def test_background_by_the_mode_where_the_subject_stays():
    room, frames = _scene(np.random.default_rng(0))
    median = np.median(frames, axis=0)
    assert np.abs(median[10:50, 5:35] - room[10:50, 5:35]).mean() > 20          # the median keeps the subject
    bg = learn_background(frames)
    assert np.abs(bg.astype(int) - room).max(-1).mean() < 3
    assert np.abs(bg[10:50, 5:35].astype(int) - room[10:50, 5:35]).mean() < 4


def test_foreground_mask_drops_shadows_and_specks():
    rng = np.random.default_rng(1)
    room = cv2.GaussianBlur(rng.integers(80, 200, size=(60, 80, 3)).astype(np.uint8), (5, 5), 0)
    img = room.copy()
    img[10:40, 10:30] = (20, 200, 30)                                           # the subject
    img[45:58, 40:75] = (room[45:58, 40:75] * 0.7).astype(np.uint8)             # a shadow: darker, same chroma
    img[5, 70] = 0                                                              # a speck
    mask = foreground_mask(img, room, ForegroundOptions())
    assert mask[12:38, 12:28].all() and not mask[47:56, 42:73].any() and mask[5, 70] == 0


def test_fill_holes_fills_enclosed_background_only():
    m = np.zeros((40, 40), np.uint8)
    m[5:35, 5:35] = 255
    m[15:25, 15:25] = 0                      # enclosed: filled
    m[0:10, 30:40] = 0                       # touches the border: stays
    out = fill_holes(m)
    assert out[15:25, 15:25].all() and not out[0:5, 35:40].any()


def test_visual_hull_keeps_the_subject_and_drops_a_one_view_bystander(body):
    cams = default_rig(4, 160, 120)
    pose = body.default_pose()
    pose[3:5] = (300.0, -200.0)
    masks = [model_silhouette(body, c, pose) for c in cams]
    bystander = masks[0].copy()
    cv2.rectangle(masks[0], (2, 10), (25, 110), 255, -1)                        # seen by camera 1 only
    grid = VoxelGrid.over_floor(cams, voxel_mm=80.0)
    subject = grid.subject(grid.occupancy(masks, misses=1))
    centre = grid.centres[subject].mean(0)
    assert np.linalg.norm(centre[:2] - pose[3:5]) < 120, centre
    assert 1500 < grid.centres[subject, 2].max() + 40 < 1900
    region = grid.project(subject, 0, margin_px=3)
    assert not region[10:110, 2:25].any() and (region[bystander > 0] > 0).mean() > 0.9
