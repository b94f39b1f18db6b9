"""The subject's silhouettes in real video without a clean plate: temporal background, visual hull, 3D region.

Per view a background is learned from a sample of the sequence's own frames (`swarmtrack.foreground`). Per
frame, each view's foreground is intersected over the views in a coarse voxel hull (`swarmtrack.visual_hull`);
its largest connected part is the subject. Only foreground within a margin of that part's projection is kept,
so a bystander seen by fewer views, or not where the subject is, stays out of the subject's likelihood; holes
enclosed by the subject's silhouette (skin or clothes the colour of the background) are filled.

`refine(model_masks)` learns the backgrounds again from the pixels a tracked model leaves free, which removes
what the subject left in the first background by standing still; pixels never left free are inpainted.
"""
from __future__ import annotations

import threading
import time

import numpy as np

from swarmtrack.foreground import ForegroundOptions, foreground_mask, learn_background
from swarmtrack.visual_hull import VoxelGrid


def fill_holes(mask) -> np.ndarray:
    """uint8 0 / 255 mask with every background region that does not touch the border set to 255."""
    import cv2
    padded = np.pad((mask > 0).astype(np.uint8) * 255, 1)
    flood = padded.copy()
    cv2.floodFill(flood, np.zeros((flood.shape[0] + 2, flood.shape[1] + 2), np.uint8), (0, 0), 128)
    return np.where(flood[1:-1, 1:-1] == 128, 0, 255).astype(np.uint8)


