"""Foreground without a clean plate: a temporal background model learned from the sequence's own frames.

Real recordings rarely come with frames of the empty scene. The subject moves, so at most pixels the
background is what the pixel shows most of the time: the per-pixel temporal median of a sample of frames.
Where the subject stays long (a torso that sways over the same spot), the median is the subject's colour,
so those pixels are re-estimated by the *mode*: the colour that the most frames agree on (within `mode_tol`
grey levels in every channel), the mean of the frames that agree. The empty scene is still, so its colour
keeps coming back exactly, while a moving body's shading changes from frame to frame.

A frame's foreground is then its colour difference from the background (the largest channel difference above
`threshold`), minus shadows (darker than the background by a common factor in every channel, the chroma
unchanged), cleaned by an opening and a closing and by dropping small components. The masks are 0 / 255.
Keeping a bystander out of the subject's silhouette is the visual hull's job (`swarmtrack.visual_hull`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ForegroundOptions:
    threshold: int = 30             # largest channel difference from the background that counts as foreground
    mode_tol: int = 4               # frames within this (every channel) of a colour agree with it
    unsure_fraction: float = 0.1    # re-estimate by the mode where more frames than this differ from the median
    shadow_low: float = 0.6         # a darker pixel is shadow when I / B lies in [shadow_low, shadow_high] ...
    shadow_high: float = 0.92
    shadow_chroma: float = 0.08     # ... and the channel ratios differ by less than this
    open_px: int = 3                # opening (speckle) and closing (gap) kernel sizes
    close_px: int = 7
    min_area_fraction: float = 2e-4  # components smaller than this share of the image are dropped

    def __post_init__(self):
        for name in ("threshold", "mode_tol", "open_px", "close_px"):
            if not getattr(self, name) >= 1:
                raise ValueError(f"foreground option {name} must be >= 1, got {getattr(self, name)}")
        if not 0 < self.shadow_low < self.shadow_high <= 1:
            raise ValueError("foreground options: need 0 < shadow_low < shadow_high <= 1")


def _mode_colours(samples, tol, candidates=12, chunk=8192):
    """samples (P, N, 3) uint8 -> (P, 3) float: the mean of the largest group of samples within tol (every
    channel) of one of `candidates` evenly spread samples."""
    n = samples.shape[1]
    pick = np.unique(np.linspace(0, n - 1, min(candidates, n)).round().astype(int))
    out = np.empty((len(samples), 3))
    for a in range(0, len(samples), chunk):
        x = samples[a:a + chunk].astype(np.int16)                                   # (p, N, 3)
        close = (np.abs(x[:, pick, None, :] - x[:, None, :, :]) <= tol).all(-1)     # (p, K, N)
        best = close.sum(-1).argmax(-1)                                             # the best-supported candidate
        members = close[np.arange(len(x)), best]                                    # (p, N)
        out[a:a + chunk] = (x * members[..., None]).sum(1) / members.sum(1, keepdims=True)
    return out


def learn_background(frames, options=ForegroundOptions()) -> np.ndarray:
    """(N, H, W, 3) uint8 frames of one static camera -> (H, W, 3) uint8 background estimate."""
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8 or len(frames) < 3:
        raise ValueError(f"learn_background: expected (N >= 3, H, W, 3) uint8 frames, got {frames.shape} "
                         f"{frames.dtype}")
    median = np.median(frames, axis=0).astype(np.int16)
    differs = (np.abs(frames.astype(np.int16) - median).max(-1) > options.threshold).mean(0)
    unsure = np.flatnonzero(differs > options.unsure_fraction)
    background = median.reshape(-1, 3).astype(float)
    if len(unsure):
        samples = frames.reshape(len(frames), -1, 3)[:, unsure].transpose(1, 0, 2)
        background[unsure] = _mode_colours(samples, options.mode_tol)
    return np.clip(np.rint(background), 0, 255).astype(np.uint8).reshape(frames.shape[1:])


def foreground_mask(image, background, options=ForegroundOptions()) -> np.ndarray:
    """uint8 (H, W) mask 0 / 255 of the pixels of image (H, W, 3) that are not background."""
    import cv2
    image, background = np.ascontiguousarray(image), np.ascontiguousarray(background)
    a, b, c = cv2.split(cv2.absdiff(image, background))
    fg = cv2.max(cv2.max(a, b), c) > options.threshold
    # Shadows, tested on the foreground pixels only (a few percent of the image).
    idx = np.flatnonzero(fg)
    ratio = (image.reshape(-1, 3)[idx] + 1.0) / (background.reshape(-1, 3)[idx] + 1.0)
    mean_ratio = ratio.mean(-1)
    shadow = ((mean_ratio >= options.shadow_low) & (mean_ratio <= options.shadow_high) &
              (np.abs(ratio - mean_ratio[:, None]).max(-1) < options.shadow_chroma))
    fg.reshape(-1)[idx[shadow]] = False
    mask = fg.astype(np.uint8) * 255
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((options.open_px,) * 2, np.uint8))
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE,
                            cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (options.close_px,) * 2))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    small = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] < options.min_area_fraction * mask.size)
    if len(small):
        mask[np.isin(labels, small)] = 0
    return mask
