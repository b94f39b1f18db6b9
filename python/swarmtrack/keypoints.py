"""A keypoint peer: 2D joints from MediaPipe's BlazePose per view, triangulated over the views, compared with ours.

The peer needs no ground truth: BlazePose (weights from `swarmtrack fetch-models`, see swarmtrack.models) finds
33 body landmarks per view; `triangulate` turns them into 3D points with a confidence-weighted DLT over the
calibrated views; `peer_distance` is the mean 3D distance of our tracked joints to the peer's on the 13
joints both define (hips, knees, ankles, shoulders, elbows, wrists, head).

Per view, as MediaPipe does: the person detector (224 x 224, letterboxed) gives a person box with a centre
and a scale point; the landmark network (256 x 256) runs on the rotated square region around it; later
frames take their region from the previous frame's landmarks and call the detector only when the person is
lost. With several people in a view (a bystander), the one whose hip centre agrees with the other views
(triangulated) is the subject. Before triangulating, `fix_left_right` undoes a view's mirrored labelling
of legs or arms. docs/evidence.md has the measured detection rate, errors and costs on a real recording.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np

from swarmtrack import models

# BlazePose's 33 landmarks (the person's own left and right).
LANDMARK_NAMES = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye", "right_eye_outer",
    "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow", "left_wrist", "right_wrist", "left_pinky", "right_pinky", "left_index", "right_index",
    "left_thumb", "right_thumb", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle",
    "right_ankle", "left_heel", "right_heel", "left_foot_index", "right_foot_index")
N_LANDMARKS = 33
# Joints both skeletons define: name -> (BlazePose landmarks averaged, our joint centres with weights).
# "head": the ears' midpoint against the point 70% of the way from our neck to our head top. The model's
# head cone starts at the shoulder line, so its middle is at the jaw; the ears sit higher (on the demo
# 159 mm above the torso top of a 230 mm head, i.e. 0.69).
HEAD_EARS = 0.7
PEER_JOINTS = {
    "left_hip": ((23,), {"left_hip": 1.0}), "right_hip": ((24,), {"right_hip": 1.0}),
    "left_knee": ((25,), {"left_knee": 1.0}), "right_knee": ((26,), {"right_knee": 1.0}),
    "left_ankle": ((27,), {"left_ankle": 1.0}), "right_ankle": ((28,), {"right_ankle": 1.0}),
    "left_shoulder": ((11,), {"left_shoulder": 1.0}), "right_shoulder": ((12,), {"right_shoulder": 1.0}),
    "left_elbow": ((13,), {"left_elbow": 1.0}), "right_elbow": ((14,), {"right_elbow": 1.0}),
    "left_wrist": ((15,), {"left_wrist": 1.0}), "right_wrist": ((16,), {"right_wrist": 1.0}),
    "head": ((7, 8), {"neck": 1.0 - HEAD_EARS, "head_top": HEAD_EARS}),
}
PEER_JOINT_NAMES = tuple(PEER_JOINTS)

DETECTOR_SIZE = 224
LANDMARK_SIZE = 256
MIN_DETECTION_SCORE = 0.5      # MediaPipe's thresholds
MIN_PRESENCE = 0.5
NMS_IOU = 0.3
HEATMAP_RADIUS = 3             # 7 x 7 refinement window, as MediaPipe
MIN_HEATMAP_CONFIDENCE = 0.5
ROI_SCALE = 1.25               # the region is 1.25 x the person circle's diameter
DETECTION_AGREE = 0.5          # a detection agrees with a 3D hip centre within this x its person circle's radius
MAX_ERROR = 0.02               # keypoint_peer: a view farther than 2% of the image height is an outlier
UNDISTORT_ITERATIONS = 30      # the demo's lenses (k1 about -0.05) invert to 1e-12 px over the whole image
LANDMARK_AGREE = 0.5           # a view's landmarks agree with the others within this x its torso length


def _anchors():
    """The detector's 2254 SSD anchor centres (MediaPipe's SsdAnchorsCalculator, fixed anchor size)."""
    out = []
    for stride, per_cell in ((8, 2), (16, 2), (32, 6)):   # 5 layers: strides 8, 16, 32, 32, 32, 2 anchors each
        n = DETECTOR_SIZE // stride
        ys, xs = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n, indexing="ij")
        out.append(np.repeat(np.stack([xs.ravel(), ys.ravel()], axis=1), per_cell, axis=0))
    return np.concatenate(out)


def _sigmoid(x):
    return 1.0 / (1.0 + np.exp(-np.clip(np.asarray(x, dtype=float), -100, 100)))


@dataclass
class Detection:
    """One person found by the detector, in image pixels: box (x0, y0, x1, y1), score and 4 keypoints
    (hip centre, full-body scale point, shoulder centre, upper-body scale point)."""
    score: float
    box: np.ndarray
    keypoints: np.ndarray

    def roi(self):
        return _roi(self.keypoints[0], self.keypoints[1])


def _roi(centre, scale_point):
    """Rotated square region (cx, cy, size, angle) from a centre and a scale point: MediaPipe's alignment
    rule (the centre-to-scale-point vector points to the region's top), enlarged by ROI_SCALE."""
    d = np.asarray(scale_point, dtype=float) - np.asarray(centre, dtype=float)
    angle = np.pi / 2 - np.arctan2(-d[1], d[0])
    angle = (angle + np.pi) % (2 * np.pi) - np.pi
    return np.array([centre[0], centre[1], 2.0 * np.hypot(*d) * ROI_SCALE, angle])


def _roi_affine(roi, size):
    """2 x 3 matrix mapping crop pixels (size x size) to image pixels."""
    cx, cy, s, a = roi
    c, n = np.cos(a) * s / size, np.sin(a) * s / size
    return np.array([[c, -n, cx - (c * size / 2 - n * size / 2)],
                     [n, c, cy - (n * size / 2 + c * size / 2)]])


def _weighted_nms(boxes, scores, keypoints):
    """MediaPipe's weighted non-maximum suppression: overlapping boxes are averaged, weighted by score."""
    order = np.argsort(-scores)
    out = []
    while len(order):
        b = boxes[order]
        x0, y0 = np.maximum(b[0, 0], b[:, 0]), np.maximum(b[0, 1], b[:, 1])
        x1, y1 = np.minimum(b[0, 2], b[:, 2]), np.minimum(b[0, 3], b[:, 3])
        inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
        area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
        iou = inter / np.maximum(area[0] + area - inter, 1e-12)
        group = order[iou > NMS_IOU]
        w = scores[group] / scores[group].sum()
        out.append(Detection(float(scores[order[0]]), (w[:, None] * boxes[group]).sum(0),
                             (w[:, None, None] * keypoints[group]).sum(0)))
        order = order[iou <= NMS_IOU]
    return out


@dataclass
class Landmarks:
    """One view's landmarks: uv (33, 2) pixels, confidence (33,) (visibility x presence), the network's
    person score, the region for the next frame, and the person's segmentation in the region: mask
    (256, 256) uint8 probability x 255 with affine (2, 3) mapping its pixels to the image's."""
    uv: np.ndarray
    confidence: np.ndarray
    score: float
    next_roi: np.ndarray
    mask: np.ndarray = None
    affine: np.ndarray = None


def _rgb(image):
    image = np.asarray(image)
    if image.ndim == 2:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image: expected uint8 (H, W) or (H, W, 3) RGB, got {image.dtype} {image.shape}")
    return image


def _refine_from_heatmap(xy, heatmap):
    """MediaPipe's RefineLandmarksFromHeatmap: each of the 33 landmarks (crop pixels) moves to the
    confidence-weighted mean of its 7 x 7 neighbourhood in the network's (64, 64, 39) heatmap, where that
    neighbourhood's best confidence is at least 0.5 (on the demo: median reprojection 13.7 -> 12.1 px)."""
    n = heatmap.shape[0]
    scale = LANDMARK_SIZE / n
    conf = _sigmoid(heatmap)
    out = xy.copy()
    for i in range(N_LANDMARKS):
        c, r = int(xy[i, 0] / scale), int(xy[i, 1] / scale)
        if not (0 <= c < n and 0 <= r < n):
            continue
        r0, r1, c0, c1 = max(0, r - HEATMAP_RADIUS), min(n, r + HEATMAP_RADIUS + 1), max(0, c - HEATMAP_RADIUS), \
            min(n, c + HEATMAP_RADIUS + 1)
        w = conf[r0:r1, c0:c1, i]
        if w.max() < MIN_HEATMAP_CONFIDENCE:
            continue
        rows, cols = np.mgrid[r0:r1, c0:c1]
        out[i] = [(cols * w).sum() / w.sum() * scale, (rows * w).sum() / w.sum() * scale]
    return out


class PoseDetector:
    """BlazePose on single images: `detect(image)` -> [Detection], `landmarks(image, roi)` -> Landmarks."""

    def __init__(self, folder=None, threads=2, runtime=None):
        self.detector = models.TfliteModel(models.model_path("pose_detection", folder), threads, runtime)
        self.landmarker = models.TfliteModel(models.model_path("pose_landmark_full", folder), threads, runtime)
        self._anchors = _anchors()

    def detect(self, image) -> list:
        img = _rgb(image)
        h, w = img.shape[:2]
        scale = DETECTOR_SIZE / max(h, w)
        nw, nh = round(w * scale), round(h * scale)
        px, py = (DETECTOR_SIZE - nw) // 2, (DETECTOR_SIZE - nh) // 2
        canvas = np.zeros((DETECTOR_SIZE, DETECTOR_SIZE, 3), np.float32)
        canvas[py:py + nh, px:px + nw] = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA) / 127.5 - 1.0
        out = self.detector.run(canvas[None])
        raw = next(v for v in out.values() if v.shape[-1] == 12)[0]        # (2254, 12)
        logits = next(v for v in out.values() if v.shape[-1] == 1)[0, :, 0]
        scores = _sigmoid(logits)
        keep = scores >= MIN_DETECTION_SCORE
        if not keep.any():
            return []
        raw, scores, anchors = raw[keep], scores[keep], self._anchors[keep]
        centre = raw[:, :2] / DETECTOR_SIZE + anchors
        half = raw[:, 2:4] / DETECTOR_SIZE / 2
        boxes = np.concatenate([centre - half, centre + half], axis=1)
        kps = raw[:, 4:12].reshape(-1, 4, 2) / DETECTOR_SIZE + anchors[:, None, :]
        # Letterboxed, normalised -> image pixels.
        to_px = lambda p: (p * DETECTOR_SIZE - [px, py]) / scale          # noqa: E731
        boxes = np.concatenate([to_px(boxes[:, :2]), to_px(boxes[:, 2:])], axis=1)
        return _weighted_nms(boxes, scores, to_px(kps))

    def landmarks(self, image, roi) -> Landmarks:
        img = _rgb(image)
        A = _roi_affine(roi, LANDMARK_SIZE)
        crop = cv2.warpAffine(img, A, (LANDMARK_SIZE, LANDMARK_SIZE), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_CONSTANT)
        out = self.landmarker.run((crop.astype(np.float32) / 255.0)[None])
        lm = out["Identity"].reshape(-1, 5)                                  # 39 x (x, y, z, visibility, presence)
        score = float(out["Identity_1"].ravel()[0])
        xy = _refine_from_heatmap(lm[:, :2].astype(float), out["Identity_3"][0])
        uv = xy @ A[:, :2].T + A[:, 2]
        conf = _sigmoid(lm[:, 3]) * _sigmoid(lm[:, 4])
        seg = out["Identity_2"].reshape(LANDMARK_SIZE, LANDMARK_SIZE)
        mask = np.round(_sigmoid(seg) * 255).astype(np.uint8)
        return Landmarks(uv[:N_LANDMARKS], conf[:N_LANDMARKS], score, _roi(uv[33], uv[34]), mask, A)


