"""Evidence without ground truth for a tracked recording (docs/evidence.md): the held-out-view IoU of each
camera (the track made without that camera, its model drawn there and compared with the view's
foreground) and, when the learned models are at hand, the distance of our joints to a keypoint peer
triangulated over the views. `swarmtrack track --evidence` writes both into result.json."""
from __future__ import annotations

import functools
import time

import numpy as np


def foreground(seq):
    """t -> the views' foreground masks: the sequence's own, else the silhouettes the likelihood sees."""
    if seq.masks is not None:
        return seq.masks

    @functools.lru_cache(maxsize=256)       # each held-out view asks for every frame, twice
    def masks(t):
        obs = seq.observation(t)
        return [np.asarray(obs.silhouette_map(c)) >= 128 for c in range(len(seq.cameras))]
    return masks


def keypoint_peer_or_reason(seq, body, poses) -> dict:
    """The keypoint peer (swarmtrack.keypoints.keypoint_peer), or {"skipped": why} without the models."""
    from swarmtrack import keypoints, models
    if models.backend() != "litert" or not models.available():
        return {"skipped": "needs the models (swarmtrack fetch-models) and ai-edge-litert "
                           "(pip install 'swarmtrack[models]')"}
    # Frames read one at a time (a list of every frame would hold the whole recording), no masks kept.
    return keypoints.keypoint_peer(seq.images, seq.cameras, body, poses, n_frames=len(seq), keep_masks=False)


def gather(seq, poses, track_fn, keypoints=True, progress=None) -> dict:
    """{"held_out_view": ..., "keypoint_peer": ..., "seconds": ...} for poses (len(seq), 31) tracked with
    every camera; track_fn(sub_sequence) -> (len(seq), 31) tracks a sequence with fewer cameras."""
    from swarmtrack.heldout_view import held_out_views
    start = time.perf_counter()
    poses = np.asarray(poses, dtype=float)
    out = {}
    if len(seq.cameras) >= 3:
        out["held_out_view"] = held_out_views(seq, track_fn, masks=foreground(seq), body=seq.body,
                                              all_view_poses=poses, progress=progress)
    else:
        out["held_out_view"] = {"skipped": f"needs at least 3 cameras, the sequence has {len(seq.cameras)}"}
    out["keypoint_peer"] = keypoint_peer_or_reason(seq, seq.body, poses) if keypoints else {"skipped": "not asked"}
    if seq.keypoints is not None and "distance" in out["keypoint_peer"]:
        # The track saw the same detector's joints (its keypoint term): the peer is not independent of it.
        out["keypoint_peer"]["independent"] = False
    out["seconds"] = round(time.perf_counter() - start, 2)
    return out


def summary(evidence) -> str:
    """One line for the terminal."""
    parts = []
    views = evidence.get("held_out_view", {}).get("views")
    if views:
        parts.append("held-out-view IoU " + ", ".join(f"cam {v} {r['mean_iou']}" for v, r in views.items()))
    peer = evidence.get("keypoint_peer", {})
    if "distance" in peer:
        parts.append(f"keypoint peer {peer['distance'].get('mean_mm')} mm"
                     + (" (not independent: the track used its keypoints)" if peer.get("independent") is False else ""))
    elif "skipped" in peer:
        parts.append(f"keypoint peer skipped ({peer['skipped']})")
    return "; ".join(parts)
