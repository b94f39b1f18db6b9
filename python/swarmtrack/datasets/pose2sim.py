"""A Pose2Sim project folder (calibrated multi-camera video, nothing else) as a Sequence.

```
<project>/Config.toml                  optional (Pose2Sim's settings; not needed here)
<project>/calibration/Calib*.toml      Pose2Sim's calibration (datasets.pose2sim_toml), or
<project>/calibration/*.qca.txt        a Qualisys export (datasets.qualisys)
<project>/videos/cam01.mp4 ...         one video per camera (.mp4, .avi, .mov, .mkv), any size and orientation
```

Cameras and videos are paired by name (calibration camera `cam01` with `videos/cam01.mp4`), else in sorted
order when the counts agree. A video smaller than its calibration by a few pixels (a 1080-pixel video from a
1088-pixel sensor: the codec's crop of the right/bottom edge) keeps the calibration's intrinsics; a video
that is the calibration's size scaled uniformly gets them scaled.

What the folder lacks is estimated (each can be given instead): the working resolution (`scale`, default
`resolution.working_scale`), the foreground (`subject_masks.SubjectMasks`: a temporal background, the visual
hull, the subject's region), the shape (`shape=` a BodyShapeParameters.txt, else `subject_init` from the
hull's height) and the first pose (`initial_pose=` an InitialPose.txt, else `subject_init`'s global search).
The motion prior is the body model's motion std (as for Brown data without training poses).
"""
from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np

from swarmtrack.body import BodyModel, read_poses
from swarmtrack.camera import Camera
from swarmtrack.datasets.frame_store import FrameStore
from swarmtrack.datasets.motion_prior import MotionPrior
from swarmtrack.datasets.resolution import scale_camera, scaled_size, working_scale
from swarmtrack.datasets.sequence import Sequence
from swarmtrack.datasets.video import VideoFile
from swarmtrack.errors import FormatError
from swarmtrack.model_silhouette import model_silhouette

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".m4v")
CODEC_CROP_PX = 16       # a video at most this much smaller than its calibration is a cropped frame
# Edges only near the subject's silhouette: a real room is full of edges the model should not fit.
FEATURE_OPTIONS = {"mask_edges_with_silhouette": True, "mask_dilation_px": 8}
REFINE_MARGIN_MM = 150.0   # the first track's model, widened by this, hides the background


def _natural(name):
    return [int(p) if p.isdigit() else p.lower() for p in re.split(r"(\d+)", name)]


def calibration_files(root: Path) -> list:
    folder = root / "calibration"
    if not folder.is_dir():
        return []
    tomls = sorted(p for p in folder.glob("*.toml") if p.is_file())
    qcas = sorted(p for p in folder.iterdir() if p.is_file() and p.name.lower().endswith(".qca.txt"))
    return tomls + qcas


def video_files(root: Path) -> list:
    folder = root / "videos"
    if not folder.is_dir():
        return []
    return sorted((p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in VIDEO_SUFFIXES),
                  key=lambda p: _natural(p.stem))


def detect(path) -> bool:
    path = Path(path)
    return path.is_dir() and bool(calibration_files(path)) and bool(video_files(path))


def read_calibration(root: Path):
    """(NamedCameras, the file read): Pose2Sim's .toml when there is one, else the Qualisys .qca.txt."""
    files = calibration_files(root)
    if not files:
        raise FormatError(root / "calibration", "no calibration file (*.toml from Pose2Sim or *.qca.txt from "
                                                "Qualisys QTM)")
    path = files[0]
    if path.suffix.lower() == ".toml":
        from swarmtrack.datasets.pose2sim_toml import read_calibration_toml
        return read_calibration_toml(path), path
    from swarmtrack.datasets.qualisys import read_qca
    return read_qca(path), path


def pair_videos(cameras, videos, calibration_path):
    """[(NamedCamera, video path)] by name, else by sorted order."""
    by_stem = {p.stem.lower(): p for p in videos}
    if all(nc.name.lower() in by_stem for nc in cameras):
        return [(nc, by_stem[nc.name.lower()]) for nc in cameras]
    if len(cameras) == len(videos):
        ordered = sorted(cameras, key=lambda nc: _natural(nc.name))
        return list(zip(ordered, videos))
    raise FormatError(calibration_path, f"{len(cameras)} cameras ({', '.join(nc.name for nc in cameras)}) but "
                                        f"{len(videos)} videos ({', '.join(p.name for p in videos)}); name the videos "
                                        "after the cameras (cam01.mp4 for camera cam01)")