@dataclass
class Keypoints2D:
    """Landmarks of every view and frame: uv (V, T, 33, 2) pixels, confidence (V, T, 33) in 0..1 (0 where
    the view has no subject), score (V, T) the network's person score, detected (V, T) whether the
    detector was run (first frame, or the person was lost); crop_masks (V, T, 256, 256) uint8 the landmark
    network's person segmentation in its region, affines (V, T, 2, 3) region pixels -> image pixels (NaN
    where the view has no subject), for swarmtrack.segmentation."""
    uv: np.ndarray
    confidence: np.ndarray
    score: np.ndarray
    detected: np.ndarray
    crop_masks: np.ndarray = None
    affines: np.ndarray = None
    seconds: float = 0.0
    runtime: str = ""

    def detection_rate(self, min_confidence=0.5):
        """(V,) fraction of frames in which the view has the subject (person score >= 0.5 and at least
        half of the 13 peer joints' landmarks at min_confidence)."""
        idx = sorted({i for lm, _ in PEER_JOINTS.values() for i in lm})
        good = (self.confidence[:, :, idx] >= min_confidence).mean(axis=2) >= 0.5
        return (good & (self.score >= MIN_PRESENCE)).mean(axis=1)


def _centre_from(landmarks):
    """The hip centre of a view's landmarks (mid-hips), its confidence, and the person's size in pixels."""
    hips = landmarks.uv[[23, 24]].mean(0)
    size = np.linalg.norm(landmarks.uv[[11, 12]].mean(0) - hips)     # hip-to-shoulder length
    return hips, float(landmarks.confidence[[23, 24]].min()), max(float(size), 1.0)


