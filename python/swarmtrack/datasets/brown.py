"""The Brown "sequenceB" layout of the PARSEC bodytrack benchmark: read it as a Sequence, write any Sequence in it.

```
<dataset>/CAM1 .. CAMn/image0000.bmp ...   greyscale frames, 4-digit numbering from 0
<dataset>/FG1  .. FGn/image0000.bmp ...    foreground masks (0 / 255), used directly as silhouettes
<dataset>/CALIB/Camera1.cal .. Cameran.cal Bouguet cameras, 25 numbers (22 accepted)
<dataset>/BodyShapeParameters.txt          limb shape and lengths
<dataset>/PoseParameters.txt               31 std, 31 min, 31 max
<dataset>/InitialPose.txt                  31 numbers
```
Our extensions (ignored by bodytrack): `ground_truth_poses.txt` (31 numbers per frame) and
`ground_truth_markers.txt` (45 numbers per frame, `nan` where missing) when the exported sequence had
ground truth, so that a tracker's `poses.txt` written into the folder can be scored against it.
"""
from __future__ import annotations

import re
import threading
from pathlib import Path

import numpy as np

from swarmtrack.body import BodyModel, read_poses, write_poses
from swarmtrack.camera import Camera
from swarmtrack.datasets.bmp import GreyBmpReader, read_bmp, write_grey_bmp
from swarmtrack.datasets.motion_prior import MotionPrior
from swarmtrack.datasets.sequence import GroundTruth, Sequence
from swarmtrack.errors import FormatError
from swarmtrack.textfiles import write_atomically

FRAME_NAME = "image{:04d}.bmp"
_FRAME_RE = re.compile(r"^image(\d{4})\.bmp$", re.IGNORECASE)
GT_POSES = "ground_truth_poses.txt"
GT_MARKERS = "ground_truth_markers.txt"
MASK_THRESHOLD = 127   # a mask pixel above this is foreground


def _child(folder: Path, name: str):
    """The entry of folder called name, matched case-insensitively (copies differ in case); None if absent."""
    exact = folder / name
    if exact.exists():
        return exact
    if folder.is_dir():
        for p in folder.iterdir():
            if p.name.lower() == name.lower():
                return p
    return None


def _camera_folders(root: Path, prefix: str):
    """CAM1, CAM2, ... (or FG1, ...) present from 1 upwards without a gap."""
    out = []
    while (p := _child(root, f"{prefix}{len(out) + 1}")) is not None and p.is_dir():
        out.append(p)
    return out


def detect(path) -> bool:
    path = Path(path)
    return path.is_dir() and _child(path, "CALIB") is not None and bool(_camera_folders(path, "CAM"))


def _frame_files(folder: Path) -> list:
    """The frames image0000.bmp .. of one folder; a gap in the numbering is an error naming the missing file."""
    numbers = {}
    for p in folder.iterdir():
        m = _FRAME_RE.match(p.name)
        if m:
            numbers[int(m.group(1))] = p
    if not numbers:
        raise FormatError(folder / FRAME_NAME.format(0), "file not found (no frames in this camera folder)")
    for i in range(max(numbers) + 1):
        if i not in numbers:
            raise FormatError(folder / FRAME_NAME.format(i),
                              f"file not found (frame {i} is missing; {folder.name} has frames up to {max(numbers)})")
    return [numbers[i] for i in range(len(numbers))]


def read_results(path) -> np.ndarray:
    """A tracker's poses.txt (a file, or a folder holding one) -> (T, 31)."""
    path = Path(path)
    if path.is_dir():
        path = path / "poses.txt"
    return read_poses(path)


