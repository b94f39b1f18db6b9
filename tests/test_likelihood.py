"""The likelihood: the C++ core against the NumPy reference for every option, its shape on a clean
frame, determinism over threads, and bad input."""
import os
import subprocess
import sys

import numpy as np
import pytest

import swarmtrack as st
from swarmtrack.reference import body as ref_body
from swarmtrack.reference.likelihood import CameraModel, limb_views, log_likelihood
from swarmtrack.reference.scene import Scene


@pytest.fixture(scope="module")
def scene(body):
    return Scene(body, seed=2, n_cameras=4, width=320, height=240)


@pytest.fixture(scope="module")
def observation(scene):
    fx = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras])
    for c, bg in enumerate(scene.backgrounds):
        fx.learn_background(c, bg)
    return fx.extract(scene.images)


def _maps(obs, n):
    return [obs.edge_map(c) for c in range(n)], [obs.silhouette_map(c) for c in range(n)]


def _perturbed(body, pose, rng, n, scale):
    q = pose + rng.normal(size=(n, 31)) * body.motion_std * scale
    return np.clip(q, body.lower, body.upper)


@pytest.mark.parametrize("options", [
    dict(),
    dict(edge_step_px=2.0, silhouette_grid_px=4.0),
    dict(use_edges=False),
    dict(use_silhouettes=False),
    dict(self_occlusion=True),
    dict(edge_cost_exponent=1.0, silhouette_cost_exponent=0.5),
    dict(edge_cost_exponent=3.0, self_occlusion=True),
    dict(foreground_weight=0.7),
    dict(foreground_weight=1.5, foreground_grid_px=5.0, foreground_points=40, self_occlusion=True),
], ids=["default", "dense", "silhouette-only", "edges-only", "self-occlusion", "costs", "costs-self-occlusion",
        "foreground", "foreground-dense-self-occlusion"])
def test_matches_reference(scene, observation, body, options):
    lik = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(**options))
    lik.set_observation(observation)
    rng = np.random.default_rng(0)
    poses = np.concatenate([_perturbed(body, scene.pose, rng, 150, 3.0), _perturbed(body, scene.pose, rng, 50, 30.0)])
    cpp = lik.evaluate(poses)
    ref, terms = log_likelihood(poses, body, scene.cameras, *_maps(observation, 4), return_terms=True, **options)
    # Same samples and sums; only the forward kinematics differ in rounding (1e-13 mm), which could move a
    # sample across a pixel boundary: allow a rare tiny difference.
    np.testing.assert_allclose(cpp, ref, rtol=0, atol=1e-9)
    for i in (0, 17, 160):
        np.testing.assert_allclose(lik.terms(poses[i]), terms[i], atol=1e-9)


def test_each_term_has_its_own_sample_cost(scene, observation, body):
    # A cost exponent changes its own term only; the square is the paper's (1 - p)^2 exactly.
    pose = scene.pose
    default = st.Likelihood(body, scene.cameras)
    edges_linear = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(edge_cost_exponent=1.0))
    for lik in (default, edges_linear):
        lik.set_observation(observation)
    a, b = default.terms(pose), edges_linear.terms(pose)
    np.testing.assert_array_equal(a[:, 1:], b[:, 1:])       # silhouettes and both counts unchanged
    assert np.all(b[:, 0] > a[:, 0])                         # 1 - p > (1 - p)^2 where 0 < p < 1