def fit_to_video(nc, width, height, video_path) -> Camera:
    """The camera of nc for frames of width x height (see the module's notes)."""
    cam, (cw, ch) = nc.camera, nc.size
    if (width, height) == (cw, ch):
        return cam.with_size(width, height)
    if 0 <= cw - width <= CODEC_CROP_PX and 0 <= ch - height <= CODEC_CROP_PX:
        return cam.with_size(width, height)
    if abs(width / cw - height / ch) < 2e-3:
        return scale_camera(cam.with_size(cw, ch), (width, height))
    raise FormatError(video_path, f"frames are {width} x {height}, camera {nc.name!r} was calibrated at {cw} x {ch}; "
                                  "neither the same size, a codec crop nor a uniform scaling of it")


def _read_option_file(path, what, reader):
    try:
        return reader(path)
    except FormatError:
        raise
    except (OSError, ValueError) as exc:
        raise FormatError(path, f"cannot read the {what}: {exc}") from None


def _keypoint_terms(keypoints) -> dict:
    """The LikelihoodOptions fields of the preset's keypoint term when there are keypoints, else none."""
    from swarmtrack.presets import preset_likelihood
    preset = preset_likelihood("default")
    return {k: preset[k] for k in ("keypoint_weight", "keypoint_sigma_px")} if keypoints is not None else {}


def _observation(fx, store, masks, t, keypoints):
    obs = fx.extract(store(t), masks(t))
    if keypoints is not None:
        obs.set_keypoints(keypoints(t))
    return obs


def _search_pose(root, body, cameras, store, masks, seed, start, headings=12, t=0, keypoints=None):
    """[(log-likelihood, pose)] of frame t's global search, best first (with the keypoint term when
    keypoints are given)."""
    import swarmtrack as st
    from swarmtrack import subject_init
    position = masks.position(t)
    if not np.all(np.isfinite(position)):
        raise ValueError(f"{root}: no subject found in frame {t}'s silhouettes; give the start pose with "
                         "--initial-pose FILE (for frame 0)")
    lik = st.Likelihood(body, cameras, st.LikelihoodOptions(**_keypoint_terms(keypoints)))
    lik.set_observation(_observation(_extractor(cameras), store, masks, t, keypoints))
    candidates, details = subject_init.search_initial_pose(lik, body, position[:2], seed=seed, headings=headings)
    start.setdefault("search", []).append(details)
    return candidates


def _extractor(cameras):
    import swarmtrack as st
    return st.FeatureExtractor([(c.width, c.height) for c in cameras], st.FeatureOptions(**FEATURE_OPTIONS))


def keypoints_available() -> bool:
    """Whether BlazePose can run here: its weights fetched (`swarmtrack fetch-models`) and ai-edge-litert
    installed (OpenCV cannot read the person detector)."""
    from swarmtrack import models
    return models.available() and models.backend() == "litert"


def _first_pass(body, cameras, store, masks, pose, n_frames, seed, keypoints=None):
    """({frame: mean pose}, mean best log-likelihood) of a quick APSOPF track of every frame (the default
    preset, half the budget; with the keypoint term when keypoints are given)."""
    import swarmtrack as st
    lik = st.Likelihood(body, cameras, st.LikelihoodOptions(**_keypoint_terms(keypoints)))
    tracker = st.make_tracker("apsopf", lik, MotionPrior.from_std(body.motion_std), seed=int(seed), budget=500)
    tracker.initialise(pose)
    fx = _extractor(cameras)
    poses, scores = {0: np.asarray(pose, dtype=float)}, []
    for t in range(1, n_frames):
        est = tracker.step(_observation(fx, store, masks, t, keypoints))
        poses[t] = np.asarray(est.mean_pose, dtype=float)
        scores.append(float(np.max(est.log_likelihoods)))
    return poses, float(np.mean(scores))


class WithPersonMasks:
    """The subject's masks with the landmark network's person masks added (their union). The network sees
    the subject's limbs that never move, such as a standing leg, which a temporal background takes for
    background; its masks never hold a bystander (swarmtrack.segmentation). Everything else (position,
    top, refine) is the subject masks'."""

    def __init__(self, subject, person):
        self.subject, self.person = subject, person

    def __call__(self, t):
        return [np.maximum(a, b) for a, b in zip(self.subject(t), self.person(t))]

    def __getattr__(self, name):
        return getattr(self.subject, name)


