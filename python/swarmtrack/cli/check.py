"""`swarmtrack check`: read a data set as `track` would and say what is there and what is wrong."""
from __future__ import annotations

import json
import sys

from swarmtrack.cli import options as O

EPILOG = """\
Prints the cameras (size, focal length, centre, whether the start pose's pelvis projects into the image),
the frames per camera folder and any gaps, the silhouette source (masks or background frames), the body
model, the start pose's validity (each DOF out of its limits, each interpenetrating limb pair with its
depth), and the ground truth (frames out of the model's limits or self-intersecting). Every problem is one
line naming the file. Exit status 0 when the set can be tracked, 2 otherwise.

examples:
  swarmtrack check sequenceB
  swarmtrack check /data/HumanEva --subject S1 --action Walking --trial 1 --json
"""


def add_parser(sub):
    p = sub.add_parser("check", help="check a data set before tracking it",
                       description="Read a data set the way `swarmtrack track` does and report what it holds "
                                   "and what would stop tracking.", epilog=EPILOG, formatter_class=O.RAW)
    p.add_argument("dataset", metavar="DATASET", help="data set folder or synthetic[:KEY=VALUE,...]")
    p.add_argument("--json", action="store_true", help="print the report as JSON (for scripts)")
    O.add_dataset_options(p)
    return p


def _lines(r, keypoints_off=False):
    yield f"data set: {r['dataset']}" + (f" ({r['layout']}), {r['n_cameras']} cameras, {r['n_frames']} frames"
                                         if "layout" in r else ": could not be opened")
    for c in r.get("cameras", []):
        line = f"camera {c['camera']}: {c['width']} x {c['height']}"
        if "focal_px" in c:
            line += (f", focal ({c['focal_px'][0]:.1f}, {c['focal_px'][1]:.1f}) px, centre ({c['centre_px'][0]:.1f}, "
                     f"{c['centre_px'][1]:.1f})")
            where = c["pelvis_px"]
            line += (f", start pelvis at ({where[0]:.0f}, {where[1]:.0f}): " if where else ", start pelvis: ") + \
                ("inside" if c["pelvis_inside"] else "OUTSIDE the image")
        yield line
    if r.get("folders"):
        yield "frames: " + ", ".join(f"{name} {c['frames']}" + (f" (gaps at {c['gaps'][:5]})" if c["gaps"] else "")
                                     for name, c in r["folders"].items())
    if "readable_frames" in r:
        yield f"readable frames: {r['readable_frames']} of {r['n_frames']}"
        bg = r["background_frames"]
        yield "silhouettes: " + {"masks": "ready-made foreground masks", None: "none",
                                 "estimated": "estimated from the videos (temporal background, visual hull)"}.get(
            r["silhouettes"], f"background model from {bg} frames per camera")
    if "keypoints" in r:
        from swarmtrack.joint_keypoints import summary_line
        yield summary_line(r["keypoints"], keypoints_off)
    if "body" in r:
        b = r["body"]
        frozen = f", DOF {b['frozen_dofs']} fixed (min = max)" if b["frozen_dofs"] else ""
        yield f"body: {b['repr']}{frozen}"
    if r.get("initial_pose") is not None:
        p = r["initial_pose"]
        yield "initial pose: " + ("valid" if p["valid"] else f"INVALID: {p['message']}")
    if "ground_truth" in r:
        g = r["ground_truth"]
        if g is None:
            yield "ground truth: none (runs are not scored)"
        else:
            line = f"ground truth: {g['frames']} frames, {g['frames_with_all_markers']} with every marker"
            if g["poses"]:
                line += f"; poses out of the limits: {g['out_of_limits']}, self-intersecting: {g['self_intersecting']}"
            yield line
    for w in r["warnings"]:
        yield f"warning: {w}"
    for p in r["problems"]:
        yield f"problem: {p}"
    yield "can be tracked" if r["trackable"] else f"cannot be tracked: {len(r['problems'])} problem(s)"


def run(args):
    from swarmtrack.datacheck import check_dataset
    load_options = O.load_options(vars(args))
    report = check_dataset(args.dataset, load_options)
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        print()
    else:
        for line in _lines(report, keypoints_off=load_options.get("keypoints") is False):
            print(line)
    return 0 if report["trackable"] else 2
