"""The benchmark behind `swarmtrack bench`: likelihood and tracker throughput on the default setting
(4 cameras, 644x488, default features and sampling, 1000 poses / 1000 evaluations per frame), the C++
core on 1 and 2 threads against the NumPy reference, medians over repeats, in one run; and each tracker's
own frames/s against `track_sequence`'s end to end from a Brown folder on disk (`end_to_end`).

The C++ side is timed through the Python module (batches of 1000 poses, GIL released; the binding
overhead is a few microseconds per batch); the standalone binary `swarmtrack_bench` is run too when it is
installed and its JSON is included under "binary".
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

from swarmtrack.presets import preset_likelihood, with_floor


def _median_seconds(fn, repeats):
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def binary_path():
    """The installed benchmark binary, or None."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "bin" / "swarmtrack_bench",):
        if candidate.exists() and os.access(candidate, os.X_OK):
            return candidate
    import swarmtrack._core as core  # editable installs keep the binary beside the compiled module
    beside = Path(core.__file__).resolve().parent / "bin" / "swarmtrack_bench"
    if beside.exists():
        return beside
    build = here.parents[1] / "build"
    found = sorted(build.glob("*/swarmtrack_bench")) if build.exists() else []
    return found[0] if found else None


def end_to_end(scene, body, prior, obs, frames, seed=0, preset="default", folder=None, rounds=3, threads=0):
    """Tracker-only against end-to-end frames/s on `threads` tracker threads (0: all cores), per tracker,
    from a Brown folder on disk. With a core the tracker leaves free, the loop reads and extracts the next
    frame beside the step (swarmtrack.read_ahead).

    The scene's frame is written `frames` times in the Brown layout (4 x 644x488 8-bit BMPs and their
    foreground masks, the silhouettes of `obs`). Tracker-only: the tracker's steps on the folder's frames
    already read and extracted (frames / the sum of the steps' seconds). End-to-end: `track_sequence` on
    the folder, as `swarmtrack track` runs it (reading, extraction, tracking, scoring, the resume log;
    no plots or exports): frames / the loop's wall time. The two alternate `rounds` times per tracker, so
    that a change in the machine's load moves both: the figures are medians over the rounds, the ratio
    the median of each round's ratio. Also the process's CPU time per frame of each (time.process_time:
    every thread, spinning included), which a busy machine moves less than wall time."""
    import tempfile

    import swarmtrack as st
    from swarmtrack.datasets import Sequence, brown
    from swarmtrack.tracking import track_sequence

    masks = [obs.silhouette_map(c) for c in range(len(scene.cameras))]
    seq = Sequence(name="bench", cameras=scene.cameras, body=body, n_frames=frames, frames=lambda t: scene.images,
                   masks=lambda t: masks, motion_prior=prior, initial_pose=scene.pose)
    out = {"frames": frames, "rounds": rounds, "threads": threads,
           "source": f"Brown folder on disk: {len(scene.cameras)} x "
                     f"{scene.cameras[0].width}x{scene.cameras[0].height} BMP frames and masks"}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(folder) if folder is not None else Path(tmp) / "brown"
        brown.export_brown(seq, root)
        disk = brown.load(root, motion_prior=prior)
        observations = [disk.observation(t) for t in range(frames)]
        options = st.LikelihoodOptions(**with_floor(preset_likelihood(preset), disk.body, disk.initial_pose),
                                       threads=threads)
        for name in ("pf", "apf", "psopf", "apsopf"):
            runs = []
            for r in range(rounds):
                lik = st.Likelihood(disk.body, disk.cameras, options)
                tracker = st.make_tracker(name, lik, prior, preset=preset, seed=seed)
                tracker.initialise(disk.initial_pose)
                cpu = time.process_time()
                steps = sum(tracker.step(o).seconds for o in observations)
                cpu_alone = time.process_time() - cpu
                cpu = time.process_time()
                run = track_sequence(disk, name, seed=seed, threads=threads, preset=preset,
                                     out_dir=Path(tmp) / f"{name}-{r}",
                                     progress=False, plots=False, exports=False)
                cpu_e2e = time.process_time() - cpu
                runs.append({"tracker_fps": frames / steps, "end_to_end_fps": frames / run["wall_seconds"],
                             "end_to_end_tracker_fps": run["tracker_fps"],
                             "tracker_over_end_to_end": run["wall_seconds"] / steps,
                             "tracker_cpu_ms_per_frame": 1e3 * cpu_alone / frames,
                             "end_to_end_cpu_ms_per_frame": 1e3 * cpu_e2e / frames})
            row = {key: float(np.median([x[key] for x in runs])) for key in runs[0]}
            row["ratios"] = [x["tracker_over_end_to_end"] for x in runs]
            out[name] = row
    return out


