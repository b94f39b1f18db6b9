"""A coarse voxel visual hull: where the subject is in 3D, and which foreground pixels are the subject's.

The cameras are static, so every voxel centre's pixel in every view is computed once. A voxel is occupied
in a frame when it is foreground in every view that sees it, up to `misses` views (masks have holes where
the subject's colour matches the background), and at least `min_views` views see it. The subject is the
largest 26-connected group of occupied voxels: a bystander seen by fewer views, or by views whose
foreground does not agree, leaves no such group. Its voxels give the subject's position and height, and,
projected and widened by a margin, the region of each view where the subject's silhouette may lie.
"""
from __future__ import annotations

import numpy as np


class VoxelGrid:
    """Voxel centres over a box (mm), with each centre's pixel in every camera (-1 where it is not seen)."""

    def __init__(self, cameras, lower, upper, voxel_mm):
        self.cameras = list(cameras)
        self.voxel_mm = float(voxel_mm)
        self.lower = np.asarray(lower, dtype=float)
        axes = [np.arange(lo + voxel_mm / 2, hi, voxel_mm) for lo, hi in zip(lower, upper)]
        self.shape = tuple(len(a) for a in axes)
        if min(self.shape) < 1:
            raise ValueError(f"voxel grid: empty box {lower} .. {upper}")
        g = np.meshgrid(*axes, indexing="ij")
        self.centres = np.stack([x.ravel() for x in g], axis=1)                     # (V, 3)
        self.pixel = np.empty((len(self.cameras), len(self.centres)), dtype=np.int64)
        self.uv = np.empty((len(self.cameras), len(self.centres), 2))
        for c, cam in enumerate(self.cameras):
            uv, front = cam.project(np.ascontiguousarray(self.centres))
            uv = np.asarray(uv)
            u, v = np.rint(uv[:, 0]).astype(np.int64), np.rint(uv[:, 1]).astype(np.int64)
            inside = np.asarray(front) & (u >= 0) & (v >= 0) & (u < cam.width) & (v < cam.height)
            self.pixel[c] = np.where(inside, v * cam.width + u, -1)
            self.uv[c] = uv
        self.seen_by = (self.pixel >= 0).sum(0)

    @classmethod
    def over_floor(cls, cameras, voxel_mm=50.0, min_views=3, height_mm=2400.0, extent_mm=6000.0, floor_mm=-100.0):
        """A grid over the part of the floor (z = 0) that at least min_views cameras see, up to height_mm."""
        step = voxel_mm
        xs = np.arange(-extent_mm, extent_mm + step, step)
        g = np.stack(np.meshgrid(xs, xs, indexing="ij"), -1).reshape(-1, 2)
        seen = np.zeros(len(g), dtype=int)
        for z in (0.0, height_mm / 2):
            pts = np.ascontiguousarray(np.c_[g, np.full(len(g), z)])
            count = np.zeros(len(g), dtype=int)
            for cam in cameras:
                uv, front = cam.project(pts)
                uv = np.asarray(uv)
                count += (np.asarray(front) & (uv[:, 0] >= 0) & (uv[:, 1] >= 0) & (uv[:, 0] < cam.width) &
                          (uv[:, 1] < cam.height))
            seen = np.maximum(seen, count)
        ok = g[seen >= min_views]
        if not len(ok):
            raise ValueError(f"visual hull: no part of the floor (z = 0) is seen by {min_views} cameras; "
                             "is the world's z axis up?")
        lo, hi = ok.min(0) - step, ok.max(0) + step
        return cls(cameras, [lo[0], lo[1], floor_mm], [hi[0], hi[1], height_mm], voxel_mm)

    def occupancy(self, masks, misses=1, min_views=3) -> np.ndarray:
        """(V,) bool: voxels foreground in all views that see them but at most `misses`, seen by >= min_views."""
        hits = np.zeros(len(self.centres), dtype=np.int16)
        for c, mask in enumerate(masks):
            flat = np.asarray(mask).reshape(-1) > 0
            p = self.pixel[c]
            hits += np.where(p >= 0, flat[np.maximum(p, 0)], False)
        return (self.seen_by >= min_views) & (hits >= self.seen_by - misses)

    def subject(self, occupied) -> np.ndarray:
        """(V,) bool: the largest 26-connected group of occupied voxels (all False when none)."""
        from scipy import ndimage
        labels, n = ndimage.label(occupied.reshape(self.shape), structure=np.ones((3, 3, 3)))
        if n == 0:
            return np.zeros(len(self.centres), dtype=bool)
        sizes = np.bincount(labels.ravel())[1:]
        return (labels == 1 + int(np.argmax(sizes))).ravel()

    def project(self, voxels, c, margin_px=0) -> np.ndarray:
        """uint8 (H, W) 0 / 255: the pixels of camera c within margin_px + half a voxel (at the voxels' median
        depth) of the centres of the given voxels ((V,) bool)."""
        import cv2
        cam = self.cameras[c]
        out = np.zeros(cam.height * cam.width, dtype=np.uint8)
        idx = np.flatnonzero(voxels)
        pixels = self.pixel[c, idx]
        pixels = pixels[pixels >= 0]
        if not len(pixels):
            return out.reshape(cam.height, cam.width)
        out[pixels] = 255
        depth = float(np.median(np.asarray(cam.p_in_cam(np.ascontiguousarray(self.centres[idx])))[:, 2]))
        r = max(1.0, 0.5 * self.voxel_mm * cam.fx / max(depth, 1.0) + margin_px)
        # Within r of a marked pixel: a distance transform, much faster than dilating with a large disc.
        far = cv2.distanceTransform(255 - out.reshape(cam.height, cam.width), cv2.DIST_L2, 5)
        return np.where(far <= r, 255, 0).astype(np.uint8)