def _read_ground_truth(root: Path, n_frames: int):
    poses_file, markers_file = _child(root, GT_POSES), _child(root, GT_MARKERS)
    poses = read_poses(poses_file)[:n_frames] if poses_file is not None else None
    markers = None
    if markers_file is not None:
        try:
            markers = np.loadtxt(markers_file, ndmin=2)
        except ValueError as exc:
            raise FormatError(markers_file, f"not a table of numbers: {exc}") from None
        if markers.shape[1] != 45:
            raise FormatError(markers_file, f"expected 45 numbers per line (15 markers x 3), found {markers.shape[1]}")
        markers = markers[:n_frames].reshape(-1, 15, 3)
    if poses is None and markers is None:
        return None
    for name, arr in ((GT_POSES, poses), (GT_MARKERS, markers)):
        if arr is not None and len(arr) < n_frames:
            raise FormatError(root / name, f"has {len(arr)} frames, the sequence has {n_frames}")
    return poses, markers


def load(path, motion_prior: MotionPrior = None, training_poses=None, name=None) -> Sequence:
    """Open a Brown/PARSEC folder. The motion prior comes from training_poses (T, 31) when given, else from
    the per-frame std of PoseParameters.txt."""
    root = Path(path)
    cam_dirs = _camera_folders(root, "CAM")
    if not cam_dirs:
        raise FormatError(root / "CAM1", "file not found (a Brown/PARSEC folder needs CAM1, CAM2, ...)")
    calib = _child(root, "CALIB")
    if calib is None:
        raise FormatError(root / "CALIB", "file not found (the camera calibration folder)")
    frame_files = [_frame_files(d) for d in cam_dirs]
    fg_dirs = [_child(root, f"FG{i + 1}") for i in range(len(cam_dirs))]
    have_fg = any(d is not None for d in fg_dirs)
    if have_fg:
        missing = [f"FG{i + 1}" for i, d in enumerate(fg_dirs) if d is None]
        if missing:
            raise FormatError(root / missing[0], "file not found (foreground folders exist for some cameras only)")
        mask_files = [_frame_files(d) for d in fg_dirs]
    # Frames present in every camera (and every mask folder).
    n_frames = min(len(f) for f in frame_files + (mask_files if have_fg else []))

    cameras = []
    for i, files in enumerate(frame_files):
        cal = _child(calib, f"Camera{i + 1}.cal")
        if cal is None:
            raise FormatError(calib / f"Camera{i + 1}.cal",
                              f"file not found (camera {cam_dirs[i].name} has no calibration)")
        first = read_bmp(files[0])
        cameras.append(Camera.from_cal(cal, width=first.shape[1], height=first.shape[0]))

    shape = _child(root, "BodyShapeParameters.txt")
    if shape is None:
        raise FormatError(root / "BodyShapeParameters.txt", "file not found")
    body = BodyModel.from_brown_files(shape, _child(root, "PoseParameters.txt"))
    initial_file = _child(root, "InitialPose.txt")
    initial_pose = read_poses(initial_file)[0] if initial_file is not None else None

    if motion_prior is None:
        motion_prior = (MotionPrior.from_poses(training_poses) if training_poses is not None
                        else MotionPrior.from_std(body.motion_std))

    readers = threading.local()   # a GreyBmpReader per thread (its byte buffer is its own)

    def read(files, t, out, threshold=None):
        if not hasattr(readers, "bmp"):
            readers.bmp = GreyBmpReader()
        for c, cam in enumerate(cameras):
            readers.bmp.read(files[c][t], out[c], threshold, "the camera's first frame is")

    def frames(t):
        images = [np.empty((cam.height, cam.width), np.uint8) for cam in cameras]
        read(frame_files, t, images)
        return images

    def masks(t):
        # Masks are documented as 0 / 255; values above 127 count as foreground.
        out = [np.empty((cam.height, cam.width), np.uint8) for cam in cameras]
        read(mask_files, t, out, MASK_THRESHOLD)
        return out

    def read_into(t, images, masks_out):
        read(frame_files, t, images)
        if masks_out is not None and have_fg:
            read(mask_files, t, masks_out, MASK_THRESHOLD)

    image_paths = [[str(f) for f in files] for files in frame_files]
    mask_paths = [[str(f) for f in files] for files in mask_files] if have_fg else None

    def files(t):
        return ([p[t] for p in image_paths], [p[t] for p in mask_paths] if have_fg else None, MASK_THRESHOLD)

    gt = _read_ground_truth(root, n_frames)
    ground_truth = None
    if gt is not None:
        poses, markers = gt
        if markers is None:
            markers = body.markers(np.ascontiguousarray(poses))
        ground_truth = GroundTruth(markers=markers, poses=poses)

    return Sequence(name=name or root.name, cameras=cameras, body=body, n_frames=n_frames, frames=frames,
                    masks=masks if have_fg else None, ground_truth=ground_truth, motion_prior=motion_prior,
                    initial_pose=initial_pose, fps=60.0, read_into=read_into, frame_files=files,
                    metadata={"layout": "brown", "path": str(root), "camera_names": [d.name for d in cam_dirs]})


