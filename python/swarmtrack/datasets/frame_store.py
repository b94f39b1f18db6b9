"""Frames of several videos at the working resolution, read lazily and kept while they fit a memory budget.

Videos decode fastest in order (a seek decodes from the last key frame), and a run reads every frame several
times (background model, tracking, overlay), so each decoded and resized frame is kept until `cache_bytes` is
used up; beyond that frames are decoded again when asked for (the 100-frame Pose2Sim demo at its working
resolution takes 380 MB). A frame a little ahead of where the videos are is reached by reading forward, and
the frames passed on the way are kept too.
"""
from __future__ import annotations

import threading

import numpy as np

from swarmtrack.datasets.resolution import resize

READ_AHEAD = 60


class FrameStore:
    """frames(t) -> [RGB uint8 (h, w, 3) per view] at the working sizes; sources: objects with frame(i)."""

    def __init__(self, sources, sizes, n_frames, cache_bytes=512 * 2**20):
        self.sources = list(sources)
        self.sizes = [tuple(int(v) for v in s) for s in sizes]
        self.n_frames = int(n_frames)
        self.cache_bytes = int(cache_bytes)
        self._cache = {}
        self._used = 0
        self._lock = threading.Lock()

    def _decode(self, t):
        views = [np.ascontiguousarray(resize(src.frame(t), size)) for src, size in zip(self.sources, self.sizes)]
        nbytes = sum(v.nbytes for v in views)
        with self._lock:
            if t not in self._cache and self._used + nbytes <= self.cache_bytes:
                for v in views:
                    v.setflags(write=False)
                self._cache[t] = views
                self._used += nbytes
        return views

    def frame(self, t):
        with self._lock:
            hit = self._cache.get(t)
        if hit is not None:
            return list(hit)
        # Read forward rather than seek when every video is a little behind t (READ_AHEAD frames at most).
        behind = [t - getattr(src, "next_index", t) for src in self.sources]
        if all(0 < b <= READ_AHEAD for b in behind) and len(set(behind)) == 1:
            for k in range(t - behind[0], t):
                self._decode(k)
        return list(self._decode(t))

    __call__ = frame
