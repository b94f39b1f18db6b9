"""MediaPipe's BlazePose per view: the person detector and the landmark network, tracked over frames.

As MediaPipe does: the person detector (224 x 224, letterboxed) gives a person box with a centre and a
scale point; the landmark network (256 x 256) runs on the rotated square region around it; later frames
take their region from the previous frame's landmarks and call the detector only when the person is
lost. With several people in a view (a bystander), the one whose hip centre agrees with the other views
(triangulated) is the subject. Weights from `swarmtrack fetch-models` (swarmtrack.models).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np

from swarmtrack import models
from swarmtrack.landmarks import N_LANDMARKS, PEER_JOINTS
from swarmtrack.triangulation import triangulate

DETECTOR_SIZE = 224
LANDMARK_SIZE = 256
MIN_DETECTION_SCORE = 0.5      # MediaPipe's thresholds
MIN_PRESENCE = 0.5
NMS_IOU = 0.3
HEATMAP_RADIUS = 3             # 7 x 7 refinement window, as MediaPipe
MIN_HEATMAP_CONFIDENCE = 0.5
ROI_SCALE = 1.25               # the region is 1.25 x the person circle's diameter
DETECTION_AGREE = 0.5          # a detection agrees with a 3D hip centre within this x its person circle's radius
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
    get, n_frames = models.frame_source(frames, n_frames, "detect_keypoints")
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
