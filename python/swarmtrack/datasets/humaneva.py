"""HumanEva-I / HumanEva-II as a Sequence, and results in the HumanEva online-evaluation XML form.

`load(root, subject=, action=, trial=, cameras=, partition=)` picks one trial of a HumanEva root (see
`humaneva_index` for the layout), synchronises its cameras and mocap by the official rule (`humaneva_sync`),
and attaches the ground truth (15 markers and 20 endpoints per frame, from `mocap`). Sequence index t is
dataset frame `frame_numbers[t]` (the official 1-based F); frames 1-5 are skipped unless asked for.

XML written by `write_results_xml` (the schema of the official exportXML.m):
```
<SEQUENCE DatasetName="HumanEvaI" DatasetBasePath="../" SubjectName="S1" ActionType="Walking" Trial="2"
          FrameStart="6" FrameEnd="1004" Partition="Test">
  <Camera>N/A</Camera>                      (a camera name for 2D results; N/A for 3D)
  <Frame>
    <Number>6</Number>                      (dataset frame F)
    <Pose>
      <Joint><Name>torsoProximal</Name><Enabled>1</Enabled><X>..</X><Y>..</Y><Z>..</Z></Joint>
      ... the 20 endpoints of evaluation.ENDPOINT_NAMES, in that order, mm, printf %f
    </Pose>
    <Error>N/A</Error>                      (the official error in mm when the truth was supplied)
  </Frame> ...
</SEQUENCE>
```
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from swarmtrack.body import BodyModel
from swarmtrack.camera import Camera
from swarmtrack.datasets import humaneva_index as index
from swarmtrack.datasets.humaneva_index import FIRST_USABLE_FRAME, child
from swarmtrack.datasets.humaneva_sync import merge, read_ofs
from swarmtrack.datasets.mocap import HEAD_LENGTH_MM, read_mocap
from swarmtrack.datasets.mocap import endpoints as mocap_endpoints
from swarmtrack.datasets.motion_prior import MotionPrior
from swarmtrack.datasets.sequence import GroundTruth, Sequence
from swarmtrack.datasets.video import open_frames
from swarmtrack.errors import FormatError
from swarmtrack.evaluation import ENDPOINT_NAMES, body_endpoints, markers_from_endpoints, official_error
from swarmtrack.textfiles import read_xml

detect = index.detect


def _is_grey(camera: str) -> bool:
    return camera.upper().startswith("BW")


def _choose_trial(root, subject, action, trial, partition):
    found = index.trials(root, subject=None)
    def match(t):
        return ((subject is None or t.subject.lower() == subject.lower()) and
                (action is None or t.action.lower() == action.lower()) and (trial is None or t.trial == int(trial)))
    candidates = [t for t in found if match(t)]
    rows = index.partitions(partition, subject, action, trial) if partition is not None else []
    if partition is not None:
        if partition.lower() not in [p.lower() for p in index.PARTITION_NAMES]:
            raise ValueError(f"unknown partition {partition!r} (expected one of {', '.join(index.PARTITION_NAMES)})")
        keys = {(r[1].lower(), r[2].lower(), r[3]) for r in rows}
        candidates = [t for t in candidates if (t.subject.lower(), t.action.lower(), t.trial) in keys]
    if not candidates:
        wanted = ", ".join(f"{k}={v}" for k, v in (("subject", subject), ("action", action), ("trial", trial),
                                                     ("partition", partition)) if v is not None) or "any"
        have = ", ".join(f"{t.subject}/{t.action}_{t.trial}" for t in found[:12]) or "none"
        raise FormatError(root, f"no HumanEva trial matching {wanted} (trials found: {have})")
    if partition is None and len(candidates) > 1:
        # Prefer an official validation trial, so `swarmtrack track ROOT` does the usual thing.
        validate = {(r[1].lower(), r[2].lower(), r[3]) for r in index.partitions("Validate")}
        preferred = [t for t in candidates if (t.subject.lower(), t.action.lower(), t.trial) in validate]
        candidates = preferred or candidates
    chosen = candidates[0]
    row = None
    if partition is not None:
        row = next(r for r in rows if (r[1].lower(), r[2].lower(), r[3]) ==
                   (chosen.subject.lower(), chosen.action.lower(), chosen.trial))
    return chosen, row


def _background_source(root, subject_dir, camera):
    """The background video (or image folder) of a camera: Background/Background_<n>_(<cam>)[.avi]."""
    pattern = re.compile(rf"^Background(_\d+)?_\({re.escape(camera)}\)(\.avi)?$", re.IGNORECASE)
    for base in (subject_dir, root):
        folder = child(base, "Background")
        if folder is None:
            continue
        for p in sorted(folder.iterdir()):
            if pattern.match(p.name) and (p.is_dir() or p.suffix.lower() == ".avi"):
                return p
    return None


def coarse_initial_pose(body, markers) -> np.ndarray:
    """Standing pose at the truth's pelvis, turned to its hip line (a root-only start for the trackers)."""
    q = body.default_pose()
    q[3:6] = markers[1]                                     # pelvis marker = pelvis position
    d = markers[8] - markers[11]                            # left hip - right hip; +y when facing +x
    q[2] = np.arctan2(-d[0], d[1])
    return q


