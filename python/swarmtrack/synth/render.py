"""A NumPy/OpenCV rasteriser for the subject in the room, with shadow, shading and sensor nuisances.

Each part (a capsule between two ellipsoids, see subject.py) is drawn as the convex hull of its projected
outline points, so lens distortion, elliptical cross-sections and varying radii come for free. Parts are
drawn far to near (painter's algorithm on part centres); each part gets a flat shade from its orientation
to the light plus a smaller, brighter, light-ward highlight, so edges appear inside the body. The shadow is
the same hulls projected onto the floor along the light, blurred. Per-frame nuisances (illumination gain
flicker, Gaussian sensor noise) are keyed by (seed, frame, camera), so any frame renders the same on its
own, in any order.
"""
from __future__ import annotations

import cv2
import numpy as np

from swarmtrack.synth.scene import Nuisance, Room, background_image, camouflage
from swarmtrack.synth.subject import MATERIALS, Subject, part_points

_SHIFT = 4                    # sub-pixel bits for OpenCV drawing
_N_SPHERE = 20                # outline points per ellipsoid end
_AMBIENT, _DIFFUSE = 0.55, 0.3


def _grey(rgb):
    rgb = np.asarray(rgb, dtype=float)
    return rgb[..., 0] * 0.299 + rgb[..., 1] * 0.587 + rgb[..., 2] * 0.114


