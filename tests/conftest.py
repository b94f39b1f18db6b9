"""Shared fixtures: the default body, random poses and random cameras (all made here, nothing loaded)."""
import numpy as np
import pytest

import swarmtrack as st


@pytest.fixture(scope="session")
def body():
    return st.BodyModel.default()


def random_poses(body, n, rng, spread=1.0):
    """Poses scattered around the standing pose, clipped into the joint limits."""
    q = body.default_pose() + spread * rng.normal(size=(n, 31)) * np.maximum(body.motion_std, 1e-3) * 6
    q[:, 2] = rng.uniform(-np.pi, np.pi, n)
    q[:, 3:6] += rng.normal(size=(n, 3)) * [500, 500, 20]
    return np.clip(q, body.lower, body.upper)


def random_valid_poses(body, n, rng):
    out = []
    while sum(len(x) for x in out) < n:
        q = random_poses(body, 2 * n, rng)
        out.append(q[body.is_valid(q)])
    return np.ascontiguousarray(np.concatenate(out)[:n])


def look_at_camera(rng, width=644, height=488, distortion=True, skew=0.0):
    """A camera about 4 m from the origin, 1.5 m high, looking at the subject's centre."""
    angle = rng.uniform(0, 2 * np.pi)
    centre = np.array([4000 * np.cos(angle), 4000 * np.sin(angle), 1500 + rng.uniform(-300, 300)])
    target = np.array([0, 0, 1000.0]) + rng.normal(size=3) * 100
    z = target - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    f = rng.uniform(700, 900)
    dist = np.array([rng.uniform(-0.3, -0.1), rng.uniform(0, 0.15), rng.uniform(-2e-3, 2e-3),
                     rng.uniform(-2e-3, 2e-3), rng.uniform(-0.02, 0.02)]) if distortion else np.zeros(5)
    return st.Camera(fx=f, fy=f * rng.uniform(0.98, 1.02), cx=width / 2 + rng.uniform(-10, 10),
                     cy=height / 2 + rng.uniform(-10, 10), alpha=skew, dist=dist, R=R, T=-R @ centre,
                     width=width, height=height)
