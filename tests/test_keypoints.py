"""The keypoint peer without weights: DLT triangulation on known cameras, the joint mapping, the subject
choice across views and the tracking loop (a fake detector); with weights (swarmtrack fetch-models), the
networks' input and output plumbing."""
import numpy as np
import pytest

from swarmtrack import keypoints as kp
from swarmtrack import models
from swarmtrack import pose_detector as pd
from swarmtrack import triangulation as tri
from swarmtrack.body import JOINT_NAMES
from swarmtrack.reference.scene import look_at_camera


@pytest.fixture(scope="module")
def cameras():
    rng = np.random.default_rng(3)
    return [look_at_camera(rng, width=640, height=480) for _ in range(4)]


def _project_all(cameras, X):
    return np.stack([c.project(np.ascontiguousarray(X.reshape(-1, 3)))[0].reshape(*X.shape[:-1], 2)
                     for c in cameras])


def test_triangulation_recovers_known_points_through_distortion(cameras):
    rng = np.random.default_rng(0)
    X = rng.uniform([-500, -500, 0], [500, 500, 1800], size=(7, 5, 3))
    uv = _project_all(cameras, X)
    got, err, views = kp.triangulate(cameras, uv, np.ones(uv.shape[:-1]))
    assert got.shape == X.shape and err.shape == (4, 7, 5) and views.shape == (7, 5)
    np.testing.assert_allclose(got, X, atol=1e-3)
    assert np.nanmax(err) < 1e-3 and (views == 4).all()


def test_triangulation_needs_two_confident_views_and_drops_an_outlier_view(cameras):
    X = np.array([[100.0, -200, 900], [0, 0, 1500]])
    uv = _project_all(cameras, X)
    conf = np.ones((4, 2))
    conf[1:, 0] = 0.3                      # point 0 seen confidently by one view only
    got, err, views = kp.triangulate(cameras, uv, conf)
    assert np.isnan(got[0]).all() and views[0] == 1 and np.isnan(err[:, 0]).all()
    np.testing.assert_allclose(got[1], X[1], atol=1e-3)
    bad = uv.copy()
    bad[2, 1] += [60.0, -40.0]             # one view swapped to another body part
    plain = kp.triangulate(cameras, bad, np.ones((4, 2)))[0]
    assert np.linalg.norm(plain[1] - X[1]) > 5
    robust, err, views = kp.triangulate(cameras, bad, np.ones((4, 2)), max_error_px=5)
    np.testing.assert_allclose(robust, X, atol=1e-3)
    assert views[1] == 3 and np.isnan(err[2, 1])


def test_triangulation_rejects_bad_shapes(cameras):
    with pytest.raises(ValueError, match="must be"):
        kp.triangulate(cameras, np.zeros((3, 5, 2)), np.ones((3, 5)))
    with pytest.raises(ValueError, match="at least 2"):
        kp.triangulate(cameras, np.zeros((4, 5, 2)), np.ones((4, 5)), min_views=1)


def test_joint_mapping_and_peer_distance(body):
    pose = body.default_pose()
    ours = kp.model_points(body, pose[None])
    joints = np.asarray(body.joint_centres(pose))
    assert ours.shape == (1, 13, 3) and kp.PEER_JOINT_NAMES[0] == "left_hip"
    np.testing.assert_allclose(ours[0, 0], joints[JOINT_NAMES.index("left_hip")])
    head = kp.PEER_JOINT_NAMES.index("head")
    neck, top = joints[JOINT_NAMES.index("neck")], joints[JOINT_NAMES.index("head_top")]
    np.testing.assert_allclose(ours[0, head], neck + kp.HEAD_EARS * (top - neck))
    # A peer whose landmarks sit exactly on our joints (ears both at the head centre), then 10 mm off.
    landmarks = np.full((2, 33, 3), np.nan)
    for k, (lms, _) in enumerate(kp.PEER_JOINTS.values()):
        for i in lms:
            landmarks[:, i] = ours[0, k]
    landmarks[1] += [0, 10.0, 0]
    landmarks[1, 27] = np.nan               # frame 1's left ankle not triangulated
    d = kp.peer_distance(body, np.stack([pose, pose]), landmarks)
    np.testing.assert_allclose(d.per_frame_mm, [0.0, 10.0], atol=1e-9)
    assert d.compared == 25 and d.per_joint_mm["left_ankle"] == pytest.approx(0.0)
    assert d.mean_mm == pytest.approx(120 / 25)
    assert d.to_dict()["per_frame_mm"] == [0.0, 10.0]
    with pytest.raises(ValueError, match="poses for"):
        kp.peer_distance(body, pose[None], landmarks)
    with pytest.raises(ValueError, match="33, 3"):
        kp.peer_points(np.zeros((2, 17, 3)))