def to_grey(image) -> np.ndarray:
    """uint8 (H, W) or RGB (H, W, 3) -> (H, W) uint8, with OpenCV's weights (as the C++ feature code)."""
    import cv2
    image = np.asarray(image)
    if image.dtype != np.uint8:
        raise ValueError(f"images must be uint8, got {image.dtype}")
    if image.ndim == 2:
        return image
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2GRAY)
    raise ValueError(f"expected a (H, W) or (H, W, 3) image, got shape {image.shape}")


def _background_difference_masks(sequence, threshold):
    """Foreground = grey difference from the median background frame above threshold (for sequences that
    ship backgrounds but no masks; bodytrack needs an FG folder per camera)."""
    medians = [np.median(np.stack([to_grey(b) for b in sequence.background_images(c)]), axis=0)
               for c in range(len(sequence.cameras))]

    def masks(t):
        return [np.where(np.abs(to_grey(img).astype(float) - med) > threshold, 255, 0).astype(np.uint8)
                for img, med in zip(sequence.images(t), medians)]
    return masks


def export_brown(sequence: Sequence, folder, frames=None, mask_threshold=30) -> Path:
    """Write sequence in the Brown/PARSEC layout (bodytrack runs on the result). frames: indices to write
    (default all), renumbered from 0. Colour frames become greyscale. Masks come from the sequence, else from
    the difference to its background frames."""
    folder = Path(folder)
    indices = list(range(len(sequence))) if frames is None else [int(t) for t in frames]
    if not indices:
        raise ValueError("export_brown: no frames to write")
    if sequence.masks is not None:
        masks = sequence.foreground_masks
    elif sequence.backgrounds is not None:
        masks = _background_difference_masks(sequence, mask_threshold)
    else:
        raise ValueError(f"sequence {sequence.name!r} has neither foreground masks nor background frames; "
                         "the Brown layout needs a mask folder per camera")
    initial = sequence.initial_pose
    gt = sequence.ground_truth
    if initial is None and gt is not None and gt.poses is not None:
        initial = gt.poses[indices[0]]
    if initial is None:
        raise ValueError(f"sequence {sequence.name!r} has no initial pose; InitialPose.txt is required")

    for c, cam in enumerate(sequence.cameras):
        cam.to_cal(folder / "CALIB" / f"Camera{c + 1}.cal", with_omc=True)
    sequence.body.write_brown_files(folder)
    write_poses(folder / "InitialPose.txt", initial)
    for k, t in enumerate(indices):
        for c, (img, mask) in enumerate(zip(sequence.images(t), masks(t))):
            write_grey_bmp(folder / f"CAM{c + 1}" / FRAME_NAME.format(k), to_grey(img))
            write_grey_bmp(folder / f"FG{c + 1}" / FRAME_NAME.format(k),
                           np.where(np.asarray(mask) > 127, 255, 0).astype(np.uint8))
    if gt is not None:
        if gt.poses is not None:
            write_poses(folder / GT_POSES, gt.poses[indices])
        rows = gt.markers[indices].reshape(len(indices), 45)
        write_atomically(folder / GT_MARKERS, "".join(" ".join(repr(float(x)) for x in r) + "\n" for r in rows))
    return folder