def test_single_precision_outlines_stay_near_double_precision(body):
    # The core computes limb outlines in float32 (the reference mirrors it); the same operations in
    # float64 put the contour points inside the image about 1e-4 pixel away at most (9.1e-5 here; the
    # bound leaves room for other NumPy builds' last bits).
    scene = Scene(body, seed=3, n_cameras=4, width=644, height=488)
    poses = _perturbed(body, scene.pose, np.random.default_rng(1), 500, 3.0)
    frames = ref_body.limb_frames(poses, body.lengths)
    limbs, cone = np.asarray(body.limbs), ref_body.limb_lengths(body.lengths)
    worst = 0.0
    for camera in scene.cameras:
        cam = CameraModel(camera)
        single, _, ok32 = limb_views(frames, limbs, cone, cam, np.float32)
        double, _, ok64 = limb_views(frames, limbs, cone, cam, np.float64)
        assert np.array_equal(ok32, ok64)
        for p32, p64 in zip(single, double):
            inside = ok64 & (p64[..., 0] > 0) & (p64[..., 0] < 644) & (p64[..., 1] > 0) & (p64[..., 1] < 488)
            worst = max(worst, np.abs(p32.astype(float) - p64)[inside].max())
    assert 0 < worst < 2e-4, worst


def test_sample_points_are_where_the_limbs_are(scene, observation, body):
    lik = st.Likelihood(body, scene.cameras)
    lik.set_observation(observation)
    pts = lik.sample_points(scene.pose)
    terms = lik.terms(scene.pose)
    for c in range(4):
        n_edge = sum(len(p) for p, _ in pts["edge"][c])
        n_sil = sum(len(p) for p, _ in pts["silhouette"][c])
        assert (n_edge, n_sil) == (terms[c, 2], terms[c, 3])
        sil = observation.silhouette_map(c)
        uv = np.concatenate([p for p, _ in pts["silhouette"][c]])
        u, v = np.round(uv).astype(int).T
        inside = (u >= 0) & (v >= 0) & (u < 320) & (v < 240)
        assert sil[v[inside], u[inside]].mean() > 0.95 * 255  # the true pose's grid lies on the silhouette


def test_true_pose_beats_perturbed_poses(scene, observation, body):
    lik = st.Likelihood(body, scene.cameras)
    lik.set_observation(observation)
    rng = np.random.default_rng(1)
    truth = lik.evaluate(scene.pose[None])[0]
    for scale in (3.0, 10.0):
        others = lik.evaluate(_perturbed(body, scene.pose, rng, 300, scale))
        assert truth > np.percentile(others, 99), scale
    # Moving the whole body by 10 cm costs edge fit in every view, and silhouette fit overall (a view
    # looking along the motion may keep its silhouette term).
    moved = scene.pose.copy()
    moved[4] += 100
    t_true, t_moved = lik.terms(scene.pose), lik.terms(moved)
    assert np.all(t_moved[:, 0] > t_true[:, 0])
    assert t_moved[:, 1].sum() > t_true[:, 1].sum() + 0.5
    assert -1e-12 <= -truth <= 8  # 4 cameras x (w_e + w_s), each in [0, 1]


def test_foreground_term_charges_foreground_the_model_leaves_uncovered(scene, observation, body):
    plain = st.Likelihood(body, scene.cameras)
    two_sided = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(foreground_weight=1.0, foreground_grid_px=4.0))
    for lik in (plain, two_sided):
        lik.set_observation(observation)
    truth = two_sided.terms(scene.pose)
    assert np.all(plain.terms(scene.pose)[:, 4] == 0)      # off by default
    np.testing.assert_array_equal(truth[:, :4], plain.terms(scene.pose)[:, :4])
    assert np.all(truth[:, 4] < 0.35)                       # the true pose covers most of the foreground
    # A body shrunk to a quarter of its size stays inside the silhouettes, which the paper's term does not
    # charge for; the foreground term does, in every view.
    small = st.BodyModel(body.limbs * np.array([0.25, 0.25, 1, 1]), body.lengths * 0.25, body.motion_std,
                         body.lower, body.upper)
    shrunk = st.Likelihood(small, scene.cameras, st.LikelihoodOptions(foreground_weight=1.0, foreground_grid_px=4.0))
    shrunk.set_observation(observation)
    t_small = shrunk.terms(scene.pose)
    assert np.all(t_small[:, 1] <= truth[:, 1] + 0.05)
    assert np.all(t_small[:, 4] > truth[:, 4] + 0.3)


