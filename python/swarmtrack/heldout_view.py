"""Held-out-view evidence: track with all cameras but one and measure how well the model fills the one left out.

Without ground truth, a view the tracker never saw is an honest witness: the body model posed by the
tracker and projected into that camera should cover the person's foreground there. `silhouette_iou` is the
per-frame intersection over union of the projected model (its 10 truncated cones, filled) and that
view's foreground mask; `held_out_views` runs a tracking callback once per choice of held-out view and
scores each. docs/evidence.md says what the numbers mean on a real recording.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from swarmtrack.model_silhouette import model_silhouette


def mask_iou(a, b) -> float:
    """Intersection over union of two masks (nonzero = inside); NaN when both are empty."""
    a, b = np.asarray(a) > 0, np.asarray(b) > 0
    if a.shape != b.shape:
        raise ValueError(f"mask_iou: masks of shapes {a.shape} and {b.shape} differ")
    union = np.count_nonzero(a | b)
    return float("nan") if union == 0 else np.count_nonzero(a & b) / union


def silhouette_iou(body, poses, camera, masks, frames=None) -> np.ndarray:
    """Per-frame IoU of the projected model with one view's foreground.

    poses (T, 31); masks: a callable t -> uint8 (H, W) mask of this view, or a (T, H, W) array; frames:
    which frame indices the poses belong to (default 0..T-1). A mask whose size differs from the camera's
    is an error (scale the camera or the mask first). Returns (T,) IoU in 0..1, NaN where both are empty.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    frames = np.arange(len(poses)) if frames is None else np.asarray(frames, dtype=int)
    if len(frames) != len(poses):
        raise ValueError(f"silhouette_iou: {len(poses)} poses for {len(frames)} frame indices")
    get = masks if callable(masks) else (lambda t: masks[t])
    out = np.empty(len(poses))
    for k, (t, pose) in enumerate(zip(frames, poses)):
        m = np.asarray(get(int(t)))
        if m.ndim != 2:
            raise ValueError(f"silhouette_iou: frame {t}: mask of shape {m.shape}, expected (H, W)")
        if (camera.width, camera.height) not in ((0, 0), (m.shape[1], m.shape[0])):
            raise ValueError(f"silhouette_iou: frame {t}: mask is {m.shape[1]} x {m.shape[0]}, camera is "
                             f"{camera.width} x {camera.height}; give masks at the camera's resolution")
        out[k] = mask_iou(model_silhouette(body, camera, pose, size=(m.shape[1], m.shape[0])), m)
    return out


def views_subset(seq, views):
    """The sequence seen by the given cameras only (a swarmtrack Sequence; frames still load lazily)."""
    views = [int(v) for v in views]
    n = len(seq.cameras)
    if not views or any(not 0 <= v < n for v in views) or len(set(views)) != len(views):
        raise ValueError(f"views {views}: expected distinct camera indices in 0..{n - 1}")
    pick = lambda items: [items[v] for v in views]                     # noqa: E731
    subset = dataclasses.replace(
        seq, name=f"{seq.name} (cameras {', '.join(str(v + 1) for v in views)})",
        cameras=pick(seq.cameras),
        frames=lambda t: pick(seq.frames(t)),
        backgrounds=None if seq.backgrounds is None else (lambda c: seq.backgrounds(views[c])),
        masks=None if seq.masks is None else (lambda t: pick(seq.masks(t))),
        read_into=None,                                  # it would read every camera
        frame_files=None if seq.frame_files is None else (lambda t: _picked_files(seq.frame_files(t), pick)),
        keypoints=None if seq.keypoints is None else (lambda t: pick(seq.keypoints(t))),
        metadata={**seq.metadata, "views": views})
    # The background models learned for the whole sequence serve its views as they are.
    subset._extractors = {key: fx.views(views) for key, fx in (seq._extractors or {}).items()}
    return subset


def _picked_files(files, pick):
    images, masks, threshold = files
    return pick(images), None if masks is None else pick(masks), threshold


def held_out_views(seq, track_fn, masks=None, views=None, body=None, all_view_poses=None, progress=None) -> dict:
    """For each held-out view h: poses = track_fn(sequence without camera h), then the IoU per frame of
    the model in camera h with h's foreground.

    track_fn(sub_sequence) -> (T, 31) poses, one per frame of the sequence (the integrator's tracker).
    masks: callable t -> list over all cameras of foreground masks (default the sequence's own `masks`);
    views: which cameras to hold out (default all). body: the model to draw (default seq.body; give the
    fitted subject when the tracker estimated its shape). all_view_poses: the track with every camera, if
    at hand; each view then also reports "in_sample_mean_iou", the same view scored on a track that saw it
    (the gap between the two is what the held-out view adds). Returns a JSON-ready dict:
    {"views": {"1": {"mean_iou", "median_iou", "min_iou", "per_frame", "tracked_with", "seconds"}, ...},
    "mean_iou"} with cameras numbered from 1 as in the report.
    """
    masks = masks or seq.masks
    if masks is None:
        raise ValueError(f"sequence {seq.name!r}: held-out views need foreground masks; give masks=")
    if len(seq.cameras) < 3:
        raise ValueError(f"sequence {seq.name!r}: held-out views need at least 3 cameras, it has "
                         f"{len(seq.cameras)}")
    views = range(len(seq.cameras)) if views is None else views
    body = body or seq.body
    fin = lambda x: None if not np.isfinite(x) else round(float(x), 4)      # noqa: E731 - JSON has no NaN
    result = {}
    for h in views:
        start = time.perf_counter()
        others = [v for v in range(len(seq.cameras)) if v != h]
        poses = np.asarray(track_fn(views_subset(seq, others)), dtype=float)
        if poses.shape != (len(seq), 31):
            raise ValueError(f"track_fn returned poses of shape {poses.shape}, expected ({len(seq)}, 31)")
        iou = silhouette_iou(body, poses, seq.cameras[h], lambda t: masks(t)[h])
        result[str(h + 1)] = {"mean_iou": fin(np.nanmean(iou)) if np.isfinite(iou).any() else None,
                              "median_iou": fin(np.nanmedian(iou)) if np.isfinite(iou).any() else None,
                              "min_iou": fin(np.nanmin(iou)) if np.isfinite(iou).any() else None,
                              "per_frame": [fin(x) for x in iou],
                              "tracked_with": [v + 1 for v in others],
                              "seconds": round(time.perf_counter() - start, 2)}
        if all_view_poses is not None:
            seen = silhouette_iou(body, all_view_poses, seq.cameras[h], lambda t: masks(t)[h])
            result[str(h + 1)]["in_sample_mean_iou"] = fin(np.nanmean(seen)) if np.isfinite(seen).any() else None
        if progress:
            progress(h)
    means = [r["mean_iou"] for r in result.values() if r["mean_iou"] is not None]
    return {"views": result, "mean_iou": round(float(np.mean(means)), 4) if means else None}