def _select_subject(cameras, candidates, anchor=None):
    """One detection per view (or None) that belongs to the same person.

    candidates: per view a list of Detection. With a 3D hip centre `anchor` (the subject's last known
    place), each view takes the detection nearest its projection; without one, every pair of detections in
    two views is triangulated and the hypothesis most views agree with (then least error) wins.
    """
    def nearest(point):
        pick, agree, err = [], 0, 0.0
        for cam, dets in zip(cameras, candidates):
            uv, front = cam.project(np.asarray(point, float)[None])
            best, best_d = None, np.inf
            for d in dets if front[0] else []:
                size = max(np.linalg.norm(d.keypoints[1] - d.keypoints[0]), 1.0)
                dist = np.linalg.norm(d.keypoints[0] - uv[0]) / size
                if dist < best_d:
                    best, best_d = d, dist
            ok = best is not None and best_d < DETECTION_AGREE
            pick.append(best if ok else None)
            agree += ok
            err += best_d if ok else 0.0
        return pick, agree, err

    if anchor is not None:
        return nearest(anchor)[0]
    best = ([d[0] if len(d) == 1 else None for d in candidates], 0, np.inf)
    views = [v for v in range(len(cameras)) if candidates[v]]
    for a in views:
        for b in views:
            if b <= a:
                continue
            for da in candidates[a]:
                for db in candidates[b]:
                    uv = np.full((len(cameras), 1, 2), np.nan)
                    conf = np.zeros((len(cameras), 1))
                    uv[a, 0], uv[b, 0] = da.keypoints[0], db.keypoints[0]
                    conf[a, 0] = conf[b, 0] = 1.0
                    X = triangulate(cameras, uv, conf)[0][0]
                    if not np.isfinite(X).all():
                        continue
                    pick, agree, err = nearest(X)
                    if (agree, -err) > (best[1], -best[2]):
                        best = (pick, agree, err)
    return best[0]