def _with_keypoints(scene, observation, body, pose, shift_px, rng):
    """A copy of observation with keypoints near pose's projected joints: a different subset of joints and
    confidences per camera, camera 3 without any."""
    obs = st.Observation(*_maps(observation, 4))
    joints = np.asarray(body.joint_centres(pose[None]))[0]
    keypoints = []
    for c, cam in enumerate(scene.cameras):
        uv, _ = cam.project(joints)
        picked = np.flatnonzero(rng.random(len(joints)) < 0.7) if c < 3 else np.zeros(0, int)
        noise = rng.normal(size=(len(picked), 2)) * shift_px
        keypoints.append(np.column_stack([picked, uv[picked] + noise, rng.uniform(0.3, 1.0, len(picked))]))
    obs.set_keypoints(keypoints)
    return obs, keypoints


def test_keypoint_term_matches_reference(scene, observation, body):
    rng = np.random.default_rng(4)
    obs, keypoints = _with_keypoints(scene, observation, body, scene.pose, 6.0, rng)
    options = dict(keypoint_weight=0.8, keypoint_sigma_px=5.0, foreground_weight=0.5)
    lik = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(**options))
    lik.set_observation(obs)
    poses = np.concatenate([_perturbed(body, scene.pose, rng, 60, 3.0), _perturbed(body, scene.pose, rng, 20, 30.0)])
    ref, terms = log_likelihood(poses, body, scene.cameras, *_maps(obs, 4), keypoints=keypoints, return_terms=True,
                                **options)
    np.testing.assert_allclose(lik.evaluate(poses), ref, rtol=0, atol=1e-9)
    for i in (0, 70):
        np.testing.assert_allclose(lik.terms(poses[i]), terms[i], atol=1e-9)
    assert np.all(terms[:, 3, 5] == 0) and np.all(terms[:, :3, 5] > 0)   # camera 3 has no keypoints


def test_floor_term_matches_reference_and_charges_only_below_the_floor(scene, observation, body):
    rng = np.random.default_rng(6)
    ankles = np.asarray(body.joint_centres(scene.pose))[[4, 7], 2]
    floor = dict(floor_weight=5.0, floor_z=float(ankles.min() + 30.0), floor_scale_mm=40.0)  # one ankle 30 mm under
    on = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(foreground_weight=0.5, **floor))
    off = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(foreground_weight=0.5))
    for lik in (on, off):
        lik.set_observation(observation)
    poses = _perturbed(body, scene.pose, rng, 40, 3.0)
    ref = log_likelihood(poses, body, scene.cameras, *_maps(observation, 4), foreground_weight=0.5, **floor)
    np.testing.assert_allclose(on.evaluate(poses), ref, rtol=0, atol=1e-9)
    below = np.maximum(0.0, floor["floor_z"] - np.asarray(body.joint_centres(poses))[:, [4, 7], 2]) / 40.0
    np.testing.assert_allclose(off.evaluate(poses) - on.evaluate(poses), 5.0 * (below**2).sum(1), atol=1e-9)
    assert np.any(below.sum(1) > 0)  # some poses do sink below it
    np.testing.assert_array_equal(on.terms(scene.pose), off.terms(scene.pose))  # not a camera's term
    raised = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(foreground_weight=0.5, floor_weight=5.0,
                                                                     floor_z=float(ankles.min() - 1.0)))
    raised.set_observation(observation)
    assert raised.evaluate(scene.pose[None])[0] == off.evaluate(scene.pose[None])[0]  # both ankles above it