def test_anchors_roi_and_region_map():
    assert pd._anchors().shape == (2254, 2)
    cx, cy, size, angle = pd._roi([500, 900], [500, 500])        # upright: scale point above the hips
    assert (cx, cy, angle) == (500, 900, 0) and size == pytest.approx(1000)
    assert pd._roi([0, 0], [100, 0])[3] == pytest.approx(np.pi / 2)   # lying, head to the right
    A = pd._roi_affine([500, 900, 1000, np.pi / 2], 256)
    centre, top = A @ [128, 128, 1], A @ [128, 0, 1]
    np.testing.assert_allclose(centre, [500, 900])
    np.testing.assert_allclose(top, [1000, 900])                      # the region's top points to the head


def test_weighted_nms_merges_overlapping_boxes():
    boxes = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [50, 50, 60, 60.0]])
    scores = np.array([0.9, 0.6, 0.7])
    keypoints = np.zeros((3, 4, 2))
    keypoints[1] += 1.0
    out = pd._weighted_nms(boxes, scores, keypoints)
    assert len(out) == 2 and out[0].score == 0.9
    np.testing.assert_allclose(out[0].box, [0.4, 0, 10.4, 10])
    np.testing.assert_allclose(out[0].keypoints, 0.4)


def _detection(cam, hip):
    """A person detection whose hip centre is the projection of a 3D hip centre, scale point 900 mm up."""
    uv = cam.project(np.array([hip, hip + [0, 0, 900.0]]))[0]
    return kp.Detection(0.9, np.r_[uv.min(0) - 50, uv.max(0) + 50], np.stack([uv[0], uv[1], uv[0], uv[1]]))


def test_subject_is_the_person_the_views_agree_on(cameras):
    subject, bystander = np.array([0, 0, 950.0]), np.array([1500, 1200, 950.0])
    candidates = [[_detection(c, subject)] for c in cameras]
    for v in (0, 1):                                  # the bystander seen in two views, first in the lists
        candidates[v].insert(0, _detection(cameras[v], bystander))
    picks = pd._select_subject(cameras, candidates)
    assert all(p is candidates[v][-1] for v, p in enumerate(picks))
    near = pd._select_subject(cameras, candidates, anchor=bystander)
    assert near[0] is candidates[0][0] and near[2] is None


class FakeDetector:
    """Stands in for PoseDetector: landmarks are the true projections of a skeleton; view 3 follows the
    bystander for frames >= 2 until the detector is asked again."""

    def __init__(self, cameras, points, bystander):
        self.cameras, self.points, self.bystander = cameras, points, bystander
        self.detector = type("M", (), {"runtime": "fake"})()
        self.calls, self.frame = [], 0

    def detect(self, image):
        v = int(image[0, 0, 0])
        self.calls.append((self.frame, v))
        return [_detection(self.cameras[v], self.points[self.frame, 23:25].mean(0))]

    def landmarks(self, image, roi):
        v, t = int(image[0, 0, 0]), self.frame
        pts = self.points[t] + (self.bystander if v == 3 and t >= 2 and (t, v) not in self.calls else 0)
        uv = self.cameras[v].project(np.ascontiguousarray(pts))[0]
        return kp.Landmarks(uv, np.full(33, 0.9), 0.99, roi, np.zeros((256, 256), np.uint8), np.eye(2, 3))


