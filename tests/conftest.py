"""Shared fixtures: the default body, random poses and random cameras (all made here, nothing loaded)."""
import os

# `make pytest` runs one pytest-xdist worker per core: each worker's C++ pool takes one thread by default,
# else two workers' pools of all cores oversubscribe them and the searches' team barriers spin. (Tests of
# thread counts pass them explicitly.)
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("SWARMTRACK_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import swarmtrack as st  # noqa: E402


@pytest.fixture(scope="session")
def body():
    return st.BodyModel.default()


def tracker_scene(body):
    """A small 3-view scene for the tracker cross-checks: the scene, its observation and feature maps, a
    prior, and a start pose 3 cm off the true one (so that a search has something to find)."""
    from swarmtrack.reference.scene import Scene
    scene = Scene(body, seed=4, n_cameras=3, width=240, height=180, n_background=4)
    fx = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras])
    for c, bg in enumerate(scene.backgrounds):
        fx.learn_background(c, bg)
    obs = fx.extract(scene.images)
    maps = [obs.edge_map(c) for c in range(3)], [obs.silhouette_map(c) for c in range(3)]
    prior = st.datasets.MotionPrior(np.maximum(body.motion_std * 2, 1e-3), body.motion_std)
    start = scene.pose.copy()
    start[3] += 30
    return dict(scene=scene, obs=obs, maps=maps, prior=prior, start=start)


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


from swarmtrack.reference.scene import look_at_camera  # noqa: E402,F401 - shared with the benchmarks
