"""Learned person masks: an optional foreground source for sequences without a clean background plate.

Two networks from MediaPipe (weights from `swarmtrack fetch-models`, see swarmtrack.models):
- "pose" (preferred): the BlazePose landmark network's own segmentation of the person in its region
  (swarmtrack.keypoints tracks the subject across views), so a bystander outside that region is never
  foreground. Comes free with the keypoint peer: `PersonMasks.from_keypoints(kp, cameras)`.
- "selfie": the selfie-segmentation network on the whole frame (letterboxed to 256 x 256); every person is
  foreground. `selfie_masks(frames, cameras, n_frames)`. Runs under OpenCV's dnn without ai-edge-litert.

Both keep the network's 256 x 256 probability per view and frame (uint8) with the affine map to the image,
and make full-size masks only when asked: `masks(t)` -> list over views of uint8 (0 / 255) masks of each
camera's size, the form of `Sequence.masks`.
"""
from __future__ import annotations

import time

import cv2
import numpy as np

from swarmtrack import models

SIZE = 256


class PersonMasks:
    """Per view and frame a SIZE x SIZE person probability (uint8, x 255) and its affine (2, 3) map to image
    pixels (NaN: no person found, an empty mask). Call with a frame index for the full-size masks."""

    def __init__(self, crops, affines, sizes, threshold=0.5, source="", seconds=0.0):
        self.crops = np.asarray(crops, dtype=np.uint8)
        self.affines = np.asarray(affines, dtype=float)
        if self.crops.ndim != 4 or self.crops.shape[2:] != (SIZE, SIZE) or \
                self.affines.shape != self.crops.shape[:2] + (2, 3):
            raise ValueError(f"PersonMasks: crops {self.crops.shape} and affines {self.affines.shape} must be "
                             f"(V, T, {SIZE}, {SIZE}) and (V, T, 2, 3)")
        if len(sizes) != len(self.crops):
            raise ValueError(f"PersonMasks: {len(sizes)} image sizes for {len(self.crops)} views")
        if not 0 < threshold < 1:
            raise ValueError(f"PersonMasks: threshold {threshold} must be between 0 and 1")
        self.sizes = [(int(w), int(h)) for w, h in sizes]
        self.threshold = float(threshold)
        self.source = source
        self.seconds = float(seconds)

    @classmethod
    def from_keypoints(cls, keypoints, cameras, threshold=0.5):
        """The landmark network's segmentation of the subject, from swarmtrack.keypoints.detect_keypoints."""
        if keypoints.crop_masks is None:
            raise ValueError("PersonMasks.from_keypoints: these keypoints carry no segmentation")
        return cls(keypoints.crop_masks, keypoints.affines, [(c.width, c.height) for c in cameras], threshold,
                   "pose", keypoints.seconds)

    def rescaled(self, sizes) -> "PersonMasks":
        """The same masks for images resized to sizes [(width, height)] per view (e.g. the tracker's
        working resolution), pixel centres kept aligned."""
        if len(sizes) != len(self.sizes):
            raise ValueError(f"PersonMasks.rescaled: {len(sizes)} sizes for {len(self.sizes)} views")
        affines = self.affines.copy()
        for v, ((w0, h0), (w1, h1)) in enumerate(zip(self.sizes, sizes)):
            S = np.array([[w1 / w0, 0, 0.5 * (w1 / w0 - 1)], [0, h1 / h0, 0.5 * (h1 / h0 - 1)], [0, 0, 1]])
            A = np.concatenate([affines[v], np.broadcast_to([0, 0, 1.0], affines[v].shape[:-2] + (1, 3))], -2)
            affines[v] = (S @ A)[..., :2, :]
        return PersonMasks(self.crops, affines, sizes, self.threshold, self.source, self.seconds)

    @property
    def n_frames(self) -> int:
        return self.crops.shape[1]

    def probability(self, v, t) -> np.ndarray:
        """View v's person probability at frame t, (H, W) float32 in 0..1, image size."""
        w, h = self.sizes[v]
        A = self.affines[v, t]
        if not np.isfinite(A).all():
            return np.zeros((h, w), np.float32)
        p = cv2.warpAffine(self.crops[v, t], A, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        return p.astype(np.float32) / 255.0

    def mask(self, v, t) -> np.ndarray:
        """View v's mask at frame t: uint8 (H, W), 255 for the person."""
        return np.where(self.probability(v, t) >= self.threshold, 255, 0).astype(np.uint8)

    def __call__(self, t) -> list:
        if not 0 <= t < self.n_frames:
            raise IndexError(f"person masks: frame {t} out of range 0..{self.n_frames - 1}")
        return [self.mask(v, t) for v in range(len(self.sizes))]


def _letterbox(image, size):
    """RGB image -> (size, size, 3) float32 in 0..1, padded evenly, and the affine map from it to the image."""
    h, w = image.shape[:2]
    s = size / max(h, w)
    nw, nh = round(w * s), round(h * s)
    px, py = (size - nw) // 2, (size - nh) // 2
    out = np.zeros((size, size, 3), np.float32)
    out[py:py + nh, px:px + nw] = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA) / 255.0
    A = np.array([[1 / s, 0, -px / s], [0, 1 / s, -py / s]])
    return out, A


class SelfieSegmenter:
    """MediaPipe's selfie segmentation on one RGB image: `probability(image)` -> ((256, 256) uint8, affine)."""

    def __init__(self, folder=None, threads=2, runtime=None):
        self.model = models.TfliteModel(models.model_path("selfie_segmentation", folder), threads, runtime)

    def probability(self, image):
        image = np.asarray(image)
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"image: expected uint8 (H, W) or (H, W, 3) RGB, got {image.dtype} {image.shape}")
        x, A = _letterbox(image, SIZE)
        out = next(iter(self.model.run(x[None]).values())).reshape(SIZE, SIZE)
        return np.round(np.clip(out, 0, 1) * 255).astype(np.uint8), A


def selfie_masks(frames, cameras, n_frames=None, threshold=0.5, folder=None, threads=2, runtime=None,
                 progress=None) -> PersonMasks:
    """Selfie-segmentation masks of every view and frame (frames as for keypoints.detect_keypoints)."""
    get, n_frames = models.frame_source(frames, n_frames, "selfie_masks")
    seg = SelfieSegmenter(folder, threads, runtime)
    V = len(cameras)
    crops = np.zeros((V, n_frames, SIZE, SIZE), np.uint8)
    affines = np.zeros((V, n_frames, 2, 3))
    start = time.perf_counter()
    for t in range(n_frames):
        images = get(t)
        if len(images) != V:
            raise ValueError(f"selfie_masks: frame {t} has {len(images)} images for {V} cameras")
        for v in range(V):
            crops[v, t], affines[v, t] = seg.probability(images[v])
        if progress:
            progress()
    return PersonMasks(crops, affines, [(c.width, c.height) for c in cameras], threshold, "selfie",
                       time.perf_counter() - start)