def load(root, subject=None, action=None, trial=None, cameras=None, partition=None, frames=None, body=None,
         motion_prior=None, head_length_mm=HEAD_LENGTH_MM, max_background_frames=50) -> Sequence:
    """One HumanEva trial as a Sequence.

    cameras: names (e.g. ["C1", "C2", "C3"]); default every camera with a video and an .ofs.
    partition: "Train", "Validate" or "Test": the official frame range (and trial, when not given).
    frames: (first, last) dataset frames, inclusive, overriding the partition's range.
    """
    root = Path(root)
    if not detect(root):
        raise FormatError(root, "not a HumanEva root (expected S1/Image_Data/..., S2/...)")
    tr, row = _choose_trial(root, subject, action, trial, partition)
    sdir = child(root, tr.subject)
    tag = f"{tr.action}_{tr.trial}"

    # Synchronisation over every camera of the sequence, with or without video, as the official code (its
    # frame numbers depend on all of them); a missing .ofs disables that camera.
    sync_dir = child(sdir, "Sync_Data")
    all_cams = set(tr.cameras)
    if sync_dir is not None:
        ofs_re = re.compile(rf"^{re.escape(tag)}_\((?P<cam>[A-Za-z]+\d+)\)\.ofs$", re.IGNORECASE)
        all_cams |= {index.canonical_camera(m.group("cam")) for p in sync_dir.iterdir() if (m := ofs_re.match(p.name))}
    all_cams = sorted(all_cams, key=index.camera_sort_key)
    ofs_files = {c: (child(sync_dir, f"{tag}_({c}).ofs") if sync_dir is not None else None) for c in all_cams}
    sync = merge([(c, read_ofs(ofs_files[c]) if ofs_files[c] is not None else None) for c in all_cams])
    if cameras is None:
        names = [c for c in tr.cameras if c in sync.start]     # enabled and with a video
    else:
        names = [index.canonical_camera(c) for c in cameras]
        for c in names:
            if c not in tr.videos:
                raise FormatError(child(sdir, "Image_Data") / f"{tag}_({c}).avi",
                                  "file not found (no video or image folder for this camera)")
            if c not in sync.start:
                raise FormatError((sync_dir or sdir / "Sync_Data") / f"{tag}_({c}).ofs",
                                  "file not found (a camera without an .ofs cannot be synchronised)")

    calib = child(sdir, "Calibration_Data")
    sources, cams = [], []
    for c in names:
        src = open_frames(tr.videos[c], grey=_is_grey(c))
        cal = child(calib, f"{c}.cal") if calib is not None else None
        if cal is None:
            raise FormatError((calib or sdir / "Calibration_Data") / f"{c}.cal", "file not found (camera calibration)")
        cams.append(Camera.from_cal(cal, width=src.width, height=src.height))
        sources.append(src)

    if frames is not None:
        first, last = int(frames[0]), int(frames[1])
    elif row is not None:
        first, last = row[4], row[5]
    else:
        first = FIRST_USABLE_FRAME
        last = min(src.n_frames - sync.start[c] + 1 for c, src in zip(names, sources))
    if last < first:
        raise FormatError(tr.videos[names[0]], f"no usable frames: dataset frames {first}..{last}")
    for c, src in zip(names, sources):        # a truncated video fails here, not in the middle of tracking
        try:
            src.check_readable(int(sync.video_frame(c, last)) - 1)
        except FormatError as exc:
            need = f" (partition {row[6]} needs dataset frames up to {last})" if row is not None else ""
            raise FormatError(exc.path, exc.problem + need) from None
    F = np.arange(first, last + 1)

    body = body or BodyModel.default()
    ground_truth, initial_pose, mocap_path = None, None, None
    mocap_dir = child(sdir, "Mocap_Data")
    for suffix in (".mat", ".c3d"):      # the .mat cache first, as the official code
        p = child(mocap_dir, tag + suffix) if mocap_dir is not None else None
        if p is not None:
            mocap_path = p
            break
    if mocap_path is not None:
        mocap = read_mocap(mocap_path)
        ends, valid = mocap_endpoints(mocap, sync.mocap_position(F), head_length_mm)
        ground_truth = GroundTruth(markers=markers_from_endpoints(ends), valid=valid, endpoints=ends)
        if valid.any():
            initial_pose = coarse_initial_pose(body, ground_truth.markers[np.argmax(valid)])

    def read_frames(t):
        return [src.frame(int(sync.video_frame(c, F[t])) - 1) for c, src in zip(names, sources)]

    bg_cache = {}

    def backgrounds(ci):
        if ci not in bg_cache:
            path = _background_source(root, sdir, names[ci])
            if path is None:
                raise FormatError(root / "Background" / f"Background_1_({names[ci]}).avi",
                                  "file not found (background frames of this camera)")
            src = open_frames(path, grey=_is_grey(names[ci]))
            n = max(1, min(src.n_frames, max_background_frames))
            bg_cache[ci] = np.stack([src.frame(k) for k in range(n)])
        return bg_cache[ci]

    has_bg = all(_background_source(root, sdir, c) is not None for c in names)
    dataset = "HumanEvaII" if any(c == "C4" for c in names) or (row is not None and row[0] == "HumanEvaII") \
        else "HumanEvaI"
    metadata = {"layout": "humaneva", "path": str(root), "DatasetName": dataset, "DatasetBasePath": "../",
                "SubjectName": tr.subject, "ActionType": tr.action, "Trial": str(tr.trial),
                "FrameStart": int(first), "FrameEnd": int(last), "Partition": row[6] if row else "All",
                "camera_names": names, "disabled_cameras": [c for c in all_cams if c not in sync.start],
                "sync": {"start": sync.start, "mocap_start": sync.mocap_start, "mocap_step": sync.mocap_step},
                "mocap": str(mocap_path) if mocap_path else None}
    return Sequence(name=f"{tr.subject}_{tag}", cameras=cams, body=body, n_frames=len(F), frames=read_frames,
                    backgrounds=backgrounds if has_bg else None, ground_truth=ground_truth,
                    motion_prior=motion_prior or MotionPrior.from_std(body.motion_std), initial_pose=initial_pose,
                    fps=60.0, frame_numbers=F, metadata=metadata)