def run(repeats=15, poses=1000, frames=20, numpy_poses=200, seed=0, with_binary=True, progress=None,
        preset="default", end_to_end_frames=60, end_to_end_rounds=3):
    import swarmtrack as st
    from swarmtrack.reference.likelihood import log_likelihood
    from swarmtrack.reference.scene import Scene

    say = progress or (lambda msg: None)
    body = st.BodyModel.default()
    scene = Scene(body, seed=3, n_cameras=4, width=644, height=488, n_background=10)
    rng = np.random.default_rng(seed)
    q = np.clip(scene.pose + rng.normal(size=(poses, 31)) * body.motion_std * 2, body.lower, body.upper)
    tracker_likelihood = with_floor(preset_likelihood(preset), body, scene.pose)  # the trackers' likelihood
    result = {"machine": {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
                          "cpu_count": os.cpu_count(), "kernels": st._core.kernel_level()},
              "settings": {"cameras": 4, "image": "644x488", "poses": poses, "repeats": repeats, "preset": preset,
                           "likelihood": repr(st.LikelihoodOptions()),
                           "tracker_likelihood": repr(st.LikelihoodOptions(**tracker_likelihood)),
                           "features": repr(st.FeatureOptions())}}

    say("features")
    features, extractors = {}, {}
    learned = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras], threads=2)
    for c, bg in enumerate(scene.backgrounds):  # learned once, used by every timing below
        learned.learn_background(c, bg)
    for threads in (1, 2):
        fx = extractors[threads] = learned.views(range(len(scene.cameras)), threads=threads)
        features[threads] = _median_seconds(lambda: fx.extract(scene.images), repeats) * 1e3
        obs = fx.extract(scene.images)
    result["features_ms_per_frame"] = features[1]
    result["features_ms_per_frame_threads_2"] = features[2]

    say("likelihood")
    rates = {}
    for threads in (1, 2):
        lik = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(threads=threads))
        lik.set_observation(obs)
        rates[threads] = poses / _median_seconds(lambda: lik.evaluate(q), repeats)
    maps = [obs.edge_map(c) for c in range(4)], [obs.silhouette_map(c) for c in range(4)]
    qn = q[:numpy_poses]
    numpy_rate = numpy_poses / _median_seconds(lambda: log_likelihood(qn, body, scene.cameras, *maps),
                                               max(3, repeats // 5))
    terms = lik.terms(scene.pose)
    # The preset's likelihood (the trackers'), against the paper's on one thread, alternating repeat by
    # repeat so that the machine's load moves both alike.
    paper, tracked = (st.Likelihood(body, scene.cameras, st.LikelihoodOptions(**kw, threads=1))
                      for kw in ({}, tracker_likelihood))
    paper.set_observation(obs), tracked.set_observation(obs)
    seconds = {"paper": [], "preset": []}
    for _ in range(repeats + 1):
        for name, one in (("paper", paper), ("preset", tracked)):
            t = time.perf_counter()
            one.evaluate(q)
            seconds[name].append(time.perf_counter() - t)
    paper_s, preset_s = (float(np.median(seconds[k][1:])) for k in ("paper", "preset"))  # first: warm-up
    result["likelihood"] = {
        "cpp_threads_1_evals_per_s": rates[1], "cpp_threads_2_evals_per_s": rates[2], "numpy_evals_per_s": numpy_rate,
        "cpp_over_numpy_threads_1": rates[1] / numpy_rate, "threads_2_over_1": rates[2] / rates[1],
        "us_per_evaluation_per_core": 1e6 / rates[1],
        "preset_us_per_evaluation_per_core": 1e6 * preset_s / poses, "preset_over_paper": preset_s / paper_s,
        "samples_per_evaluation": float(terms[:, 2].sum() + terms[:, 3].sum())}

    say("trackers")
    prior = st.datasets.MotionPrior(np.maximum(2 * body.motion_std, 1e-4), body.motion_std)
    trackers = {}
    for name in ("pf", "apf", "psopf", "apsopf"):
        row = {}
        for threads in (1, 2):
            fx = extractors[threads]
            lik = st.Likelihood(body, scene.cameras, st.LikelihoodOptions(**tracker_likelihood, threads=threads))
            tracker = st.make_tracker(name, lik, prior, preset=preset, seed=seed)
            tracker.initialise(scene.pose)
            per_frame, outside, iterations = [], [], []
            recycled = [st.Observation(), st.Observation()]  # alternate: the tracker holds the last one
            for f in range(frames):
                t = time.perf_counter()
                # images in memory -> features -> search
                est = tracker.step(fx.extract(scene.images, out=recycled[f % 2]))
                dt = time.perf_counter() - t
                per_frame.append(dt)
                outside.append((est.seconds - est.likelihood_seconds) / dt)
                iterations.append(est.iterations)
            # Medians over the frames, as for the other figures: a thread descheduled in one frame of
            # a short run would move a ratio of totals by a point or more.
            row[f"fps_threads_{threads}"] = 1.0 / float(np.median(per_frame))
            row[f"search_overhead_threads_{threads}"] = float(np.median(outside))
        row["iterations_mean"] = float(np.mean(iterations))
        trackers[name] = row
    result["trackers"] = trackers

    if end_to_end_frames:
        say("end to end")
        result["end_to_end"] = end_to_end(scene, body, prior, obs, end_to_end_frames, seed, preset,
                                          rounds=end_to_end_rounds)
        say("end to end, one tracker thread")
        result["end_to_end_one_thread"] = end_to_end(scene, body, prior, obs, end_to_end_frames, seed, preset,
                                                     rounds=end_to_end_rounds, threads=1)

    binary = binary_path() if with_binary else None
    if binary is not None:
        say(f"binary {binary}")
        out = subprocess.run([str(binary), "--repeats", str(repeats)], capture_output=True, text=True, check=True)
        result["binary"] = json.loads(out.stdout)
        result["binary"]["path"] = str(binary)
    return result