def test_tracking_loop_detects_once_and_drops_a_view_that_strays(cameras):
    rng = np.random.default_rng(1)
    T = 5
    skeleton = rng.uniform([-200, -200, 0], [200, 200, 1700], size=(33, 3))
    skeleton[[23, 24], 2], skeleton[[11, 12], 2] = 950, 1450
    points = skeleton + np.arange(T)[:, None, None] * [30.0, 0, 0]
    fake = FakeDetector(cameras, points, np.array([1500.0, 1200, 0]))

    def frames(t):
        fake.frame = t
        return [np.full((8, 8, 3), v, np.uint8) for v in range(4)]

    out = kp.detect_keypoints(frames, cameras, n_frames=T, detector=fake)
    assert out.runtime == "fake" and out.uv.shape == (4, T, 33, 2)
    assert out.detected[:, 0].all() and not out.detected[:3, 1:].any()
    assert (out.confidence[3, 2] == 0).all()          # the stray view is left out of frame 2 ...
    assert out.detected[3, 3]                         # ... and searched again in frame 3
    X = kp.triangulate(cameras, out.uv, out.confidence)[0]
    np.testing.assert_allclose(X, points, atol=1e-3)
    np.testing.assert_allclose(out.detection_rate(), [1, 1, 1, 0.6])   # view 3 strays in frames 2 and 4
    assert out.crop_masks.shape == (4, T, 256, 256) and np.isnan(out.affines[3, 2]).all()
    assert kp.detect_keypoints(frames, cameras, n_frames=2, detector=fake, keep_masks=False).crop_masks is None
    with pytest.raises(ValueError, match="n_frames"):
        kp.detect_keypoints(frames, cameras, detector=fake)


needs_models = pytest.mark.skipif(not models.available(), reason=f"models not in {models.cache_dir()}: "
                                  "`swarmtrack fetch-models` downloads them (the tests above need none)")
needs_litert = pytest.mark.skipif(models.backend() != "litert", reason="ai-edge-litert is not installed "
                                  "(pip install 'swarmtrack[models]'); OpenCV's dnn cannot run the detector")


@needs_models
@needs_litert
def test_networks_run_on_a_blank_image():
    det = kp.PoseDetector()
    img = np.full((480, 270, 3), 128, np.uint8)
    assert det.detect(img) == []
    lm = det.landmarks(img, np.array([135, 240, 300, 0.0]))
    assert lm.uv.shape == (33, 2) and lm.confidence.shape == (33,) and lm.mask.shape == (256, 256)
    assert lm.score < pd.MIN_PRESENCE


@needs_models
def test_opencv_cannot_run_the_detector_and_says_what_to_install():
    with pytest.raises(ValueError, match="ai-edge-litert"):
        kp.PoseDetector(runtime="opencv")


@needs_models
def test_opencv_runtime_gives_the_landmarks_that_litert_gives():
    pytest.importorskip("ai_edge_litert", reason="ai-edge-litert is not installed: nothing to compare with")
    rng = np.random.default_rng(0)
    x = rng.random((1, 256, 256, 3), dtype=np.float32)
    path = models.model_path("pose_landmark_full")
    a = models.TfliteModel(path, runtime="litert").run(x)
    b = models.TfliteModel(path, runtime="opencv").run(x)
    np.testing.assert_allclose(a["Identity"], b["Identity"], atol=0.05)


