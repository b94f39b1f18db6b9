"""`check_dataset`: what `swarmtrack track` would find in a data set, and what would stop it.

The set is opened as `track` opens it (`dataspec.open_dataset`, the same loaders), then every frame, mask
and background frame is read, and the cameras, the body model, the start pose and the ground truth are
looked at. The report is a dict (JSON-ready); `problems` lists what stops tracking, one line each, naming
the file where there is one; `warnings` what may hurt it. `trackable` is true when there are no problems.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from swarmtrack.errors import FormatError

_FRAME_FILES = {"brown": re.compile(r"^image(\d{4})\.bmp$", re.IGNORECASE), "ours": re.compile(r"^(\d{6})\.png$")}


def _frame_folders(seq, spec):
    """{folder name: folder} of the per-camera image folders of a Brown or our layout (else {})."""
    layout = seq.metadata.get("layout") if seq.metadata.get("layout") == "brown" else None
    root = Path(spec)
    if layout is None and (root / "sequence.json").is_file():
        layout = "ours"
    folders = {}
    for c in range(len(seq.cameras)):
        if layout == "brown":
            for name in (seq.metadata["camera_names"][c], f"FG{c + 1}"):
                folders.update({p.name: p for p in root.iterdir() if p.name.lower() == name.lower()})
        elif layout == "ours":
            for kind in ("images", "silhouettes"):
                if (root / kind / f"cam{c + 1}").is_dir():
                    folders[f"{kind}/cam{c + 1}"] = root / kind / f"cam{c + 1}"
    return layout, folders


def _frame_counts(layout, folders):
    """{folder: {"frames": count, "gaps": [missing numbers]}}."""
    out = {}
    for name, folder in folders.items():
        numbers = sorted(int(m.group(1)) for p in folder.iterdir() if (m := _FRAME_FILES[layout].match(p.name)))
        gaps = sorted(set(range(numbers[-1] + 1)) - set(numbers)) if numbers else []
        out[name] = {"frames": len(numbers), "gaps": gaps}
    return out


def _camera(cam, index, pelvis):
    uv, front = cam.project(pelvis[None])
    u, v = uv[0]
    inside = bool(front[0] and 0 <= u < cam.width and 0 <= v < cam.height)
    return {"camera": index + 1, "width": cam.width, "height": cam.height, "focal_px": [cam.fx, cam.fy],
            "centre_px": [cam.cx, cam.cy], "pelvis_px": [float(u), float(v)] if front[0] else None,
            "pelvis_inside": inside}


def _scan(seq, problems):
    """Read every frame, mask and background frame; one problem per unreadable or mis-sized file."""
    seen = set()

    def note(exc):
        if str(exc) not in seen:
            seen.add(str(exc))
            problems.append(str(exc))

    def sized(images, what):
        for c, (img, cam) in enumerate(zip(images, seq.cameras)):
            if img is not None and (img.shape[1], img.shape[0]) != (cam.width, cam.height):
                note(f"{what}, camera {c + 1}: image is {img.shape[1]} x {img.shape[0]}, the camera is "
                     f"{cam.width} x {cam.height}")
    readable = 0
    for t in range(len(seq)):
        try:
            sized(seq.images(t), f"frame {t}")
            if seq.masks is not None:
                sized(seq.foreground_masks(t), f"mask {t}")
            readable += 1
        except (FormatError, ValueError) as exc:
            note(exc)
    backgrounds = None
    if seq.masks is None and seq.backgrounds is not None:
        backgrounds = []
        for c in range(len(seq.cameras)):
            try:
                stack = seq.background_images(c)
                sized(list(stack), f"background frames of camera {c + 1}")
                backgrounds.append(len(stack))
            except (FormatError, ValueError) as exc:
                note(exc)
                backgrounds.append(0)
    return readable, backgrounds


def _ground_truth(seq):
    gt = seq.ground_truth
    if gt is None:
        return None
    out = {"frames": len(gt.markers), "frames_with_all_markers": int(np.sum(gt.valid)), "poses": gt.poses is not None}
    if gt.poses is not None:
        poses = np.asarray(gt.poses, dtype=float)
        out["out_of_limits"] = int(np.sum(~seq.body.within_limits(poses)))
        out["self_intersecting"] = int(np.sum(seq.body.self_intersecting(poses)))
    return out


def check_dataset(spec, load_options=None) -> dict:
    """The report on the data set spec (a path or synthetic[:...]), as `track` would open it."""
    from swarmtrack import dataspec
    from swarmtrack.hard_prior import diagnose
    from swarmtrack.tracking import initial_pose

    report = {"dataset": str(spec), "problems": [], "warnings": []}
    problems, warnings = report["problems"], report["warnings"]
    try:
        seq = dataspec.open_dataset(spec, load_options)
    except (FormatError, ValueError, FileNotFoundError) as exc:
        problems.append(str(exc))
        report["trackable"] = False
        return report
    body = seq.body
    layout, folders = (None, {}) if dataspec.is_synthetic(spec) else _frame_folders(seq, spec)
    report.update(name=seq.name, layout=layout or seq.metadata.get("layout", "synthetic"), n_frames=len(seq),
                  n_cameras=len(seq.cameras))
    if layout:
        report["folders"] = counts = _frame_counts(layout, folders)
        for name, c in counts.items():
            if c["gaps"]:
                problems.append(f"{Path(spec) / name}: frames missing: {', '.join(map(str, c['gaps'][:10]))}")
        if len({c["frames"] for c in counts.values()}) > 1:
            warnings.append(f"the folders hold different frame counts; the sequence has the shortest, {len(seq)}")
    if len(seq) == 0:
        problems.append("the sequence has no frames")

    try:
        start = initial_pose(seq, 0)
    except ValueError as exc:
        start = None
        problems.append(str(exc))
    report["initial_pose"] = None
    if start is not None:
        found = diagnose(body, start)
        report["initial_pose"] = {k: found[k] for k in ("valid", "limits", "intersections", "message")}
        if not found["valid"]:
            problems.append(f"initial pose fails the hard prior: {found['message']}; swarmtrack track "
                            "--fix-initial starts from the nearest valid pose")
    pelvis = body.joint_centres(start)[0] if start is not None else None
    report["cameras"] = [_camera(cam, c, pelvis) if pelvis is not None else
                         {"camera": c + 1, "width": cam.width, "height": cam.height}
                         for c, cam in enumerate(seq.cameras)]
    outside = [c["camera"] for c in report["cameras"] if c.get("pelvis_inside") is False]
    if outside and len(outside) == len(seq.cameras):
        problems.append("the initial pose's pelvis projects outside every camera's image (calibration in "
                        "another world frame or unit?)")
    elif outside:
        warnings.append(f"the initial pose's pelvis projects outside the image of camera(s) {outside}")

    import cv2
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)  # a broken file is one problem line
    try:
        readable, backgrounds = _scan(seq, problems)
    finally:
        cv2.utils.logging.setLogLevel(level)
    report["readable_frames"] = readable
    report["silhouettes"] = ("estimated" if seq.metadata.get("layout") == "pose2sim" else
                             "masks" if seq.masks is not None else
                             "background model" if seq.backgrounds is not None else None)
    report["background_frames"] = backgrounds
    if seq.metadata.get("layout") == "pose2sim":
        report["keypoints"] = seq.metadata.get("keypoints")   # BlazePose's joints, or None when not used
    if report["silhouettes"] is None:
        problems.append("no foreground masks and no background frames: silhouettes cannot be computed")
    if seq.motion_prior is None:
        problems.append("no motion prior (motion_prior.json, PoseParameters.txt or training poses)")
    frozen = [int(d) for d in np.flatnonzero(body.lower == body.upper)]
    report["body"] = {"lengths": body.lengths.tolist(), "limbs": body.limbs.tolist(), "lower": body.lower.tolist(),
                      "upper": body.upper.tolist(), "frozen_dofs": frozen,
                      "periodic_dofs": [int(d) for d in body.periodic_dofs],
                      "self_intersection_tolerance_mm": body.self_intersection_tolerance_mm, "repr": repr(body)}
    report["ground_truth"] = _ground_truth(seq)
    report["trackable"] = not problems
    return report