def detect_keypoints(frames, cameras, n_frames=None, detector=None, folder=None, threads=2, runtime=None,
                     keep_masks=True, progress=None) -> Keypoints2D:
    """BlazePose landmarks of the subject in every view and frame.

    frames: a callable t -> list over views of images (RGB uint8 (H, W, 3) or greyscale), e.g. a
    Sequence's `images`, with n_frames given; or a sequence of such lists. cameras: one swarmtrack Camera per
    view, in the images' pixels. keep_masks: keep the person segmentation (64 KB per view-frame) for
    swarmtrack.segmentation; without it crop_masks and affines are None.
    """
    if callable(frames):
        if n_frames is None:
            raise ValueError("detect_keypoints: n_frames is needed when frames is a function")
        get = frames
    else:
        get, n_frames = (lambda t: frames[t]), len(frames) if n_frames is None else n_frames
    V = len(cameras)
    det = detector or PoseDetector(folder, threads, runtime)
    uv = np.full((V, n_frames, N_LANDMARKS, 2), np.nan)
    conf = np.zeros((V, n_frames, N_LANDMARKS))
    score = np.zeros((V, n_frames))
    detected = np.zeros((V, n_frames), bool)
    crop_masks = np.zeros((V, n_frames, LANDMARK_SIZE, LANDMARK_SIZE), np.uint8) if keep_masks else None
    affines = np.full((V, n_frames, 2, 3), np.nan) if keep_masks else None
    rois = [None] * V
    anchor = None
    start = time.perf_counter()
    for t in range(n_frames):
        images = get(t)
        if len(images) != V:
            raise ValueError(f"detect_keypoints: frame {t} has {len(images)} images for {V} cameras")
        lost = [v for v in range(V) if rois[v] is None]
        if lost:
            candidates = [det.detect(images[v]) if v in lost else [] for v in range(V)]
            picks = _select_subject(cameras, candidates, anchor)
            for v in lost:
                detected[v, t] = True
                rois[v] = None if picks[v] is None else picks[v].roi()
        found = {}
        for v in range(V):
            if rois[v] is None:
                continue
            lm = det.landmarks(images[v], rois[v])
            if lm.score < MIN_PRESENCE:
                rois[v] = None
                continue
            found[v] = lm
        # Views must agree on where the subject is: a view whose hip centre is far from the others'
        # (it followed the bystander) is dropped for this frame and searched again in the next.
        if len(found) >= 2:
            centres = {v: _centre_from(lm) for v, lm in found.items()}
            cu = np.full((V, 1, 2), np.nan)
            cc = np.zeros((V, 1))
            for v, (c, w, _) in centres.items():
                cu[v, 0], cc[v, 0] = c, w
            if len(found) >= 3:
                # RANSAC over view pairs: the hip centre of the pair that most views agree with wins.
                best = (0, 0.0, set(found))
                for a in found:
                    for b in found:
                        if b <= a:
                            continue
                        pair = np.zeros_like(cc)
                        pair[[a, b]] = cc[[a, b]]
                        X = triangulate(cameras, cu, pair)[0][0]
                        if not np.isfinite(X).all():
                            continue
                        miss = {}
                        for v in found:
                            p, front = cameras[v].project(X[None])
                            miss[v] = np.linalg.norm(p[0] - centres[v][0]) / centres[v][2] if front[0] else np.inf
                        agree = {v for v, m in miss.items() if m <= LANDMARK_AGREE}
                        rank = (len(agree), -sum(miss[v] for v in agree))
                        if rank > best[:2]:
                            best = (*rank, agree)
                for v in set(found) - best[2]:
                    del found[v]
                    rois[v] = None
                    cc[v] = 0
            X = triangulate(cameras, cu, cc)[0][0]
            anchor = X if np.isfinite(X).all() else anchor
        for v, lm in found.items():
            uv[v, t], conf[v, t], score[v, t] = lm.uv, lm.confidence, lm.score
            if keep_masks:
                crop_masks[v, t], affines[v, t] = lm.mask, lm.affine
            rois[v] = lm.next_roi
        if progress:
            progress()
    return Keypoints2D(uv, conf, score, detected, crop_masks, affines, time.perf_counter() - start,
                       det.detector.runtime)