class Renderer:
    """Renders one subject in one room for a list of cameras.

    colour: RGB images (H, W, 3) when True, greyscale (H, W) otherwise. All images are uint8.
    """

    def __init__(self, cameras, subject: Subject, room: Room, nuisance: Nuisance, seed=0, colour=False):
        self.cameras = list(cameras)
        self.subject = subject
        self.room = room
        self.nuisance = nuisance
        self.seed = int(seed)
        self.colour = bool(colour)
        cols = camouflage(subject.colours, room, nuisance.camouflage, seed)
        rgb = np.array([cols[MATERIALS[m]] for m in subject.material])           # (P, 3)
        self.part_colour = rgb if self.colour else _grey(rgb)[:, None]
        self.backgrounds = []
        for cam in self.cameras:
            if not (cam.width and cam.height):
                raise ValueError("renderer: every camera needs an image size (Camera.with_size)")
            bg = background_image(cam, room, nuisance.vignetting)
            if not self.colour:
                bg = _grey(bg)[..., None]
            self.backgrounds.append(np.clip(np.rint(bg), 0, 255).astype(np.uint8))
        # Per-camera flicker: a few slow random sinusoids (lamps, auto-exposure hunting) plus a mains beat.
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 7401]))
        self._flicker_f = rng.uniform(0.05, 0.8, (len(self.cameras), 3))
        self._flicker_phase = rng.uniform(0, 2 * np.pi, (len(self.cameras), 4))
        self._beat_f = rng.uniform(2.0, 7.0, len(self.cameras))

    # ---- nuisances -------------------------------------------------------------------------
    def gain(self, t: float, c: int, fps=60.0) -> float:
        """Illumination gain of camera c at frame t (1 when flicker is 0)."""
        if self.nuisance.flicker == 0:
            return 1.0
        s = t / fps
        slow = np.sin(2 * np.pi * self._flicker_f[c] * s + self._flicker_phase[c, :3]).sum() / np.sqrt(1.5)
        beat = np.sin(2 * np.pi * self._beat_f[c] * s + self._flicker_phase[c, 3])
        return float(1.0 + self.nuisance.flicker * (0.8 * slow + 0.6 * beat))

    def _finish(self, img8, t_key, c, gain):
        """Optics blur, illumination gain and sensor noise -> uint8 image in the output layout."""
        n = self.nuisance
        if n.blur_sigma > 0:
            img8 = cv2.GaussianBlur(img8, (0, 0), n.blur_sigma)
            if img8.ndim == 2:
                img8 = img8[..., None]
        if n.sensor_sigma > 0 or gain != 1.0:
            rng = np.random.default_rng(np.random.SeedSequence([self.seed, 7501, *t_key, c]))
            out = img8.astype(np.float32) * np.float32(gain)
            if n.sensor_sigma > 0:
                out += rng.standard_normal(out.shape, dtype=np.float32) * np.float32(n.sensor_sigma)
            img8 = np.clip(np.rint(out), 0, 255).astype(np.uint8)
        return img8 if self.colour else img8[..., 0]

    def background_frame(self, c: int, k: int) -> np.ndarray:
        """The k-th background frame of camera c: the empty room with this frame's nuisances."""
        return self._finish(self.backgrounds[c].copy(), (1, k), c, self.gain(-(k + 1) * 17.0, c))

    # ---- the subject -----------------------------------------------------------------------
    def _geometry(self, limb_frames):
        """World outline points of the parts, their highlights and the floor shadow, for one pose."""
        s = self.subject
        full = part_points(s, limb_frames, _N_SPHERE)                               # (P, 2K, 3)
        # Light direction in each part's local frame, perpendicular to the part's axis.
        F = limb_frames[s.limb]
        l_local = np.einsum("pji,j->pi", F[:, :3, :3], self.room.light)
        axis = s.c1 - s.c0
        norm = np.linalg.norm(axis, axis=1, keepdims=True)
        has_axis = norm[:, 0] > 1e-6
        axis = np.where(has_axis[:, None], axis / np.maximum(norm, 1e-9), 0.0)
        l_perp = l_local - axis * np.sum(l_local * axis, axis=1, keepdims=True)
        l_perp /= np.maximum(np.linalg.norm(l_perp, axis=1, keepdims=True), 1e-9)
        r = 0.5 * (s.r0 + s.r1)
        high = part_points(s, limb_frames, _N_SPHERE, shrink=0.55, shift=0.32 * l_perp * r)
        # Lambert-like factor of a cylinder (a sphere's average for balls).
        along = np.abs(np.sum(l_local * axis, axis=1))
        lam = np.where(has_axis, np.sqrt(np.clip(1 - along ** 2, 0, 1)), 0.8)
        light = self.room.light
        shadow = full - light * (full[..., 2:3] / light[2])
        return full, high, shadow, lam

    def render(self, limb_frames, t: int, fps=60.0):
        """Images and true silhouettes (0/255) of one pose at frame t: two lists over cameras."""
        full, high, shadow, lam = self._geometry(np.asarray(limb_frames))
        P, K = full.shape[:2]
        allpts = np.concatenate([full, high, shadow], axis=0).reshape(-1, 3)
        shade_full = _AMBIENT + _DIFFUSE * lam
        shade_high = np.minimum(_AMBIENT + 0.2 + 1.4 * _DIFFUSE * lam, 1.35)
        images, masks = [], []
        for c, cam in enumerate(self.cameras):
            uv, front = cam.project(allpts)
            uv = uv.reshape(3, P, K, 2)
            front = front.reshape(3, P, K).all(axis=2)
            img = self.backgrounds[c].copy()
            H, W = img.shape[:2]
            self._draw_shadow(img, uv[2], front[2])
            mask = np.zeros((H, W), np.uint8)
            # Painter's order: far parts first (camera depth of the part's centre).
            centres = full.mean(axis=1)
            depth = centres @ np.asarray(cam.R)[2] + cam.T[2]
            fixed = np.rint(uv * (1 << _SHIFT)).clip(-2 ** 28, 2 ** 28).astype(np.int32)
            for p in np.argsort(-depth, kind="stable"):
                if not front[0, p]:
                    continue
                hull = cv2.convexHull(fixed[0, p])
                colour = tuple(float(v) for v in np.clip(self.part_colour[p] * shade_full[p], 0, 255))
                cv2.fillConvexPoly(img, hull, colour, cv2.LINE_AA, _SHIFT)
                cv2.fillConvexPoly(mask, hull, 255, cv2.LINE_8, _SHIFT)
                if self.subject.highlight[p] and front[1, p]:
                    colour = tuple(float(v) for v in np.clip(self.part_colour[p] * shade_high[p], 0, 255))
                    cv2.fillConvexPoly(img, cv2.convexHull(fixed[1, p]), colour, cv2.LINE_AA, _SHIFT)
            images.append(self._finish(img, (0, int(t)), c, self.gain(t, c, fps)))
            masks.append(mask)
        return images, masks

    def _draw_shadow(self, img, uv, front):
        """Darken the floor under the subject: shadow hulls, blurred, applied within their bounding box."""
        strength = self.nuisance.shadow
        if strength <= 0 or not front.any():
            return
        H, W = img.shape[:2]
        pts = uv[front]
        x0, y0 = np.floor(pts.reshape(-1, 2).min(axis=0)).astype(int) - 12
        x1, y1 = np.ceil(pts.reshape(-1, 2).max(axis=0)).astype(int) + 12
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, W), min(y1, H)
        if x1 <= x0 or y1 <= y0:
            return
        sm = np.zeros((y1 - y0, x1 - x0), np.uint8)
        off = np.array([x0, y0])
        for p in range(len(uv)):
            if front[p]:
                pts_p = np.rint((uv[p] - off) * (1 << _SHIFT)).clip(-2 ** 28, 2 ** 28).astype(np.int32)
                cv2.fillConvexPoly(sm, cv2.convexHull(pts_p), 255, cv2.LINE_8, _SHIFT)
        sm = cv2.GaussianBlur(sm, (0, 0), 3.0)
        roi = img[y0:y1, x0:x1].astype(np.float32)
        roi *= (1.0 - strength * sm.astype(np.float32) / 255.0)[..., None]
        img[y0:y1, x0:x1] = np.rint(roi).astype(np.uint8)
