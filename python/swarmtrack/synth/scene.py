"""The static scene: a cluttered room (textured wall, floor), lighting, and the nuisance levels.

The room is a cylinder of radius `radius` mm around the capture volume with a flat floor at z = 0. Its
wall and floor are procedural texture images (furniture-like blocks, shelves, posters, tiles, a rug) in
world units, so all cameras see one consistent room and the floor is where the feet are. Each camera's
background is made once by casting every pixel's ray (through the lens distortion) into the room.

`Nuisance.from_level(noise)` turns one knob into all the nuisance strengths: 0 is clean (low-contrast
room, no sensor noise, no flicker, clothing far from the background), 1 is hard (strong clutter, visible
noise and flicker, a dark shadow, clothing close to the background intensity in places); up to 2 for
harder than hard.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

NOISE_LEVELS = {"clean": 0.0, "easy": 0.3, "medium": 0.6, "hard": 1.0}


def parse_noise(level) -> float:
    """A noise level given as a number in [0, 2] or a name (clean, easy, medium, hard)."""
    if isinstance(level, str):
        key = level.strip().lower()
        if key in NOISE_LEVELS:
            return NOISE_LEVELS[key]
        try:
            level = float(key)
        except ValueError:
            raise ValueError(f"noise level {level!r}: expected a number in [0, 2] or one of "
                             f"{', '.join(NOISE_LEVELS)}") from None
    level = float(level)
    if not 0.0 <= level <= 2.0 or not np.isfinite(level):
        raise ValueError(f"noise level {level}: expected a number in [0, 2] (0 clean, 1 hard)")
    return level


@dataclass(frozen=True)
class Nuisance:
    """Nuisance strengths derived from the noise level."""
    level: float
    clutter_contrast: float   # scale of the room texture around its mean
    sensor_sigma: float       # per-pixel Gaussian noise, grey levels
    flicker: float            # relative std of the per-frame illumination gain
    shadow: float             # darkening of the floor under the subject (0..1)
    camouflage: float         # how far clothing is pulled towards the background intensity (0..1)
    vignetting: float         # relative darkening at the image corners
    blur_sigma: float         # optics blur, pixels

    @classmethod
    def from_level(cls, noise) -> "Nuisance":
        n = parse_noise(noise)
        m = min(n, 1.0)
        return cls(level=n, clutter_contrast=0.3 + 0.7 * m + 0.2 * (n - m), sensor_sigma=5.0 * n,
                   flicker=0.025 * n, shadow=0.15 + 0.35 * m, camouflage=0.8 * m + 0.15 * (n - m),
                   vignetting=0.25 * m, blur_sigma=0.5 + 0.3 * n)


@dataclass
class Room:
    wall: np.ndarray          # (Hw, Ww, 3) float32 RGB, columns over the angle 0..2pi, rows from the top
    floor: np.ndarray         # (Hf, Wf, 3) float32 RGB over [-radius, radius]^2, row 0 at y = +radius
    radius: float = 6500.0
    wall_height: float = 4500.0
    light: np.ndarray = None  # (3,) unit vector towards the (directional) light

    @property
    def wall_mm_per_px(self):
        return self.wall_height / self.wall.shape[0]

    def floor_mean(self):
        return self.floor.reshape(-1, 3).mean(axis=0)

    def wall_mean(self):
        return self.wall.reshape(-1, 3).mean(axis=0)


def make_room(seed=0, radius=6500.0, wall_height=4500.0, mm_per_px=10.0, contrast=1.0) -> Room:
    """A cluttered room, deterministic for seed. contrast scales the texture around its mean."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 7101]))
    ww = int(round(2 * np.pi * radius / mm_per_px))
    wh = int(round(wall_height / mm_per_px))
    base = rng.uniform(110, 170, 3)
    wall = np.empty((wh, ww, 3), np.float32)
    wall[:] = base
    # A skirting board and a dado rail: long horizontal edges.
    y_floor = wh - 1
    cv2.rectangle(wall, (0, y_floor - 12), (ww, y_floor), tuple(float(v) for v in base * 0.45), -1)
    cv2.rectangle(wall, (0, int(wh * 0.55)), (ww, int(wh * 0.55) + 4), tuple(float(v) for v in base * 1.3), -1)
    # Furniture-like blocks standing on the floor, shelves with items, posters, doors.
    for _ in range(60):
        w = int(rng.uniform(40, 260))
        h = int(rng.uniform(40, 230))
        x = int(rng.uniform(0, ww))
        y = y_floor - h if rng.random() < 0.5 else int(rng.uniform(20, wh * 0.75))
        col = rng.uniform(10, 250, 3)
        cv2.rectangle(wall, (x, y), (x + w, y + h), tuple(float(v) for v in col), -1)
        if rng.random() < 0.5:  # frame or shelf lines inside
            cv2.rectangle(wall, (x, y), (x + w, y + h), tuple(float(v) for v in 255 - col), 3)
        if rng.random() < 0.35:
            for k in range(1, int(rng.integers(2, 6))):
                yy = y + k * h // 5
                cv2.line(wall, (x, yy), (x + w, yy), tuple(float(v) for v in col * 0.3), 3)
    for _ in range(40):  # small items: strong short edges
        x, y = int(rng.uniform(0, ww)), int(rng.uniform(wh * 0.2, wh - 20))
        r = int(rng.uniform(4, 18))
        col = tuple(float(v) for v in rng.uniform(0, 255, 3))
        if rng.random() < 0.5:
            cv2.circle(wall, (x, y), r, col, -1)
        else:
            cv2.rectangle(wall, (x, y), (x + r, y + 2 * r), col, -1)
    # Vertical edges (door frames, pillars) so the background has edges in every orientation.
    for _ in range(12):
        x = int(rng.uniform(0, ww))
        cv2.rectangle(wall, (x, 0), (x + int(rng.uniform(6, 30)), wh),
                      tuple(float(v) for v in rng.uniform(20, 230, 3)), -1)
    # Let the texture wrap at the seam (angle 0 = 2 pi).
    wall[:, -8:] = wall[:, :8]

    fw = int(round(2 * radius / mm_per_px))
    fbase = rng.uniform(90, 150, 3)
    floor = np.empty((fw, fw, 3), np.float32)
    floor[:] = fbase
    tile = int(600 / mm_per_px)
    for k in range(0, fw, tile):  # tile grout lines
        cv2.line(floor, (k, 0), (k, fw), tuple(float(v) for v in fbase * 0.7), 2)
        cv2.line(floor, (0, k), (fw, k), tuple(float(v) for v in fbase * 0.7), 2)
    for _ in range(6):  # rugs and tape marks
        c = (int(rng.uniform(0, fw)), int(rng.uniform(0, fw)))
        ax = (int(rng.uniform(40, 180)), int(rng.uniform(30, 120)))
        cv2.ellipse(floor, c, ax, float(rng.uniform(0, 180)), 0, 360,
                    tuple(float(v) for v in rng.uniform(20, 230, 3)), -1)
    for _ in range(10):
        p = rng.uniform(0, fw, 4).astype(int)
        cv2.line(floor, (p[0], p[1]), (p[2], p[3]), tuple(float(v) for v in rng.uniform(0, 255, 3)), 4)
    # Fine texture (carpet/plaster grain), blurred so it is texture rather than pixel noise.
    wall += cv2.GaussianBlur(rng.normal(0, 10, wall.shape[:2]).astype(np.float32), (0, 0), 1.5)[..., None]
    floor += cv2.GaussianBlur(rng.normal(0, 10, floor.shape[:2]).astype(np.float32), (0, 0), 1.5)[..., None]
    for tex in (wall, floor):
        mean = tex.reshape(-1, 3).mean(axis=0)
        tex[:] = np.clip(mean + contrast * (tex - mean), 0, 255)
    light = np.array([0.35, 0.25, 1.0])
    return Room(wall, floor, radius, wall_height, light / np.linalg.norm(light))