def _undistort(camera, uv):
    """(n, 2) pixels -> (n, 2) ideal normalised coordinates (x/z, y/z) of this camera (skew included)."""
    K = np.asarray(camera.K, dtype=float)
    h = np.linalg.solve(K, np.column_stack([uv, np.ones(len(uv))]).T).T
    dist = np.asarray(camera.dist, dtype=float)
    if not dist.any():
        return h[:, :2]
    # Fixed-point inversion of the plumb-bob distortion (OpenCV's undistortPoints rule), more iterations.
    k1, k2, p1, p2, k3 = dist
    xd, yd = h[:, 0], h[:, 1]
    x, y = xd.copy(), yd.copy()
    for _ in range(UNDISTORT_ITERATIONS):
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
        x, y = ((xd - (2 * p1 * x * y + p2 * (r2 + 2 * x * x))) / radial,
                (yd - (p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)) / radial)
    return np.stack([x, y], axis=1)


def triangulate(cameras, uv, confidence, min_confidence=0.5, min_views=2, max_error_px=None):
    """Confidence-weighted DLT of points seen in several views.

    uv (V, ..., 2) pixels, confidence (V, ...) in 0..1 (NaN pixels count as unseen). A view takes part in
    a point when its confidence is >= min_confidence, weighted by that confidence; points seen in fewer
    than min_views views are NaN. max_error_px: while a point's worst view reprojects farther than this
    and more than min_views views remain, that view is dropped and the point solved again (a detector that
    swapped left and right in one view). Returns (points (..., 3) mm, reprojection error (V, ...) px over
    the views that took part, NaN elsewhere, views (...,) how many took part).
    """
    uv = np.asarray(uv, dtype=float)
    confidence = np.asarray(confidence, dtype=float)
    V = len(cameras)
    if uv.shape[0] != V or uv.shape[-1] != 2 or confidence.shape != uv.shape[:-1]:
        raise ValueError(f"triangulate: uv {uv.shape} and confidence {confidence.shape} must be (V, ..., 2) "
                         f"and (V, ...) for V = {V} cameras")
    if min_views < 2:
        raise ValueError(f"triangulate: min_views {min_views} must be at least 2")
    shape = uv.shape[1:-1]
    u = uv.reshape(V, -1, 2)
    w = np.where(np.isfinite(u).all(-1) & (confidence.reshape(V, -1) >= min_confidence),
                 confidence.reshape(V, -1), 0.0)
    x = np.zeros(u.shape)
    for v, cam in enumerate(cameras):
        ok = w[v] > 0
        if ok.any():
            x[v, ok] = _undistort(cam, u[v, ok])
    P = [np.hstack([np.asarray(c.R, float), np.asarray(c.T, float).reshape(3, 1)]) for c in cameras]
    for _ in range(V - min_views + 1):
        X, err = _dlt(cameras, P, u, x, w, min_views)
        if max_error_px is None:
            break
        worst = np.nanargmax(np.where(np.isfinite(err), err, -1.0), axis=0)
        drop = (np.nanmax(np.where(np.isfinite(err), err, -1.0), axis=0) > max_error_px) & \
            ((w > 0).sum(0) > min_views)
        if not drop.any():
            break
        w[worst[drop], np.flatnonzero(drop)] = 0.0
    views = (w > 0).sum(0)
    return X.reshape(*shape, 3), err.reshape(V, *shape), views.reshape(shape)


