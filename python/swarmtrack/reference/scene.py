"""A small clean synthetic multi-camera frame for likelihood tests and benchmarks: the body's cones painted over a
textured background, plus background frames. Independent of the C++ sampling code."""
import cv2
import numpy as np

from swarmtrack.reference import body as ref_body
from swarmtrack.reference.likelihood import CameraModel, limb_views


def look_at_camera(rng, width=644, height=488, distortion=True, skew=0.0):
    """A camera about 4 m from the origin, 1.5 m high, looking at the subject's centre."""
    from swarmtrack.camera import Camera
    angle = rng.uniform(0, 2 * np.pi)
    centre = np.array([4000 * np.cos(angle), 4000 * np.sin(angle), 1500 + rng.uniform(-300, 300)])
    target = np.array([0, 0, 1000.0]) + rng.normal(size=3) * 100
    z = target - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    f = rng.uniform(700, 900) * width / 644
    dist = np.array([rng.uniform(-0.3, -0.1), rng.uniform(0, 0.15), rng.uniform(-2e-3, 2e-3),
                     rng.uniform(-2e-3, 2e-3), rng.uniform(-0.02, 0.02)]) if distortion else np.zeros(5)
    return Camera(fx=f, fy=f * rng.uniform(0.98, 1.02), cx=width / 2 + rng.uniform(-10, 10),
                  cy=height / 2 + rng.uniform(-10, 10), alpha=skew, dist=dist, R=R, T=-R @ centre,
                  width=width, height=height)


def textured_background(rng, width, height, colour=False):
    """Smooth random texture with a few sharp-edged boxes (clutter)."""
    small = rng.uniform(60, 190, size=(height // 16 + 1, width // 16 + 1, 3 if colour else 1))
    bg = cv2.resize(small, (width, height), interpolation=cv2.INTER_CUBIC)
    bg = bg.reshape(height, width, -1)
    for _ in range(6):
        x, y = rng.integers(0, width - 40), rng.integers(0, height - 40)
        bg[y:y + rng.integers(10, 40), x:x + rng.integers(10, 40)] = rng.uniform(30, 220, size=bg.shape[2])
    bg = np.clip(bg, 0, 255).astype(np.uint8)
    return bg if colour else bg[..., 0]


def paint_body(image, body, pose, camera, value):
    """Fill each limb's projected outline (contour quad) with a flat value."""
    frames = ref_body.limb_frames(pose[None], body.lengths)
    (a0, a1, b0, b1), _, ok = limb_views(frames, np.asarray(body.limbs), ref_body.limb_lengths(body.lengths),
                                         CameraModel(camera))
    for limb in range(10):
        if ok[0, limb]:
            quad = np.stack([a0[0, limb], b0[0, limb], b1[0, limb], a1[0, limb]])
            cv2.fillConvexPoly(image, np.round(quad * 16).astype(np.int32), value, shift=4,
                               lineType=cv2.LINE_AA)
    return image


class Scene:
    """cameras, images (one frame), backgrounds per camera, the true pose."""

    def __init__(self, body, seed=0, n_cameras=4, width=320, height=240, colour=False, noise=2.0,
                 n_background=8):
        rng = np.random.default_rng(seed)
        self.body = body
        self.pose = body.default_pose()
        self.pose[2] = rng.uniform(-np.pi, np.pi)
        self.pose[[16, 22]] = 0.35  # arms away from the torso
        self.cameras = [look_at_camera(rng, width=width, height=height) for _ in range(n_cameras)]
        self.images, self.backgrounds = [], []
        for cam in self.cameras:
            bg = textured_background(rng, width, height, colour)
            frames = [np.clip(bg + rng.normal(0, noise, bg.shape), 0, 255).astype(np.uint8)
                      for _ in range(n_background)]
            self.backgrounds.append(np.stack(frames))
            img = paint_body(bg.copy(), body, self.pose, cam, (230, 40, 90) if colour else 235)
            self.images.append(np.clip(img + rng.normal(0, noise, img.shape), 0, 255).astype(np.uint8))
