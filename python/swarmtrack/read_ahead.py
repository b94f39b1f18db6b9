"""The tracking loop's observations, read and extracted on a thread of their own.

A frame of the loop is: read the images (and masks) of frame t, extract the features, step the tracker,
then score and log the estimate in Python. On two cores the tracker's step keeps both busy, but the rest
runs on one thread. So a helper thread reads and extracts frame t + 1 while the loop scores and logs frame
t (the file reads, OpenCV's flips and thresholds and the extraction release the GIL). It starts at
`stepped()`. The tracking loop calls that when the step has returned if the step keeps every core busy
(its threads meet at spin barriers, so work beside it only takes their cores: reading, or reading and
extracting on one thread of its own, during the step as well was 3% and 8% faster in the median of 13
paired runs on this project's 2-core machine, and slower in 4-5 of them; docs/performance.md), and just
before the step if the tracker leaves a core free, so that the next frame is read beside the step.

Two Observations alternate: the tracker holds the one of frame t, the other (frame t - 1's) is free once
step t is handed frame t, as the step reads nothing older. Frames come out in order; an error raised
reading or extracting a frame is raised by `next` for that frame, not before. Results are identical to
the loop without it.

A sequence of BMP files (`Sequence.frame_files`: the Brown layout) is read by the core instead
(`_core.FrameReader`): a C++ thread that starts frame t + 1 the moment `stepped` is called, where a Python
thread would first wait for the interpreter lock the loop holds while it scores, and reads each camera's
files straight into the maps' memory, on the pool (a task per file, then per camera). A frame with a file
the core's reader does not take is read by `next` the general way (`Sequence.general_observation`), which
says what is wrong with it.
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
        from swarmtrack._core import FrameReader, Observation
        self._seq, self._start, self._stop, self._options = seq, int(start), int(stop), options
        fx = seq.feature_extractor(options)      # background models learned here, before the thread starts
        self._stepped = self._start - 1   # the last frame whose step has returned
        self._next = self._start
        self._reader = self._thread = None
        files = [seq.frame_files(t) for t in range(self._start, self._stop)] if seq.frame_files else []
        if files and len({f[2] for f in files}) == 1:     # one mask threshold (a source's own rule)
            masks = None if files[0][1] is None else [f[1] for f in files]
            self._reader = FrameReader(fx, [f[0] for f in files], masks, files[0][2])
            return
        self._observations = [Observation(), Observation()]
        self._cond = threading.Condition()
        self._ready = {}            # frame -> (observation, seconds) or exception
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
        if self._reader is not None:
            obs, refused, seconds = self._reader.next()
            self._next += 1
            if refused is not None:       # a file the core does not take: read it here, the general way
                import time
                t0 = time.perf_counter()
                obs = self._seq.general_observation(t, self._options, out=obs)   # keypoints included
                seconds += time.perf_counter() - t0
            else:
                obs = self._seq.with_keypoints(t, obs)
            return obs, seconds
        with self._cond:
            self._cond.wait_for(lambda: t in self._ready)
            item = self._ready.pop(t)
        self._next += 1
        if isinstance(item, BaseException):
            raise item
        return item

    def stepped(self):
        """The tracker has the last frame (after its step, or just before it: the step reads nothing older), so
        the next frame may be read into the buffers of the one before."""
        if self._reader is not None:
            self._stepped = self._next - 1
            self._reader.stepped()
            return
        with self._cond:
            self._stepped = self._next - 1
            self._cond.notify_all()

    def close(self):
        if self._reader is not None:
            self._reader.close()
            return
        with self._cond:
            self._closing = True
            self._cond.notify_all()
        self._thread.join()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