def _side_groups():
    """(left, right) landmark indices of the legs and of the arms, paired by name."""
    groups = []
    for parts in (("hip", "knee", "ankle", "heel", "foot_index"),
                  ("shoulder", "elbow", "wrist", "pinky", "index", "thumb")):
        left = [i for i, n in enumerate(LANDMARK_NAMES) if n.startswith("left_") and n[5:] in parts]
        groups.append((left, [LANDMARK_NAMES.index("right_" + LANDMARK_NAMES[i][5:]) for i in left]))
    return groups


def fix_left_right(cameras, uv, confidence, min_confidence=0.5, cap_px=None):
    """Undo left/right swaps of a view's legs or arms (a detector seeing a person from behind often swaps them).

    uv (V, T, 33, 2), confidence (V, T, 33). Per frame and limb group, every labelling of the views
    (each view as it is or swapped) is triangulated; the one with the least mean reprojection error (each
    error capped at cap_px, default 5% of the image height) wins, and of it and its mirror image the one
    that keeps more views as the detector gave them. Returns new (uv, confidence, swapped (V, T, 2) bool)
    with swapped[..., 0] the legs and [..., 1] the arms. Costs 2^(V-1) triangulations per frame and group.
    """
    import itertools
    uv = np.array(uv, dtype=float)
    confidence = np.array(confidence, dtype=float)
    V, T = confidence.shape[:2]
    cap = cap_px if cap_px is not None else 0.05 * float(np.median([c.height for c in cameras]))
    combos = np.array([(0,) + c for c in itertools.product((0, 1), repeat=V - 1)], bool)   # (C, V)
    swapped = np.zeros((V, T, 2), bool)
    for g, (left, right) in enumerate(_side_groups()):
        pts = left + right
        mirror = right + left
        for t in range(T):
            u = np.where(combos[:, :, None, None], uv[None, :, t, mirror], uv[None, :, t, pts])   # (C, V, P, 2)
            c = np.where(combos[:, :, None], confidence[None, :, t, mirror], confidence[None, :, t, pts])
            _, err, _ = triangulate(cameras, u.transpose(1, 0, 2, 3), c.transpose(1, 0, 2), min_confidence)
            e = np.minimum(err, cap)                                                             # (V, C, P)
            seen = np.isfinite(e)
            if not seen.any():
                continue
            cost = np.where(seen.any((0, 2)), np.nansum(e, (0, 2)) / np.maximum(seen.sum((0, 2)), 1), np.inf)
            best = combos[int(np.argmin(cost))]
            if best.sum() > V / 2:
                best = ~best                                  # the mirror labelling: fewer views changed
            for v in np.flatnonzero(best):
                uv[v, t, pts], uv[v, t, mirror] = uv[v, t, mirror].copy(), uv[v, t, pts].copy()
                confidence[v, t, pts], confidence[v, t, mirror] = (confidence[v, t, mirror].copy(),
                                                                   confidence[v, t, pts].copy())
                swapped[v, t, g] = True
    return uv, confidence, swapped


