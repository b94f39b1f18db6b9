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