def test_keypoint_term_draws_the_joints_to_the_detections(scene, observation, body):
    rng = np.random.default_rng(5)
    obs, _ = _with_keypoints(scene, observation, body, scene.pose, 0.0, rng)
    on = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(keypoint_weight=1.0, keypoint_sigma_px=5.0))
    off = st.Likelihood(body, scene.cameras)
    for lik in (on, off):
        lik.set_observation(obs)
    assert np.all(off.terms(scene.pose)[:, 5] == 0)                     # off by default
    np.testing.assert_array_equal(on.terms(scene.pose)[:, :5], off.terms(scene.pose)[:, :5])
    assert np.all(on.terms(scene.pose)[:, 5] < 1e-12)                   # keypoints exactly on the joints
    moved = scene.pose.copy()
    moved[3] += 150.0                                                    # the whole body 150 mm along x
    assert np.all(on.terms(moved)[:3, 5] > 0.3)
    # The extractor's observations come without keypoints, also when one is recycled.
    fx = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras])
    for c, bg in enumerate(scene.backgrounds):
        fx.learn_background(c, bg)
    assert fx.extract(scene.images, out=obs) is obs and obs.keypoints is None


@pytest.mark.parametrize("keypoints, message", [
    ([np.array([[16, 1.0, 2.0, 0.5]])] * 4, r"keypoints\[0\]: row 0: the joint must be an index in 0..15"),
    ([np.array([[1.5, 1.0, 2.0, 0.5]])] * 4, r"keypoints\[0\]: row 0: the joint must be an index"),
    ([np.array([[1, 1.0, 2.0, 0.0]])] * 4, r"keypoints\[0\]: row 0: the confidence must be in \(0, 1\]"),
    ([np.array([[1, np.nan, 2.0, 0.5]])] * 4, r"keypoints\[0\].*NaN"),
    ([np.zeros((0, 4))] * 3, r"expected one array per camera \(4\), got 3"),
    ([np.zeros((2, 3))] * 4, r"keypoints\[0\]: expected shape \(n, 4\)"),
])
def test_bad_keypoints_are_refused_with_their_place(observation, keypoints, message):
    obs = st.Observation(*_maps(observation, 4))
    with pytest.raises(ValueError, match=message):
        obs.set_keypoints(keypoints)


def test_results_do_not_depend_on_thread_count(scene, observation, body):
    poses = _perturbed(body, scene.pose, np.random.default_rng(2), 1000, 5.0)
    out = []
    for threads in (1, 2, 3):
        lik = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(threads=threads))
        lik.set_observation(observation)
        assert lik.threads == threads
        out.append(lik.evaluate(poses))
    np.testing.assert_array_equal(out[0], out[1])
    np.testing.assert_array_equal(out[0], out[2])


def test_outside_and_behind_the_camera_never_nan(scene, observation, body):
    lik = st.Likelihood(body, scene.cameras)
    lik.set_observation(observation)
    far = scene.pose.copy()
    far[5] = -50000  # 50 m below the floor: outside every image
    for c in range(4):
        centre = scene.cameras[c].centre
        at_camera = scene.pose.copy()
        at_camera[3:6] = centre  # the body around the camera centre: partly behind it
        vals = lik.evaluate(np.stack([far, at_camera]))
        assert np.all(np.isfinite(vals))
    terms = lik.terms(far)
    assert np.all(terms[:, :2] <= 1.0 + 1e-12) and np.all(terms[:, :2] >= 0.99)


