"""`swarmtrack track`: track one sequence with one strategy and write its result folder."""
from __future__ import annotations

import sys
import time

from swarmtrack.cli import UserError
from swarmtrack.cli import options as O

DEFAULTS = {"algorithm": None, "seed": 0, "threads": 0, "out": None, "budget": 1000, "frames": None, "option": {},
            "likelihood": {}, "preset": "default", "fix_initial": False, "self_intersection_tolerance": 0.0,
            "periodic_dofs": None, "video": False, "plots": True, "quiet": False, "evidence": False,
            "subject": None, "action": None, "trial": None, "partition": None, "cameras": None,
            "scale": None, "shape": None, "initial_pose": None, "person_masks": None,
            "keypoints": None}

EPILOG = """\
DATASET is a folder in any supported layout (a `swarmtrack synth` sequence, Brown/PARSEC, a HumanEva root
with --subject/--action/--trial or --partition) or the built-in synthetic default: `synthetic` or e.g.
`synthetic:frames=60,noise=hard,seed=0` (keys frames, seed, noise, colour, backgrounds, width, height).

RESULT_DIR receives result.json (per-frame errors, iterations, evaluations, timings; mean errors; the
configuration), poses.txt (Brown layout: the weighted-mean pose per frame), best_poses.txt, error.png,
likelihood.png, motion.bvh, markers.csv/.npz and, with --video, overlay.mp4. Each finished frame is
logged to progress.jsonl: rerunning the same command after an interruption resumes (the finished frames are
replayed deterministically and checked, then tracking continues); a finished folder is left as it is; a
folder of another configuration is refused.

examples:
  swarmtrack synth data/walk --frames 120
  swarmtrack track data/walk --algorithm apsopf --seed 1 --out results/walk-apsopf
  swarmtrack track synthetic:frames=60 --algorithm apf --budget 500 --out results/apf-500 --video
  swarmtrack track /data/HumanEva --subject S1 --action Walking --trial 1 --cameras C1,C2,C3 \\
      --algorithm apsopf --out results/s1-walk
"""


def add_parser(sub):
    p = sub.add_parser("track", help="track one sequence with one strategy",
                       description="Track a multi-camera sequence with PF, APF, PSOPF or APSOPF, score every frame "
                                   "against the ground truth (when there is one) and write the result folder.",
                       epilog=EPILOG, formatter_class=O.RAW)
    p.add_argument("dataset", metavar="DATASET", help="data set folder or synthetic[:KEY=VALUE,...]")
    p.add_argument("--algorithm", "-a", metavar="{pf,apf,psopf,apsopf}", help="search strategy (required)")
    p.add_argument("--seed", type=int, metavar="S", help="random seed of the tracker (default 0)")
    p.add_argument("--threads", type=int, metavar="T",
                   help="likelihood threads (default 0: all cores); results do not depend on it. Below the core "
                        "count the next frame is read beside each step (on 2 cores, --threads 1 is as fast end to end)")
    p.add_argument("--out", "-o", metavar="RESULT_DIR", help="result folder (required)")
    O.common_arguments(p)
    p.add_argument("--likelihood", action="append", metavar="KEY=VALUE",
                   help="a likelihood option (repeatable), e.g. --likelihood foreground_weight=0.5 (the "
                        "two-sided silhouette term, docs/design.md); see st.LikelihoodOptions() for names")
    p.add_argument("--video", action="store_true", default=None,
                   help="also write overlay.mp4: the tracked model on the (up to 4) views")
    p.add_argument("--evidence", action="store_true", default=None,
                   help="evidence without ground truth, into result.json: for each camera, the IoU of the model "
                        "tracked without it with its foreground (one more track per camera), and the distance to "
                        "a triangulated keypoint peer when the models are fetched (docs/evidence.md)")
    p.add_argument("--no-plots", dest="plots", action="store_false", default=None,
                   help="skip error.png and likelihood.png")
    p.add_argument("--fix-initial", action="store_true", default=None,
                   help="when the start pose fails the hard prior (joint limits, self-intersection), start from "
                        "the nearest valid pose instead, and say how far its markers moved")
    p.add_argument("--self-intersection-tolerance", type=float, metavar="MM",
                   help="let limbs interpenetrate by up to MM mm (real limbs touch; default 0: not at all)")
    p.add_argument("--periodic-dofs", metavar="LIST",
                   help="the DOFs (0-30) that are angles turning freely, e.g. 2,28: their limits are not tested "
                        "and the trackers take differences and means in them the short way round (default: the "
                        "heading 2 when its limits span a whole turn; 'none' for no periodic DOF)")
    O.add_dataset_options(p)
    return p


def _add_evidence(seq, result, out_dir, frames, quiet, track_options) -> dict:
    """result with "evidence" (swarmtrack.evidence), result.json rewritten atomically."""
    import json
    from pathlib import Path

    from swarmtrack import evidence
    from swarmtrack.textfiles import write_atomically
    from swarmtrack.tracking import RESULT_FILE, poses_of, track_sequence
    if frames is not None or len(result["frames"]) != len(seq):
        raise UserError("--evidence: track the whole sequence (leave out --frames)")

    def track_fn(sub):
        return poses_of(track_sequence(sub, out_dir=None, progress=False, plots=False, **track_options))

    if not quiet:
        print(f"evidence: {len(seq.cameras)} more tracks, one without each camera ...", file=sys.stdout)
    result = {**result, "evidence": evidence.gather(seq, poses_of(result), track_fn)}
    write_atomically(Path(out_dir) / RESULT_FILE, json.dumps(result, indent=1) + "\n")
    if not quiet:
        print("evidence: " + evidence.summary(result["evidence"]), file=sys.stdout)
    return result


