"""The Sequence: one multi-camera recording, from any source, behaving the same for tracking and evaluation.

A Sequence holds cameras, a body model, frame access (functions, so frames load lazily from disk or
come from memory), background frames, optional ready-made foreground masks, optional ground truth
and the motion prior. Every loader (synthetic, Brown/PARSEC, HumanEva, our own layout) returns this class.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from swarmtrack.body import BodyModel
from swarmtrack.datasets.motion_prior import MotionPrior


@dataclass
class GroundTruth:
    """Ground truth per frame: the 15 markers (mm, NaN where missing) and, when known, the poses."""
    markers: np.ndarray                       # (T, 15, 3)
    poses: Optional[np.ndarray] = None        # (T, 31) when the truth comes from our body model
    valid: Optional[np.ndarray] = None        # (T,) bool: every marker present; computed when None
    endpoints: Optional[np.ndarray] = None    # (T, 20, 3) HumanEva limb endpoints (official pair rule), if known

    def __post_init__(self):
        self.markers = np.asarray(self.markers, dtype=float)
        if self.markers.ndim != 3 or self.markers.shape[1:] != (15, 3):
            raise ValueError(f"ground truth markers: expected shape (T, 15, 3), got {self.markers.shape}")
        if self.poses is not None:
            self.poses = np.asarray(self.poses, dtype=float)
            if self.poses.shape != (len(self.markers), 31):
                raise ValueError(f"ground truth poses: expected shape ({len(self.markers)}, 31), "
                                 f"got {self.poses.shape}")
        if self.endpoints is not None:
            self.endpoints = np.asarray(self.endpoints, dtype=float)
            if self.endpoints.shape != (len(self.markers), 20, 3):
                raise ValueError(f"ground truth endpoints: expected shape ({len(self.markers)}, 20, 3), "
                                 f"got {self.endpoints.shape}")
        if self.valid is None:
            self.valid = np.all(np.isfinite(self.markers), axis=(1, 2))
        self.valid = np.asarray(self.valid, dtype=bool)


@dataclass
class Sequence:
    """A calibrated multi-camera sequence.

    frames(t) -> list over cameras of uint8 images (H, W) or (H, W, 3) in RGB order;
    backgrounds(c) -> (k, H, W[, 3]) uint8 frames of camera c without the subject;
    masks(t) -> list over cameras of uint8 foreground masks (0 / 255), or None when not shipped;
    read_into(t, images, masks) (optional, greyscale sources) -> None: frame t's images, and its masks when
    masks is not None, written into the given per-camera (H, W) uint8 arrays; the same values as frames(t)
    and masks(t) without allocating (`observation`, hence the tracking loop, uses it; a copy that replaces
    frames or masks must replace or drop it too, and frame_files likewise);
    frame_files(t) (optional, BMP sources) -> (image paths, mask paths or None, mask threshold): the files
    whose contents frames(t) and masks(t) are (a mask's grey values above the threshold are foreground), for
    the core's reader (`FeatureExtractor.extract_files`), which reads and extracts them on the thread pool;
    a frame with a file it does not take is read through read_into or frames, which say what is wrong;
    keypoints(t) (optional) -> list over cameras of (k, 4) arrays (joint index, u, v, confidence): 2D
    keypoints detected in frame t, which `observation` attaches for the likelihood's keypoint term.
    """
    name: str
    cameras: list
    body: BodyModel
    n_frames: int
    frames: Callable[[int], list]
    backgrounds: Optional[Callable[[int], np.ndarray]] = None
    masks: Optional[Callable[[int], list]] = None
    ground_truth: Optional[GroundTruth] = None
    motion_prior: Optional[MotionPrior] = None
    initial_pose: Optional[np.ndarray] = None
    fps: float = 60.0
    frame_numbers: Optional[np.ndarray] = None   # the source's own frame number of each index
    metadata: dict = field(default_factory=dict)
    read_into: Optional[Callable[[int, list, Optional[list]], None]] = None
    frame_files: Optional[Callable[[int], tuple]] = None
    feature_options: Optional[dict] = None       # FeatureOptions fields this source needs (default: the defaults)
    find_pose: Optional[Callable[[int], np.ndarray]] = None  # a start pose for frame t found in the frames
    keypoints: Optional[Callable[[int], list]] = None

    def __post_init__(self):
        if not self.cameras:
            raise ValueError(f"sequence {self.name!r}: no cameras")
        if self.n_frames < 0:
            raise ValueError(f"sequence {self.name!r}: negative frame count")
        if self.ground_truth is not None and len(self.ground_truth.markers) != self.n_frames:
            raise ValueError(f"sequence {self.name!r}: ground truth has {len(self.ground_truth.markers)} "
                             f"frames, sequence has {self.n_frames}")
        if self.frame_numbers is None:
            self.frame_numbers = np.arange(self.n_frames)
        self._extractors = None
        self._buffers = threading.local()   # read_into's target arrays, one set per reading thread

    def __len__(self) -> int:
        return self.n_frames

    def _check_index(self, t):
        if not 0 <= t < self.n_frames:
            raise IndexError(f"sequence {self.name!r}: frame {t} out of range 0..{self.n_frames - 1}")

    def images(self, t: int) -> list:
        """Images of frame t, one per camera."""
        self._check_index(t)
        return self.frames(t)

    def background_images(self, c: int) -> np.ndarray:
        """(k, H, W[, 3]) uint8 background frames of camera c."""
        if self.backgrounds is None:
            raise ValueError(f"sequence {self.name!r}: no background frames")
        if not 0 <= c < len(self.cameras):
            raise IndexError(f"sequence {self.name!r}: camera {c} out of range 0..{len(self.cameras) - 1}")
        return self.backgrounds(c)

    def foreground_masks(self, t: int):
        """Ready-made foreground masks of frame t (list over cameras), or None."""
        self._check_index(t)
        return None if self.masks is None else self.masks(t)

    def feature_extractor(self, options=None):
        """The feature extractor of this sequence, its background models learned once per options."""
        from swarmtrack._core import FeatureExtractor, FeatureOptions
        options = options or FeatureOptions(**(self.feature_options or {}))
        key = repr(options)
        if self._extractors is None:
            self._extractors = {}
        if key not in self._extractors:
            fx = FeatureExtractor([(c.width, c.height) for c in self.cameras], options)
            if self.masks is None:
                if self.backgrounds is None:
                    raise ValueError(f"sequence {self.name!r}: no background frames and no foreground masks, "
                                     "so silhouettes cannot be computed")
                for c in range(len(self.cameras)):
                    fx.learn_background(c, np.ascontiguousarray(self.background_images(c)))
            self._extractors[key] = fx
        return self._extractors[key]

    def observation(self, t: int, options=None, out=None):
        """The feature maps of frame t (a swarmtrack.Observation), all cameras; out: an Observation to
        overwrite (reusing its memory) instead of a new one."""
        if self.frame_files is not None:
            self._check_index(t)
            images, masks, threshold = self.frame_files(t)
            obs = self.feature_extractor(options).extract_files(images, masks, threshold, out=out)
            if obs is not None:
                return self.with_keypoints(t, obs)
            # else a file the core does not take: the general reader says what is wrong
        return self.general_observation(t, options, out)

    def with_keypoints(self, t: int, obs):
        """obs with frame t's keypoints attached, when the sequence has them."""
        if self.keypoints is not None:
            obs.set_keypoints(self.keypoints(t))
        return obs

    def general_observation(self, t: int, options=None, out=None):
        """`observation` without frame_files: through read_into, else frames and masks."""
        if self.read_into is not None:
            images, masks = self.frame_buffers()
            self._check_index(t)
            self.read_into(t, images, masks)
        else:
            images = [np.ascontiguousarray(im) for im in self.images(t)]
            masks = self.foreground_masks(t)
            if masks is not None:
                masks = [None if m is None else np.ascontiguousarray(m) for m in masks]
        return self.with_keypoints(t, self.feature_extractor(options).extract(images, masks, out=out))

    def frame_buffers(self):
        """(images, masks or None): per-camera (H, W) uint8 arrays for read_into, this thread's own (kept
        from call to call: fresh pages cost more than reading the frame)."""
        b = self._buffers
        if not hasattr(b, "images"):
            def arrays():
                return [np.empty((c.height, c.width), np.uint8) for c in self.cameras]
            b.images, b.masks = arrays(), arrays() if self.masks is not None else None
        return b.images, b.masks

    @property
    def image_size(self):
        """(width, height) of camera 0."""
        return self.cameras[0].width, self.cameras[0].height