def pixel_rays(camera):
    """Unit world directions (H, W, 3) of every pixel's ray, through the lens distortion, and the centre."""
    W, H = camera.width, camera.height
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    pts = np.stack([u.ravel(), v.ravel()], axis=1)[:, None, :]
    und = cv2.undistortPoints(pts, np.asarray(camera.K), np.asarray(camera.dist, float), None, None, None,
                              (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 1e-9))[:, 0, :]
    d_cam = np.concatenate([und, np.ones((len(und), 1))], axis=1)
    d = d_cam @ np.asarray(camera.R)          # R^T d for row vectors
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d.reshape(H, W, 3), np.asarray(camera.centre, float)


def background_image(camera, room: Room, vignetting=0.0) -> np.ndarray:
    """The room seen by camera: (H, W, 3) float32 RGB (no noise; lighting is static)."""
    d, C = pixel_rays(camera)
    H, W = d.shape[:2]
    R = room.radius
    # Floor hit z = 0 (rays going down).
    with np.errstate(divide="ignore", invalid="ignore"):
        s_floor = np.where(d[..., 2] < -1e-9, -C[2] / d[..., 2], np.inf)
    # Wall hit: |C_xy + s d_xy| = R, the positive root (the camera is inside the room).
    a = d[..., 0] ** 2 + d[..., 1] ** 2
    b = 2 * (C[0] * d[..., 0] + C[1] * d[..., 1])
    c = C[0] ** 2 + C[1] ** 2 - R * R
    s_wall = (-b + np.sqrt(np.maximum(b * b - 4 * a * c, 0))) / np.maximum(2 * a, 1e-12)
    floor_hit = s_floor < s_wall
    P_f = C + d * np.where(floor_hit, s_floor, 0)[..., None]
    P_w = C + d * s_wall[..., None]
    fmm = (2 * R) / room.floor.shape[0]
    fx = ((P_f[..., 0] + R) / fmm).astype(np.float32)
    fy = ((R - P_f[..., 1]) / fmm).astype(np.float32)
    ang = np.mod(np.arctan2(P_w[..., 1], P_w[..., 0]), 2 * np.pi)
    wx = (ang / (2 * np.pi) * room.wall.shape[1]).astype(np.float32)
    wy = ((room.wall_height - P_w[..., 2]) / room.wall_mm_per_px).astype(np.float32)
    # Above the wall: a plain ceiling colour (border value of the remap).
    ceiling = tuple(float(v) for v in room.wall_mean() * 1.15)
    wall_img = cv2.remap(room.wall, wx, wy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=ceiling)
    floor_img = cv2.remap(room.floor, fx, fy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    img = np.where(floor_hit[..., None], floor_img, wall_img)
    # Floor lit from above, walls a little darker further down (a cheap ambient-occlusion look).
    img = img * np.where(floor_hit, 1.0, 0.85 + 0.15 * np.clip(P_w[..., 2] / 1500.0, 0, 1))[..., None]
    if vignetting > 0:
        yy, xx = np.mgrid[0:H, 0:W]
        r2 = ((xx - W / 2) ** 2 + (yy - H / 2) ** 2) / ((W / 2) ** 2 + (H / 2) ** 2)
        img = img * (1 - vignetting * r2)[..., None]
    return np.clip(img, 0, 255).astype(np.float32)


def camouflage(colours: dict, room: Room, amount: float, seed=0) -> dict:
    """Pull the trousers towards the floor's mean colour and the shirt towards the wall's, by `amount`.

    The silhouette then gets holes where the background matches, as real clothing does.
    """
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 7201]))
    out = dict(colours)
    targets = {"trousers": (room.floor_mean(), 1.0), "shirt": (room.wall_mean(), 0.8)}
    for name, (target, weight) in targets.items():
        t = np.asarray(target) + rng.uniform(-8, 8, 3)
        w = np.clip(amount * weight, 0, 1)
        out[name] = np.clip((1 - w) * np.asarray(colours[name]) + w * t, 0, 255)
    return out