def _dlt(cameras, P, u, x, w, min_views):
    """Solve every point from its weighted views; (points (n, 3), reprojection error (V, n))."""
    V, n = w.shape
    rows = np.zeros((n, 2 * V, 4))
    for v in range(V):
        rows[:, 2 * v] = w[v, :, None] * (x[v, :, :1] * P[v][2] - P[v][0])
        rows[:, 2 * v + 1] = w[v, :, None] * (x[v, :, 1:] * P[v][2] - P[v][1])
    X = np.full((n, 3), np.nan)
    solvable = (w > 0).sum(0) >= min_views
    if solvable.any():
        _, _, vt = np.linalg.svd(rows[solvable])
        h = vt[:, -1]
        with np.errstate(divide="ignore", invalid="ignore"):
            X[solvable] = h[:, :3] / h[:, 3:]
    err = np.full((V, n), np.nan)
    good = np.isfinite(X).all(1)
    for v, cam in enumerate(cameras):
        m = good & (w[v] > 0)
        if m.any():
            p, front = cam.project(np.ascontiguousarray(X[m]))
            e = np.linalg.norm(p - u[v, m], axis=1)
            err[v, np.flatnonzero(m)] = np.where(front, e, np.nan)
    return X, err


def peer_points(points) -> np.ndarray:
    """BlazePose's triangulated landmarks (..., 33, 3) -> the 13 PEER_JOINTS (..., 13, 3)."""
    p = np.asarray(points, dtype=float)
    if p.shape[-2:] != (N_LANDMARKS, 3):
        raise ValueError(f"peer_points: expected (..., 33, 3) landmarks, got {p.shape}")
    return np.stack([p[..., list(lm), :].mean(-2) for lm, _ in PEER_JOINTS.values()], axis=-2)


def model_points(body, poses) -> np.ndarray:
    """Our body model's joint centres for the 13 PEER_JOINTS, (T, 31) poses -> (T, 13, 3) mm."""
    from swarmtrack.body import JOINT_NAMES
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    j = np.asarray(body.joint_centres(np.ascontiguousarray(poses)))
    return np.stack([sum(w * j[:, JOINT_NAMES.index(n)] for n, w in ours.items()) for _, ours in PEER_JOINTS.values()],
                    axis=1)


@dataclass
class PeerDistance:
    """3D distance (mm) of our joints to the keypoint peer's: mean and median over all (frame, joint) pairs,
    mean per joint and per frame (NaN where the peer has no point), and how many pairs were compared."""
    mean_mm: float
    median_mm: float
    per_joint_mm: dict
    per_frame_mm: np.ndarray
    compared: int

    def to_dict(self):
        nan = lambda x: None if not np.isfinite(x) else round(float(x), 1)   # noqa: E731 - JSON has no NaN
        return {"mean_mm": nan(self.mean_mm), "median_mm": nan(self.median_mm),
                "per_joint_mm": {k: nan(v) for k, v in self.per_joint_mm.items()},
                "per_frame_mm": [nan(x) for x in self.per_frame_mm], "compared": int(self.compared)}


def peer_distance(body, poses, peer_landmarks) -> PeerDistance:
    """Our poses (T, 31) against the triangulated landmarks (T, 33, 3) on the 13 joints both define."""
    ours = model_points(body, poses)
    theirs = peer_points(peer_landmarks)
    if ours.shape != theirs.shape:
        raise ValueError(f"peer_distance: {len(ours)} poses for {len(theirs)} frames of landmarks")
    d = np.linalg.norm(ours - theirs, axis=-1)                        # (T, 13), NaN where the peer has none
    seen = np.isfinite(d)
    with np.errstate(invalid="ignore"):
        per_frame = np.where(seen.any(1), np.nansum(d, 1) / np.maximum(seen.sum(1), 1), np.nan)
        per_joint = {n: float(np.nanmean(d[:, k])) if seen[:, k].any() else float("nan")
                     for k, n in enumerate(PEER_JOINT_NAMES)}
    mean = float(d[seen].mean()) if seen.any() else float("nan")
    median = float(np.median(d[seen])) if seen.any() else float("nan")
    return PeerDistance(mean, median, per_joint, per_frame, int(seen.sum()))