def load(path, scale=None, shape=None, initial_pose=None, background_frames=25, refine=True, seed=0, cache_mb=512,
         name=None, person_masks=False, keypoints=None) -> Sequence:
    """Open a Pose2Sim project folder (see the module's notes). scale: working-resolution factor (None: match
    the Brown data's pixel count); shape: a BodyShapeParameters.txt; initial_pose: an InitialPose.txt (its
    first pose starts the tracker); background_frames: frames sampled for the background model; refine: learn
    the background again around a first track's model; seed: of the first pose's search and the first track;
    cache_mb: memory for decoded frames; person_masks: add the landmark network's person masks to the
    foreground (WithPersonMasks; needs `swarmtrack fetch-models`, best with ai-edge-litert); keypoints: BlazePose's
    joints in every view as the likelihood's 2D keypoints (swarmtrack.joint_keypoints): True, False, or None for
    whenever the models and ai-edge-litert are there (`keypoints_available`)."""
    timings = {}
    t0 = time.perf_counter()
    root = Path(path)
    named, calib_path = read_calibration(root)
    videos = video_files(root)
    if not videos:
        raise FormatError(root / "videos", "no video files (.mp4, .avi, .mov, .mkv)")
    sources, cameras_full = [], []
    pairs = pair_videos(named, videos, calib_path)
    for nc, vpath in pairs:
        src = VideoFile(vpath)
        sources.append(src)
        cameras_full.append(fit_to_video(nc, src.width, src.height, vpath))
    n_frames = min(s.n_frames for s in sources)
    if n_frames < 1:
        raise FormatError(videos[0], "video has no frames")
    sizes = [(c.width, c.height) for c in cameras_full]
    if scale is None:
        scale = working_scale(sizes)
    scale = float(scale)
    if not 0 < scale <= 1:
        raise ValueError(f"scale: expected a factor in (0, 1], got {scale:g}")
    work_sizes = [scaled_size(s, scale) for s in sizes]
    cameras = [scale_camera(c, ws) for c, ws in zip(cameras_full, work_sizes)]
    store = FrameStore(sources, work_sizes, n_frames, cache_bytes=int(cache_mb * 2**20))
    timings["open_s"] = time.perf_counter() - t0

    from swarmtrack.subject_masks import SubjectMasks
    t0 = time.perf_counter()
    masks = SubjectMasks(cameras, store, n_frames, background_frames=background_frames)
    timings["foreground_setup_s"] = time.perf_counter() - t0
    timings.update({f"foreground_{k}": v for k, v in masks.timings.items()})
    joints = None
    if keypoints is None:
        keypoints = keypoints_available()
    elif keypoints and not keypoints_available():
        raise ValueError("keypoints: BlazePose needs its models (run `swarmtrack fetch-models`) and ai-edge-litert "
                         "(pip install 'swarmtrack[models]'); or track without --keypoints")
    if person_masks or keypoints:
        from swarmtrack.joint_keypoints import JointKeypoints
        from swarmtrack.keypoints import detect_keypoints
        from swarmtrack.segmentation import PersonMasks
        t0 = time.perf_counter()
        detected = detect_keypoints(store, cameras, n_frames=n_frames, keep_masks=bool(person_masks))
        timings["keypoints_s"] = time.perf_counter() - t0
        if person_masks:
            masks = WithPersonMasks(masks, PersonMasks.from_keypoints(detected, cameras))
        if keypoints:
            joints = JointKeypoints(detected, cameras)

    from swarmtrack import subject_init
    t0 = time.perf_counter()
    first = list(range(0, min(n_frames, 30), 3))
    if shape is not None:
        body = _read_option_file(shape, "shape", lambda p: BodyModel.from_brown_files(p))
        height = None
    else:
        height = subject_init.height_from_tops([masks.top(t) for t in first])
        body = subject_init.scaled_body(BodyModel.default(), height)
    start = {"shape": "given: " + str(shape) if shape is not None else "visual hull", "height_mm": height}
    given = _read_option_file(initial_pose, "initial pose", read_poses)[0] if initial_pose is not None else None
    candidates = None if given is not None else _search_pose(root, body, cameras, store, masks, seed, start,
                                                             keypoints=joints)
    pose = given if given is not None else candidates[0][1]
    timings["init_s"] = time.perf_counter() - t0

    if refine and n_frames > 1:
        # A first track over the whole sequence; the pixels its model leaves free give a cleaner background.
        # Without a given start, one from the best pose and one from the best facing the other way: the
        # wrong way round fits the following frames worse.
        t0 = time.perf_counter()
        from swarmtrack.subject_init import turned_away
        other = turned_away(candidates) if candidates else None
        starts = [pose] if other is None else [pose, other[1]]
        passes = [_first_pass(body, cameras, store, masks, p, n_frames, seed, joints) for p in starts]
        best = int(np.argmax([score for _, score in passes]))
        poses, pose = passes[best][0], starts[best]
        start["first_pass"] = [{"heading_deg": float(np.degrees(p[2])) % 360, "mean_loglik": score}
                               for p, (_, score) in zip(starts, passes)]
        centre = np.ascontiguousarray(body.joint_centres(pose)[:1])
        margin = [max(2, int(round(REFINE_MARGIN_MM * c.fx / float(np.asarray(c.p_in_cam(centre))[0, 2]))))
                  for c in cameras]
        masks.refine(lambda t: [model_silhouette(body, c, poses[t], dilate_px=m) for c, m in zip(cameras, margin)])
        timings["refine_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        if given is None:      # the first pose again on the cleaner masks, keeping the chosen heading
            pose = _search_pose(root, body, cameras, store, masks, seed, start, headings=[pose[2]],
                                keypoints=joints)[0][1]
        timings["init_s"] += time.perf_counter() - t0
    start["initial_pose"] = "given: " + str(initial_pose) if given is not None else "global search"

    def find_pose(t):  # a later start (--frames START:STOP): the same global search on frame t
        return _search_pose(root, body, cameras, store, masks, seed, {}, t=int(t), keypoints=joints)[0][1]

    return Sequence(name=name or root.name, cameras=cameras, body=body, n_frames=n_frames, frames=store,
                    masks=masks, motion_prior=MotionPrior.from_std(body.motion_std), initial_pose=pose,
                    find_pose=find_pose, keypoints=joints,
                    fps=sources[0].fps or 60.0,
                    metadata={"layout": "pose2sim", "path": str(root), "calibration": str(calib_path),
                              "camera_names": [nc.name for nc, _ in pairs],
                              "videos": [str(s.path) for s in sources], "video_sizes": sizes,
                              "working_sizes": work_sizes, "scale": scale, "timings": timings,
                              "person_masks": bool(person_masks),
                              "keypoints": None if joints is None else joints.summary(),
                              "start": start, "overlay_scale": 1.0},
                    feature_options=dict(FEATURE_OPTIONS))


def export(seq, folder, frames=None, calibration="qca", fps=None):
    """Write seq as a Pose2Sim project: videos/camNN.mp4 ('mp4v') of the given frames (default all) and
    calibration/Calib.qca.txt (or Calib.toml with calibration="toml"). Returns the folder."""
    import cv2

    from swarmtrack.datasets.named_camera import NamedCamera
    from swarmtrack.datasets.pose2sim_toml import write_calibration_toml
    from swarmtrack.datasets.qualisys import write_qca
    folder = Path(folder)
    indices = list(range(len(seq))) if frames is None else [int(t) for t in frames]
    named = [NamedCamera(f"cam{c + 1:02d}", cam, (cam.width, cam.height)) for c, cam in enumerate(seq.cameras)]
    if calibration == "qca":
        write_qca(folder / "calibration" / "Calib.qca.txt", named)
    elif calibration == "toml":
        write_calibration_toml(folder / "calibration" / "Calib.toml", named)
    else:
        raise ValueError(f"calibration: expected 'qca' or 'toml', got {calibration!r}")
    (folder / "videos").mkdir(parents=True, exist_ok=True)
    for c, nc in enumerate(named):
        path = folder / "videos" / f"{nc.name}.mp4"
        out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), float(fps or seq.fps), nc.size)
        if not out.isOpened():
            raise OSError(f"{path}: OpenCV cannot write MP4 ('mp4v') video here")
        try:
            for t in indices:
                img = seq.images(t)[c]
                out.write(cv2.cvtColor(img, cv2.COLOR_GRAY2BGR if img.ndim == 2 else cv2.COLOR_RGB2BGR))
        finally:
            out.release()
    return folder