# --- results in the online-evaluation XML form ---------------------------------------------------------------

SEQUENCE_ATTRIBUTES = ("DatasetName", "DatasetBasePath", "SubjectName", "ActionType", "Trial", "FrameStart",
                       "FrameEnd", "Partition")


def write_results_xml(path, endpoints, frame_numbers, info, camera="N/A", true_endpoints=None, enabled=None):
    """Write (T, 20, 3) endpoints (mm) for dataset frames frame_numbers. info: the SEQUENCE attributes (see
    SEQUENCE_ATTRIBUTES; e.g. a HumanEva Sequence's metadata). enabled: (T, 20) bool, default all."""
    ends = np.asarray(endpoints, dtype=float)
    frame_numbers = np.asarray(frame_numbers).astype(int)
    if ends.ndim != 3 or ends.shape[1:] != (20, 3) or len(ends) != len(frame_numbers):
        raise ValueError(f"endpoints: expected ({len(frame_numbers)}, 20, 3), got {ends.shape}")
    enabled = np.ones(ends.shape[:2], dtype=bool) if enabled is None else np.asarray(enabled, dtype=bool)
    errors = official_error(ends, true_endpoints) if true_endpoints is not None else None
    root = ET.Element("SEQUENCE", {k: str(info.get(k, "N/A")) for k in SEQUENCE_ATTRIBUTES})
    ET.SubElement(root, "Camera").text = camera or "N/A"
    for t, number in enumerate(frame_numbers):
        frame = ET.SubElement(root, "Frame")
        ET.SubElement(frame, "Number").text = f"{number:d}"
        pose = ET.SubElement(frame, "Pose")
        for j, name in enumerate(ENDPOINT_NAMES):
            joint = ET.SubElement(pose, "Joint")
            ET.SubElement(joint, "Name").text = name
            ET.SubElement(joint, "Enabled").text = "1" if enabled[t, j] else "0"
            for axis, v in zip("XYZ", ends[t, j]):
                ET.SubElement(joint, axis).text = f"{v:f}"
        err = None if errors is None or not np.isfinite(errors[t]) else errors[t]
        ET.SubElement(frame, "Error").text = "N/A" if err is None else f"{err:f}"
    ET.indent(root)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def export_results(path, sequence: Sequence, poses, body=None, camera="N/A"):
    """A tracker's poses (T, 31) on a HumanEva Sequence -> the XML, with the error column when truth is known."""
    body = body or sequence.body
    poses = np.asarray(poses, dtype=float)
    if len(poses) != len(sequence):
        raise ValueError(f"{len(poses)} poses for a sequence of {len(sequence)} frames")
    gt = sequence.ground_truth
    write_results_xml(path, body_endpoints(body, poses), sequence.frame_numbers, sequence.metadata, camera,
                      true_endpoints=gt.endpoints if gt is not None else None)