def test_bad_input(scene, observation, body):
    lik = st.Likelihood(body, scene.cameras)
    with pytest.raises(ValueError, match="set_observation first"):
        lik.evaluate(scene.pose[None])
    lik.set_observation(observation)
    with pytest.raises(ValueError, match="poses.*NaN"):
        lik.evaluate(np.full((1, 31), np.nan))
    with pytest.raises(ValueError, match="poses.*shape"):
        lik.evaluate(np.zeros((2, 30)))
    small = st.Likelihood(body, scene.cameras[:3])
    with pytest.raises(ValueError, match="observation has 4 cameras, the likelihood 3"):
        small.set_observation(observation)
    edge, sil = _maps(observation, 4)
    wrong = st.Observation([e[:, :100].copy() for e in edge], [s[:, :100].copy() for s in sil])
    with pytest.raises(ValueError, match="camera 0: maps are 100x240, camera is 320x240"):
        lik.set_observation(wrong)
    huge = st.Observation([np.zeros((1, 40000), np.uint8)] * 4, [np.zeros((1, 40000), np.uint8)] * 4)
    with pytest.raises(ValueError, match="camera 0: maps are 40000x1, at most 32767 pixels a side"):
        lik.set_observation(huge)
    with pytest.raises(ValueError, match="edge_step_px"):
        st.LikelihoodOptions(edge_step_px=0)
    for name in ("edge_cost_exponent", "silhouette_cost_exponent"):
        with pytest.raises(ValueError, match=rf"{name} must be in \(0, 16\], got 0"):
            st.LikelihoodOptions(**{name: 0.0})
    with pytest.raises(ValueError, match="floor_weight must be finite and >= 0, got -1"):
        st.LikelihoodOptions(floor_weight=-1.0)
    with pytest.raises(ValueError, match="floor_scale_mm must be finite and > 0"):
        st.LikelihoodOptions(floor_scale_mm=0.0)
    with pytest.raises(ValueError, match=r"floor_z must be finite \(mm\)"):
        st.LikelihoodOptions(floor_z=float("nan"))
    # Out-of-limit poses are evaluated: the search decides what to do with them.
    out = scene.pose.copy()
    out[9] = 1.0
    assert np.isfinite(lik.evaluate(out[None])[0])


# Features and likelihood values under one CPU level, printed as hashes of their exact bytes.
_LEVEL_SCRIPT = """
import hashlib, sys
import numpy as np
import swarmtrack as st
from swarmtrack.reference.scene import Scene
body = st.BodyModel.default()
scene = Scene(body, seed=2, n_cameras=4, width=320, height=240)
fx = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras])
for c, bg in enumerate(scene.backgrounds):
    fx.learn_background(c, bg)
obs = fx.extract(scene.images)
lik = st.Likelihood(body, scene.cameras)
lik.set_observation(obs)
# Costs other than the paper's square take the table-gathering passes.
tables = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(edge_cost_exponent=1.0, silhouette_cost_exponent=0.5))
tables.set_observation(obs)
rng = np.random.default_rng(3)
poses = np.clip(scene.pose + rng.normal(size=(300, 31)) * body.motion_std * 5, body.lower, body.upper)
digest = lambda *arrays: hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)).hexdigest()
print(st._core.kernel_level())
print(digest(*[obs.edge_map(c) for c in range(4)], *[obs.silhouette_map(c) for c in range(4)]))
print(digest(lik.evaluate(poses), tables.evaluate(poses)))
# The searches' per-level kernels (velocities, clamp-and-move) through two frames of each swarm tracker.
prior = st.datasets.MotionPrior(np.maximum(2 * body.motion_std, 1e-4), body.motion_std)
found = []
for tracker in (st.PSOPF(lik, prior, st.PsoOptions(seed=1, budget=200)),
                st.APSOPF(lik, prior, st.ApsoOptions(seed=1, budget=200))):
    tracker.initialise(scene.pose)
    found += [tracker.step(obs).particles for _ in range(2)]
print(digest(*found))
"""


def test_every_cpu_level_gives_the_same_bits():
    """SWARMTRACK_CPU_LEVEL caps the dispatched kernels: the AVX2 and SSE paths (whatever this CPU has
    above them) give the features, likelihood values and swarm searches of the best path, byte for byte."""
    kernels, digests = [], []
    for level in ("4", "3", "2"):
        env = dict(os.environ, SWARMTRACK_CPU_LEVEL=level)
        out = subprocess.run([sys.executable, "-c", _LEVEL_SCRIPT], env=env, capture_output=True, text=True, check=True)
        name, features, values, searches = out.stdout.split()
        kernels.append(name)
        digests.append((features, values, searches))
    assert all(d == digests[0] for d in digests), dict(zip(kernels, digests))
    if st._core.kernel_level() == "x86-64-v4":
        assert kernels == ["x86-64-v4", "x86-64-v3", "x86-64-v2"]  # the cap did reach every level