def run(args):
    from swarmtrack import dataspec
    from swarmtrack.tracking import check_algorithm, track_sequence

    s = O.resolve(args, "track", DEFAULTS)
    if not s["algorithm"]:
        raise UserError("--algorithm is required (pf, apf, psopf or apsopf)")
    algorithm = check_algorithm(s["algorithm"])
    if not s["out"]:
        raise UserError("--out RESULT_DIR is required")
    budget = O.whole_number("budget", s["budget"])
    threads = O.whole_number("threads", s["threads"], minimum=0)
    frames = O.parse_frames(s["frames"])
    tracker_options = O.tracker_options(s["option"], [algorithm])
    likelihood_options = O.likelihood_options(s["likelihood"]) or None
    load_options = O.load_options(s)
    O.check_dataset(args.dataset, load_options)
    quiet = bool(s["quiet"])
    tolerance = float(s["self_intersection_tolerance"])
    if not tolerance >= 0:
        raise UserError(f"--self-intersection-tolerance: expected mm >= 0, got {tolerance:g}")

    periodic = s["periodic_dofs"]
    if periodic is not None:
        periodic = [] if str(periodic).strip().lower() == "none" else O.parse_list(periodic, int, "--periodic-dofs")
        bad = [d for d in periodic if not 0 <= d < 31]
        if bad:
            raise UserError(f"--periodic-dofs: {bad[0]} is not a DOF; expected numbers 0..30 (2 is the heading)")

    start = time.perf_counter()
    seq = dataspec.open_dataset(args.dataset, load_options)
    load_seconds = time.perf_counter() - start
    extra = {}
    if "timings" in seq.metadata:                # what a video project's preparation measured and found
        extra["preparation"] = {k: seq.metadata[k] for k in ("timings", "start", "scale", "working_sizes",
                                                             "video_sizes", "calibration", "person_masks",
                                                             "keypoints") if k in seq.metadata}
    result = track_sequence(seq, algorithm, seed=int(s["seed"]), threads=threads, budget=budget, out_dir=s["out"],
                            frames=frames, progress=not quiet, plots=bool(s["plots"]),
                            dataset=dataspec.canonical(args.dataset, load_options), preset=s["preset"],
                            self_intersection_tolerance_mm=tolerance, fix_initial=bool(s["fix_initial"]),
                            periodic_dofs=periodic, extra=extra, likelihood_options=likelihood_options,
                            **tracker_options)
    if s["evidence"]:
        result = _add_evidence(seq, result, s["out"], frames, quiet,
                               dict(algorithm=algorithm, seed=int(s["seed"]), threads=threads, budget=budget,
                                    preset=s["preset"], self_intersection_tolerance_mm=tolerance,
                                    fix_initial=bool(s["fix_initial"]), periodic_dofs=periodic,
                                    likelihood_options=likelihood_options, **tracker_options))
    fix = result.get("initial_fix")
    if fix and not quiet:
        clamped = (f"clamped DOF {', '.join(map(str, fix['dofs_clamped']))} to the limits, "
                   if fix["dofs_clamped"] else "")
        print(f"--fix-initial: {clamped}{fix['steps']} steps apart; the 15 markers moved by "
              f"{fix['moved_mm_mean']:.1f} mm on average, {fix['moved_mm_max']:.1f} mm at most", file=sys.stdout)
    if s["video"]:
        from pathlib import Path

        from swarmtrack import overlay
        from swarmtrack.tracking import poses_of
        t0 = time.perf_counter()
        real = seq.metadata.get("layout") == "pose2sim"      # real video: full working size, filled limbs
        overlay.write_video(Path(s["out"]) / "overlay.mp4", seq, [r["frame"] for r in result["frames"]],
                            {algorithm: poses_of(result)}, scale=seq.metadata.get("overlay_scale", 0.5),
                            filled=real)
        overlay_seconds = time.perf_counter() - t0
    else:
        overlay_seconds = None
    if "timings" in seq.metadata and not quiet:
        t = seq.metadata["timings"]
        stages = {"read": t.get("open_s", 0) + t.get("foreground_read_background_sample_s", 0),
                  "foreground": sum(t.get(k, 0) for k in ("foreground_learn_background_s", "foreground_voxel_grid_s",
                                                           "refine_s")),
                  "keypoints": t.get("keypoints_s"),
                  "init": t.get("init_s", 0), "track (with the masks)": result["wall_seconds"],
                  "overlay": overlay_seconds}
        print("stages: " + ", ".join(f"{k} {v:.1f} s" for k, v in stages.items() if v is not None) +
              f" (loading {load_seconds:.1f} s in all)", file=sys.stdout)
        if seq.metadata.get("layout") == "pose2sim":
            from swarmtrack.joint_keypoints import summary_line
            print(summary_line(seq.metadata.get("keypoints"), s.get("keypoints") is False), file=sys.stdout)
    if not quiet:
        err = result["mean_error_weighted_mm"]
        scored = (f"mean error {err:.1f} mm (Eq. 9), {result['mean_error_mm']:.1f} mm (mean pose)"
                  if err is not None else "no ground truth: not scored")
        fps = result.get("tracker_fps") or float("nan")
        print(f"{algorithm} seed {result['seed']}: {result['n_frames']} frames, {scored}, "
              f"{result['mean_iterations']:.1f} iterations, {result['mean_evaluations']:.0f} evaluations/frame, "
              f"{fps:.1f} frames/s; wrote {s['out']} ({time.perf_counter() - start:.1f} s)", file=sys.stdout)
    return 0