def read_results_xml(path):
    """-> dict(attributes, camera, frames (T,), endpoints (T, 20, 3), enabled (T, 20), errors (T,) NaN for N/A)."""
    path = Path(path)
    root = read_xml(path, "a HumanEva result file")
    if root.tag != "SEQUENCE":
        raise FormatError(path, f"root element is <{root.tag}>, expected <SEQUENCE>")
    numbers, ends, enabled, errors = [], [], [], []
    try:
        for frame in root.findall("Frame"):
            numbers.append(int(frame.findtext("Number")))
            joints = {j.findtext("Name"): j for j in frame.find("Pose").findall("Joint")}
            missing = [n for n in ENDPOINT_NAMES if n not in joints]
            if missing:
                raise FormatError(path, f"frame {numbers[-1]}: joints missing: {', '.join(missing)}")
            ends.append([[float(joints[n].findtext(a)) for a in "XYZ"] for n in ENDPOINT_NAMES])
            enabled.append([joints[n].findtext("Enabled").strip() == "1" for n in ENDPOINT_NAMES])
            e = (frame.findtext("Error") or "N/A").strip()
            errors.append(float("nan") if e == "N/A" else float(e))
    except (TypeError, ValueError, AttributeError) as exc:
        raise FormatError(path, f"malformed frame: {exc}") from None
    return {"attributes": dict(root.attrib), "camera": root.findtext("Camera"), "frames": np.array(numbers),
            "endpoints": np.array(ends).reshape(-1, 20, 3), "enabled": np.array(enabled).reshape(-1, 20),
            "errors": np.array(errors)}