class SubjectMasks:
    """masks(t) -> [uint8 0 / 255 per view]: the subject's silhouettes of frame t (see the module's notes)."""

    def __init__(self, cameras, frames, n_frames, options=ForegroundOptions(), background_frames=25,
                 voxel_mm=50.0, margin_mm=120.0, misses=1, min_views=3, cache_bytes=256 * 2**20):
        self.cameras = list(cameras)
        self.frames = frames
        self.n_frames = int(n_frames)
        self.options = options
        self.margin_mm = float(margin_mm)
        self.misses, self.min_views = int(misses), int(min_views)
        self.timings = {}
        t0 = time.perf_counter()
        k = max(3, min(int(background_frames), self.n_frames))
        self.sample = np.unique(np.linspace(0, self.n_frames - 1, k).round().astype(int))
        stacks = [[] for _ in self.cameras]
        for t in self.sample:
            for c, img in enumerate(self.frames(int(t))):
                stacks[c].append(img)
        self._stacks = [np.stack(s) for s in stacks]
        self.timings["read_background_sample_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.backgrounds = [learn_background(s, options) for s in self._stacks]
        self.timings["learn_background_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.grid = VoxelGrid.over_floor(self.cameras, voxel_mm=voxel_mm, min_views=min_views)
        depth = [np.median(np.asarray(cam.p_in_cam(np.ascontiguousarray(self.grid.centres)))[:, 2])
                 for cam in self.cameras]
        # Dilate each view's foreground by half a voxel before the hull test, so thin limbs are not lost.
        self._hull_dilation = [max(1, int(round(0.5 * voxel_mm * cam.fx / d))) for cam, d in zip(self.cameras, depth)]
        self.timings["voxel_grid_s"] = time.perf_counter() - t0
        self._hulls = {}
        self._masks = {}
        self._cache_bytes, self._used = int(cache_bytes), 0
        self._lock = threading.Lock()

    def raw_masks(self, t):
        """Foreground of every view of frame t against the learned backgrounds (bystander included)."""
        return [foreground_mask(img, bg, self.options) for img, bg in zip(self.frames(t), self.backgrounds)]

    def subject_voxels(self, t, raw=None) -> np.ndarray:
        """Indices of the subject's voxels in frame t (cached)."""
        import cv2
        with self._lock:
            hit = self._hulls.get(t)
        if hit is not None:
            return hit
        raw = self.raw_masks(t) if raw is None else raw
        dilated = [cv2.dilate(m, np.ones((2 * r + 1, 2 * r + 1), np.uint8)) for m, r in zip(raw, self._hull_dilation)]
        occupied = self.grid.occupancy(dilated, misses=self.misses, min_views=self.min_views)
        voxels = np.flatnonzero(self.grid.subject(occupied))
        with self._lock:
            self._hulls[t] = voxels
        return voxels

    def _region(self, voxels, c):
        """The pixels of view c within margin_mm (at the subject's depth) of the subject's voxels and of the
        columns under them down to the floor (the subject stands on it: feet and legs the hull missed, where
        they match the floor, are in the region all the same)."""
        cam = self.cameras[c]
        if not len(voxels):
            return np.zeros((cam.height, cam.width), dtype=np.uint8)
        depth = float(np.median(np.asarray(cam.p_in_cam(np.ascontiguousarray(self.grid.centres[voxels])))[:, 2]))
        nx, ny, nz = self.grid.shape
        ix, iy, iz = np.unravel_index(voxels, self.grid.shape)
        column = np.zeros((nx, ny), dtype=bool)
        column[ix, iy] = True
        flag = np.zeros(self.grid.shape, dtype=bool)
        flag[:, :, : iz.max() + 1] = column[:, :, None]
        return self.grid.project(flag.ravel(), c, margin_px=self.margin_mm * cam.fx / max(depth, 1.0))

    def masks(self, t):
        with self._lock:
            hit = self._masks.get(t)
        if hit is not None:
            return list(hit)
        raw = self.raw_masks(t)
        voxels = self.subject_voxels(t, raw)
        out = [fill_holes(np.where(self._region(voxels, c) > 0, m, 0)) for c, m in enumerate(raw)]
        nbytes = sum(m.nbytes for m in out)
        with self._lock:
            if t not in self._masks and self._used + nbytes <= self._cache_bytes:
                for m in out:
                    m.setflags(write=False)
                self._masks[t] = out
                self._used += nbytes
        return list(out)

    __call__ = masks

    def position(self, t) -> np.ndarray:
        """The centroid (mm) of the subject's voxels in frame t; NaN when no subject was found."""
        v = self.subject_voxels(t)
        return self.grid.centres[v].mean(0) if len(v) else np.full(3, np.nan)

    def top(self, t) -> float:
        """The height (mm) of the top of the subject's voxels in frame t; NaN when none."""
        v = self.subject_voxels(t)
        return float(self.grid.centres[v, 2].max() + 0.5 * self.grid.voxel_mm) if len(v) else float("nan")

    def refine(self, model_masks, min_free=2, inpaint_px=7) -> None:
        """Learn the backgrounds again, each pixel from the sampled frames where model_masks(t) (per view,
        nonzero = the tracked subject, widened) leaves it free. Pixels free in fewer than min_free of them
        (where the subject's feet stayed, say) were never seen empty: they are filled in from their
        surroundings (OpenCV's inpainting), which suits the floors and walls such places usually are."""
        import cv2
        t0 = time.perf_counter()
        occupied = [[np.asarray(m) > 0 for m in model_masks(int(t))] for t in self.sample]
        for c in range(len(self.cameras)):
            stack = self._stacks[c]
            free = ~np.stack([occ[c] for occ in occupied])                              # (k, H, W)
            count = free.sum(0)
            # The median of the free samples: sort with the occupied ones pushed past the end.
            values = np.where(free[..., None], stack, 1000).astype(np.int16)
            values.sort(axis=0)
            mid = np.maximum((count - 1) // 2, 0)[None, ..., None].repeat(3, -1)
            median = np.take_along_axis(values, mid, axis=0)[0]
            unseen = count < min_free
            background = np.where(unseen[..., None], 0, median).astype(np.uint8)
            if unseen.any():
                background = cv2.inpaint(background, unseen.astype(np.uint8), inpaint_px, cv2.INPAINT_TELEA)
            self.backgrounds[c] = background
            self.timings.setdefault("unseen_fraction", []).append(float(unseen.mean()))
        with self._lock:
            self._hulls.clear()
            self._masks.clear()
            self._used = 0
        self.timings["refine_background_s"] = time.perf_counter() - t0