def test_heatmap_refinement_moves_confident_landmarks_to_the_peak():
    heatmap = np.full((64, 64, 39), -10.0)
    rows, cols = np.mgrid[0:64, 0:64]
    heatmap[..., 0] = 8 - ((cols - 20.0) ** 2 + (rows - 30.0) ** 2)       # landmark 0 peaks at column 20, row 30
    xy = np.full((39, 2), 100.0)
    xy[0] = [21 * 4 + 1, 29 * 4 + 3]                                     # the regression is a cell off
    out = pd._refine_from_heatmap(xy, heatmap)
    # 4 crop pixels per heatmap cell; the 7 x 7 window around the start cuts the peak's tail a little.
    np.testing.assert_allclose(out[0], [80, 120], atol=0.5)
    np.testing.assert_array_equal(out[1:], xy[1:])                        # no confident heatmap: unchanged


def test_left_right_swaps_are_undone_by_the_views_majority(cameras):
    rng = np.random.default_rng(4)
    T = 3
    points = rng.uniform([-300, -300, 0], [300, 300, 1700], size=(T, 33, 3))
    uv = _project_all(cameras, points)                                  # (4, T, 33, 2)
    conf = np.full(uv.shape[:-1], 0.9)
    (legs_l, legs_r), (arms_l, arms_r) = tri._side_groups()
    assert kp.LANDMARK_NAMES[legs_l[0]] == "left_hip" and kp.LANDMARK_NAMES[legs_r[0]] == "right_hip"
    assert len(arms_l) == 6 and len(legs_l) == 5
    bad = uv.copy()
    bad[2, 1, legs_l + legs_r] = uv[2, 1, legs_r + legs_l]              # view 3 swapped the legs in frame 1
    bad[0, 2, arms_l + arms_r] = uv[0, 2, arms_r + arms_l]              # view 1 swapped the arms in frame 2
    fixed, fconf, swapped = kp.fix_left_right(cameras, bad, conf)
    np.testing.assert_allclose(fixed, uv)
    assert swapped.sum() == 2 and swapped[2, 1, 0] and swapped[0, 2, 1]
    np.testing.assert_array_equal(fconf, conf)
    same, _, none = kp.fix_left_right(cameras, uv, conf)
    np.testing.assert_allclose(same, uv)
    assert not none.any()


def test_keypoint_peer_reports_zero_distance_for_landmarks_on_our_joints(cameras, body):
    rng = np.random.default_rng(5)
    T = 4
    poses = np.repeat(body.default_pose()[None], T, axis=0)
    poses[:, 3] += rng.normal(size=T) * 100
    poses[:, 2] = rng.uniform(-np.pi, np.pi, T)
    ours = kp.model_points(body, poses)                                  # (T, 13, 3)
    landmarks = np.zeros((T, 33, 3))
    for k, (lms, _) in enumerate(kp.PEER_JOINTS.values()):
        landmarks[:, list(lms)] = ours[:, k:k + 1]
    uv = _project_all(cameras, landmarks)
    conf = np.full(uv.shape[:-1], 0.9)
    conf[:, :, [0, 1, 2, 3, 4, 5, 6, 9, 10] + list(range(17, 23)) + list(range(29, 33))] = 0   # not placed
    found = kp.Keypoints2D(uv, conf, np.ones((4, T)), np.zeros((4, T), bool), seconds=1.0, runtime="fake")
    out = kp.keypoint_peer(None, cameras, body, poses, keypoints=found)
    assert out["distance"]["mean_mm"] == pytest.approx(0, abs=0.1) and out["distance"]["compared"] == 13 * T
    assert out["detection_rate"] == [1.0] * 4 and out["reprojection_px"]["median"] < 0.01
    assert out["triangulated_fraction"] == 1.0 and out["runtime"] == "fake" and out["left_right_swaps"] == [0] * 4
    lengths = np.asarray(body.lengths)
    assert out["bone_length_mm"]["left_shin"]["median"] == pytest.approx(lengths[3], abs=0.1)   # knee to ankle
    assert out["bone_length_mm"]["left_shin"]["std"] == pytest.approx(0, abs=0.1)
    import json
    json.dumps(out)                                                      # JSON-ready for result.json
