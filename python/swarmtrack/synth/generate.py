"""make_sequence: a synthetic multi-camera Sequence with exact ground truth, in memory, rendered lazily.

Motion is the procedural walk (`"walk-circle"`) or a motion file (DeepMimic `.txt`/`.json`, `.bvh`)
retargeted onto the Brown model. A separate training motion (a different walk for the gait; for a clip,
time-warped and mirrored variants of it placed elsewhere) gives the MotionPrior, so the prior never sees
the test frames. Frames render on demand and identically in any order (nuisances keyed by seed, frame and
camera). Synthetic sequences also carry `seq.silhouettes(t)`: the true foreground masks.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from swarmtrack.datasets.motion_prior import MotionPrior
from swarmtrack.datasets.sequence import GroundTruth, Sequence
from swarmtrack.synth.gait import walk_circle
from swarmtrack.synth.render import Renderer
from swarmtrack.synth.rig import default_rig
from swarmtrack.synth.scene import Nuisance, make_room, parse_noise
from swarmtrack.synth.subject import make_subject

BUILTIN_MOTIONS = ("walk-circle",)
GENERATOR_VERSION = 1


def prior_from_segments(segments, floor=1e-4) -> MotionPrior:
    """The motion prior of several training segments (T_i, 31): inter-frame differences within each one."""
    diffs = np.concatenate([np.diff(np.asarray(s, float), axis=0) for s in segments if len(s) > 1])
    if len(diffs) == 0:
        raise ValueError("training motion: need at least one segment of two or more frames")
    return MotionPrior(np.maximum(np.abs(diffs).max(axis=0), floor), np.maximum(diffs.std(axis=0), floor),
                       int(sum(len(s) for s in segments)))


def _motion(motion, frames, fps, seed, subject_variation):
    """(subject, test poses, training segments, description) for a motion name or file."""
    if motion == "walk-circle":
        subject = make_subject(seed, variation=subject_variation)
        poses = walk_circle(subject.body, frames, fps, seed=seed)
        # A different walk of the same person: other variation, start point and length.
        train = walk_circle(subject.body, max(600, frames), fps, seed=seed + 100003, start_angle=None)
        return subject, poses, [train], {"motion": "walk-circle"}
    from swarmtrack.synth.retarget import motion_from_file
    path = Path(motion)
    if not path.is_file():
        raise ValueError(f"motion {str(motion)!r}: not a built-in motion ({', '.join(BUILTIN_MOTIONS)}) "
                         f"and no such file")
    clip = motion_from_file(path)
    fit = clip.retarget()
    subject = make_subject(seed, body=fit.body, variation=subject_variation)
    poses = fit.resample(frames, fps, place=True, body=subject.body)
    train = fit.training_segments(fps, body=subject.body, test_frames=frames)
    return subject, poses, train, {"motion": path.name, "retarget_error_mm": float(fit.mean_error_mm),
                                   "clip_frames": int(len(clip.positions)), "clip_fps": float(clip.fps)}


RENDER_CACHE_BYTES = 128 << 20   # rendered frames kept per sequence


def make_sequence(frames=200, seed=0, motion="walk-circle", noise="medium", backgrounds=20, colour=False,
                  cameras=None, n_cameras=4, width=644, height=488, fps=60.0, name=None,
                  subject_variation=1.0, true_masks=False) -> Sequence:
    """A synthetic Sequence (rendered lazily, deterministic for seed).

    motion: "walk-circle" or a DeepMimic/BVH file; noise: 0 (clean) .. 1 (hard) .. 2 or a level name;
    backgrounds: empty-room frames per camera; cameras: a list of sized Cameras (default: the 4-camera
    rig, `n_cameras`, `width`, `height`); true_masks: ship the true silhouettes as `seq.masks`.
    """
    frames = int(frames)
    if frames < 1:
        raise ValueError(f"frames: expected a positive number, got {frames}")
    if int(backgrounds) < 0:
        raise ValueError(f"backgrounds: expected zero or more, got {backgrounds}")
    level = parse_noise(noise)
    if cameras is None and (int(width) < 32 or int(height) < 32):
        raise ValueError(f"width, height: expected at least 32 x 32 pixels, got {width} x {height}")
    if fps <= 0:
        raise ValueError(f"fps: expected a positive number, got {fps}")
    cams = default_rig(n_cameras, width, height) if cameras is None else list(cameras)
    subject, poses, train, info = _motion(motion, frames, float(fps), int(seed), subject_variation)
    body = subject.body
    nuisance = Nuisance.from_level(level)
    room = make_room(seed, contrast=nuisance.clutter_contrast)
    renderer = Renderer(cams, subject, room, nuisance, seed=seed, colour=colour)
    limb_frames = body.limb_frames(poses)

    # Every run over the sequence (a comparison's cells, a resumed track) renders it again unless it is kept;
    # short sequences are kept whole, long ones frame by frame as before.
    frame_bytes = sum(c.width * c.height * (4 if colour else 2) for c in cams)   # image and silhouette
    @functools.lru_cache(maxsize=max(2, RENDER_CACHE_BYTES // frame_bytes))
    def rendered(t):
        return renderer.render(limb_frames[t], t, fps)

    @functools.lru_cache(maxsize=len(cams))
    def background_stack(c):
        H, W = cams[c].height, cams[c].width
        shape = (int(backgrounds), H, W, 3) if colour else (int(backgrounds), H, W)
        out = np.empty(shape, np.uint8)
        for k in range(int(backgrounds)):
            out[k] = renderer.background_frame(c, k)
        return out

    def frame_images(t):
        return [im.copy() for im in rendered(int(t))[0]]

    def silhouettes(t):
        return [m.copy() for m in rendered(int(t))[1]]

    metadata = {"generator": "swarmtrack.synth", "generator_version": GENERATOR_VERSION, "seed": int(seed),
                "noise": level, "colour": bool(colour), "backgrounds": int(backgrounds),
                "subject_variation": float(subject_variation), **info}
    if name is None:
        stem = Path(str(motion)).stem if motion not in BUILTIN_MOTIONS else motion
        name = f"synth-{stem}-seed{seed}-noise{level:g}"
    seq = Sequence(name=name, cameras=[c.with_size(c.width, c.height) for c in cams], body=body,
                   n_frames=frames, frames=frame_images,
                   backgrounds=background_stack if int(backgrounds) > 0 else None,
                   masks=silhouettes if true_masks else None,
                   ground_truth=GroundTruth(markers=body.markers(poses), poses=poses),
                   motion_prior=prior_from_segments(train), initial_pose=poses[0].copy(), fps=float(fps),
                   metadata=metadata)
    seq.silhouettes = silhouettes
    seq.training_poses = train
    seq.renderer = renderer
    return seq


@functools.lru_cache(maxsize=4)
def default_sequence(frames=200, seed=0, noise="hard", colour=False, backgrounds=20, width=644,
                     height=488) -> Sequence:
    """The built-in default (used by `make demo`): the 4-camera walk in a circle, generated on the fly and
    kept in memory for the process; width x height: the images' size (the rig's cameras scaled to it)."""
    return make_sequence(frames=frames, seed=seed, motion="walk-circle", noise=noise, colour=colour,
                         backgrounds=backgrounds, width=width, height=height, name=f"synthetic-default-seed{seed}")
