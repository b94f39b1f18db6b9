"""swarmtrack's own sequence layout (format "swarmtrack-sequence", version 1).

Written by `write(seq, folder)` (e.g. by `swarmtrack synth`), read by `load(folder)`; `detect(folder)` is
true when `folder/sequence.json` names this format. Layout (cameras numbered from 1, frames from 0)::

    sequence.json                 manifest: {"format": "swarmtrack-sequence", "version": 1, "name",
                                  "n_frames", "n_cameras", "fps", "colour", "image_size": [W, H] per camera,
                                  "n_backgrounds", "has_ground_truth", "has_silhouettes", "frame_numbers",
                                  "metadata": {...generator settings...}}
    calibration/Camera1.cal ...   Bouguet camera files, 25 numbers (the 22 of HumanEva plus omc)
    images/cam1/000000.png ...    frames, 8-bit PNG (greyscale, or RGB when "colour" is true)
    backgrounds/cam1/000000.png   frames of the empty scene, for learning the background model
    silhouettes/cam1/000000.png   true foreground masks 0/255 (synthetic data only; optional)
    BodyShapeParameters.txt       the subject's shape (docs/data-formats.md#pose-and-shape-files)
    PoseParameters.txt            31 motion std, 31 minima, 31 maxima
    InitialPose.txt               31 numbers: the pose of frame 0
    ground_truth/poses.txt        one line of 31 numbers per frame (when the truth is a model pose)
    ground_truth/markers.txt      one line of 45 numbers per frame: the 15 markers x (x, y, z) in mm,
                                  HumanEva order (docs/data-formats.md#the-15-markers), nan where missing
    motion_prior.json             {"max_abs_diff": [31], "std": [31], "n_frames"} (MotionPrior.save)
    training_poses.txt            optional: the poses the motion prior was learned from

World units are mm, z up. Images load lazily, one frame at a time; `load(folder, true_masks=True)` gives
the silhouettes as `Sequence.masks`.
"""
from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from swarmtrack.body import BodyModel, read_poses, write_poses
from swarmtrack.camera import Camera
from swarmtrack.datasets.motion_prior import MotionPrior
from swarmtrack.datasets.sequence import GroundTruth, Sequence
from swarmtrack.errors import FormatError
from swarmtrack.textfiles import format_rows, write_atomically

FORMAT = "swarmtrack-sequence"
VERSION = 1
_PNG = [cv2.IMWRITE_PNG_COMPRESSION, 3]


def _image_path(folder, kind, c, t):
    return Path(folder) / kind / f"cam{c + 1}" / f"{t:06d}.png"


def _write_png(path, img):
    path.parent.mkdir(parents=True, exist_ok=True)
    arr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR) if img.ndim == 3 else img
    if not cv2.imwrite(str(path), arr, _PNG):
        raise OSError(f"{path}: could not write image")


def _read_png(path, colour):
    img = cv2.imread(str(path), cv2.IMREAD_COLOR if colour else cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise FormatError(path, "missing or unreadable image")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB) if colour else img


def _read_markers(path):
    """Marker file numbers; unlike the Brown files, nan (a missing marker) is allowed."""
    try:
        tokens = Path(path).read_text().split()
    except FileNotFoundError:
        raise FormatError(path, "file not found") from None
    try:
        values = np.array(tokens, dtype=float)
    except ValueError:
        raise FormatError(path, "not a file of numbers") from None
    if np.any(np.isinf(values)):
        raise FormatError(path, "infinite marker coordinate")
    return values