BONES = {"left_thigh": ("left_hip", "left_knee"), "right_thigh": ("right_hip", "right_knee"),
         "left_shin": ("left_knee", "left_ankle"), "right_shin": ("right_knee", "right_ankle"),
         "left_upper_arm": ("left_shoulder", "left_elbow"), "right_upper_arm": ("right_shoulder", "right_elbow"),
         "left_forearm": ("left_elbow", "left_wrist"), "right_forearm": ("right_elbow", "right_wrist"),
         "hip_width": ("left_hip", "right_hip"), "shoulder_width": ("left_shoulder", "right_shoulder")}


def bone_lengths(points) -> dict:
    """The peer's segment lengths over the frames, from triangulated landmarks (T, 33, 3): {bone: (median,
    standard deviation) mm}. A rigid bone's spread measures the peer's own noise; the medians are a
    measurement of the subject's size (e.g. to start a shape estimate)."""
    p = peer_points(points)
    out = {}
    for bone, (a, b) in BONES.items():
        d = np.linalg.norm(p[:, PEER_JOINT_NAMES.index(a)] - p[:, PEER_JOINT_NAMES.index(b)], axis=-1)
        d = d[np.isfinite(d)]
        out[bone] = (float(np.median(d)), float(np.std(d))) if len(d) else (float("nan"), float("nan"))
    return out


def triangulate_keypoints(cameras, keypoints, min_confidence=0.5, max_error=MAX_ERROR):
    """detect_keypoints' result -> (landmarks (T, 33, 3) mm, reprojection error (V, T, 33) px, left/right
    swaps undone (V, T, 2)): fix_left_right, then triangulate dropping views farther than max_error x
    the image height."""
    height = float(np.median([c.height for c in cameras]))
    uv, conf, swapped = fix_left_right(cameras, keypoints.uv, keypoints.confidence, min_confidence)
    X, err, _ = triangulate(cameras, uv, conf, min_confidence, max_error_px=max_error * height)
    return X, err, swapped


def keypoint_peer(frames, cameras, body, poses, n_frames=None, min_confidence=0.5, max_error=MAX_ERROR,
                  keypoints=None, **detect_options) -> dict:
    """Everything the report needs in one call: detection per view, triangulation and the distance to ours.

    max_error: views reprojecting farther than this fraction of the image height are dropped from a point
    (triangulate's max_error_px). keypoints: a detect_keypoints result to reuse (e.g. the one that gave the
    masks) instead of detecting again.

    Returns a JSON-ready dict: per-view detection rate, reprojection error (median and mean px), left/right
    swaps undone per view, the peer's bone lengths (median and spread), the distance to ours
    (PeerDistance.to_dict()), cost (seconds, per view-frame), the runtime used and the models.
    """
    kp = keypoints or detect_keypoints(frames, cameras, n_frames=n_frames, **detect_options)
    X, err, swapped = triangulate_keypoints(cameras, kp, min_confidence, max_error)
    dist = peer_distance(body, poses, X)
    idx = sorted({i for lm, _ in PEER_JOINTS.values() for i in lm})
    e = err[:, :, idx]
    V, T = kp.score.shape
    fin = lambda x: None if not np.isfinite(x) else round(float(x), 2)    # noqa: E731
    return {
        "detector": "MediaPipe BlazePose (pose_detection + pose_landmark_full, " + models.WHEEL_PACKAGE + ")",
        "runtime": kp.runtime,
        "detection_rate": [round(float(r), 3) for r in kp.detection_rate(min_confidence)],
        "reprojection_px": {"median": fin(np.nanmedian(e)) if np.isfinite(e).any() else None,
                            "mean": fin(np.nanmean(e)) if np.isfinite(e).any() else None,
                            "per_view_median": [fin(np.nanmedian(x)) if np.isfinite(x).any() else None
                                                for x in e]},
        "triangulated_fraction": round(float(np.isfinite(peer_points(X)).all(-1).mean()), 3),
        "left_right_swaps": [int(x) for x in swapped.any(-1).sum(-1)],
        "bone_length_mm": {b: {"median": fin(m), "std": fin(sd)} for b, (m, sd) in bone_lengths(X).items()},
        "distance": dist.to_dict(),
        "seconds": round(kp.seconds, 2),
        "ms_per_view_frame": round(1000 * kp.seconds / max(V * T, 1), 1),
    }
