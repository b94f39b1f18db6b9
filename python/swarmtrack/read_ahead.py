"""The tracking loop's observations, read and extracted on a thread of their own.

A frame of the loop is: read the images (and masks) of frame t, extract the features, step the tracker,
then score and log the estimate in Python. On two cores the tracker's step keeps both busy, but the rest
runs on one thread. So a helper thread reads and extracts frame t + 1 while the loop scores and logs frame
t (the file reads, OpenCV's flips and thresholds and the extraction release the GIL). It starts when the
step has returned, not before: on two cores the step keeps both busy and its threads meet at spin barriers,
so work beside it only takes their cores, and the extraction, on the pool the step uses, would queue.
(Measured on this project's shared 2-core machine: reading, or reading and extracting on one thread of its
own, during the step as well was 3% and 8% faster in the median of 13 paired runs and slower in 4-5 of
them, which is within that machine's noise; docs/performance.md.)

Two Observations alternate: the tracker holds the one of frame t, the other is free once step t has set
its observation. Frames come out in order; an error raised reading or extracting a frame is raised by
`next` for that frame, not before. Results are identical to the loop without it.
"""
from __future__ import annotations

import threading


class ObservationPipeline:
    """Observations of frames start .. stop - 1 of seq, prepared one frame ahead.

        with ObservationPipeline(seq, start, stop) as pipe:
            for t in range(start, stop):
                obs = pipe.next()        # frame t's Observation (waits for it)
                est = tracker.step(obs)
                pipe.stepped()           # the tracker holds obs: frame t + 1 may be extracted now
                ...                      # score and log frame t

    options: the FeatureOptions (default: the defaults). `next` also returns the seconds the helper spent
    reading and extracting the frame, after the Observation.
    """

    def __init__(self, seq, start, stop, options=None):
        from swarmtrack._core import Observation
        self._seq, self._start, self._stop, self._options = seq, int(start), int(stop), options
        seq.feature_extractor(options)      # background models learned here, before the thread starts
        self._observations = [Observation(), Observation()]
        self._cond = threading.Condition()
        self._ready = {}            # frame -> (observation, seconds) or exception
        self._stepped = self._start - 1   # the last frame whose step has returned
        self._next = self._start
        self._closing = False
        self._thread = threading.Thread(target=self._work, name=f"observations {seq.name}", daemon=True)
        self._thread.start()

    def _work(self):
        import time
        for t in range(self._start, self._stop):
            try:
                with self._cond:    # frame t - 1's step has returned: the tracker holds frame t - 1's maps
                    self._cond.wait_for(lambda: self._closing or self._stepped >= t - 1)
                    if self._closing:
                        return
                t0 = time.perf_counter()
                # Sequence.observation reads through read_into into this thread's own buffers when it can.
                obs = self._seq.observation(t, self._options, out=self._observations[t % 2])
                item = (obs, time.perf_counter() - t0)
            except BaseException as exc:  # raised by next(), at this frame
                item = exc
            with self._cond:
                self._ready[t] = item
                self._cond.notify_all()
            if isinstance(item, BaseException):
                return

    def next(self):
        """(Observation of the next frame, seconds spent reading and extracting it)."""
        t = self._next
        if t >= self._stop:
            raise IndexError(f"ObservationPipeline: frames {self._start}..{self._stop - 1} are all out")
        if self._stepped < t - 1:
            raise RuntimeError("ObservationPipeline.next: call stepped() after each tracker step")
        with self._cond:
            self._cond.wait_for(lambda: t in self._ready)
            item = self._ready.pop(t)
        self._next += 1
        if isinstance(item, BaseException):
            raise item
        return item

    def stepped(self):
        """The tracker's step on the last frame has returned (it no longer reads the frame before)."""
        with self._cond:
            self._stepped = self._next - 1
            self._cond.notify_all()

    def close(self):
        with self._cond:
            self._closing = True
            self._cond.notify_all()
        self._thread.join()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