def write(seq: Sequence, folder, progress=None) -> Path:
    """Write seq into folder in this layout (every frame, background and silhouette). Returns the folder.

    progress: optional callable(done, total) called after each frame.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n_cams = len(seq.cameras)
    (folder / "calibration").mkdir(exist_ok=True)
    for c, cam in enumerate(seq.cameras):
        cam.to_cal(folder / "calibration" / f"Camera{c + 1}.cal", with_omc=True)
    seq.body.write_brown_files(folder)
    if seq.initial_pose is not None:
        write_poses(folder / "InitialPose.txt", seq.initial_pose)
    gt = seq.ground_truth
    if gt is not None:
        (folder / "ground_truth").mkdir(exist_ok=True)
        write_atomically(folder / "ground_truth" / "markers.txt", format_rows(gt.markers.reshape(len(gt.markers), 45)))
        if gt.poses is not None:
            write_poses(folder / "ground_truth" / "poses.txt", gt.poses)
    if seq.motion_prior is not None:
        seq.motion_prior.save(folder / "motion_prior.json")
    training = getattr(seq, "training_poses", None)
    if training is not None:
        write_poses(folder / "training_poses.txt", np.concatenate(list(training)))
    silhouettes = getattr(seq, "silhouettes", None) or seq.masks
    colour = None
    for t in range(seq.n_frames):
        imgs = seq.images(t)
        if colour is None:
            colour = imgs[0].ndim == 3
        for c, img in enumerate(imgs):
            _write_png(_image_path(folder, "images", c, t), img)
        if silhouettes is not None:
            for c, m in enumerate(silhouettes(t)):
                _write_png(_image_path(folder, "silhouettes", c, t), m)
        if progress is not None:
            progress(t + 1, seq.n_frames)
    n_bg = 0
    if seq.backgrounds is not None:
        for c in range(n_cams):
            stack = seq.background_images(c)
            n_bg = len(stack)
            for k, img in enumerate(stack):
                _write_png(_image_path(folder, "backgrounds", c, k), img)
    manifest = {
        "format": FORMAT, "version": VERSION, "name": seq.name, "n_frames": int(seq.n_frames),
        "n_cameras": n_cams, "fps": float(seq.fps), "colour": bool(colour),
        "image_size": [[int(cam.width), int(cam.height)] for cam in seq.cameras], "n_backgrounds": n_bg,
        "has_ground_truth": gt is not None, "has_ground_truth_poses": gt is not None and gt.poses is not None,
        "has_silhouettes": silhouettes is not None,
        "frame_numbers": [int(x) for x in seq.frame_numbers], "metadata": seq.metadata,
    }
    # The manifest goes last: a folder with a manifest is complete.
    write_atomically(folder / "sequence.json", json.dumps(manifest, indent=1) + "\n")
    return folder


def detect(path) -> bool:
    p = Path(path) / "sequence.json"
    if not p.is_file():
        return False
    try:
        return json.loads(p.read_text()).get("format") == FORMAT
    except (ValueError, OSError, AttributeError):
        return False


def load(path, true_masks=False) -> Sequence:
    """Open a sequence written by `write`; images are read when asked for."""
    folder = Path(path)
    mpath = folder / "sequence.json"
    try:
        m = json.loads(mpath.read_text())
    except FileNotFoundError:
        raise FormatError(mpath, "file not found") from None
    except ValueError as exc:
        raise FormatError(mpath, f"not JSON: {exc}") from None
    if m.get("format") != FORMAT:
        raise FormatError(mpath, f"format is {m.get('format')!r}, expected {FORMAT!r}")
    if int(m.get("version", 0)) > VERSION:
        raise FormatError(mpath, f"version {m.get('version')} is newer than this reader ({VERSION})")
    try:
        n_frames, n_cams, colour = int(m["n_frames"]), int(m["n_cameras"]), bool(m["colour"])
        sizes = m["image_size"]
        n_bg = int(m.get("n_backgrounds", 0))
    except (KeyError, TypeError, ValueError) as exc:
        raise FormatError(mpath, f"incomplete manifest: {exc}") from None
    cams = [Camera.from_cal(folder / "calibration" / f"Camera{c + 1}.cal", *sizes[c]) for c in range(n_cams)]
    body = BodyModel.from_brown_files(folder / "BodyShapeParameters.txt", folder / "PoseParameters.txt")
    gt = None
    if m.get("has_ground_truth"):
        mk = _read_markers(folder / "ground_truth" / "markers.txt")
        if mk.size != n_frames * 45:
            raise FormatError(folder / "ground_truth" / "markers.txt",
                              f"expected {n_frames} x 45 numbers, found {mk.size}")
        poses = read_poses(folder / "ground_truth" / "poses.txt") if m.get("has_ground_truth_poses") else None
        if poses is not None and len(poses) != n_frames:
            raise FormatError(folder / "ground_truth" / "poses.txt", f"expected {n_frames} poses, found {len(poses)}")
        gt = GroundTruth(markers=mk.reshape(n_frames, 15, 3), poses=poses)
    prior = MotionPrior.load(folder / "motion_prior.json") if (folder / "motion_prior.json").exists() else None
    initial = read_poses(folder / "InitialPose.txt")[0] if (folder / "InitialPose.txt").exists() else None

    def frames(t):
        return [_read_png(_image_path(folder, "images", c, t), colour) for c in range(n_cams)]

    def silhouettes(t):
        return [_read_png(_image_path(folder, "silhouettes", c, t), False) for c in range(n_cams)]

    def backgrounds(c):
        return np.stack([_read_png(_image_path(folder, "backgrounds", c, k), colour) for k in range(n_bg)])

    has_sil = bool(m.get("has_silhouettes"))
    seq = Sequence(name=m.get("name", folder.name), cameras=cams, body=body, n_frames=n_frames, frames=frames,
                   backgrounds=backgrounds if n_bg > 0 else None,
                   masks=silhouettes if (true_masks and has_sil) else None, ground_truth=gt,
                   motion_prior=prior, initial_pose=initial, fps=float(m.get("fps", 60.0)),
                   frame_numbers=np.asarray(m.get("frame_numbers", range(n_frames)), dtype=int),
                   metadata=dict(m.get("metadata", {})))
    if has_sil:
        seq.silhouettes = silhouettes
    if (folder / "training_poses.txt").exists():
        seq.training_poses = [read_poses(folder / "training_poses.txt")]
    return seq
