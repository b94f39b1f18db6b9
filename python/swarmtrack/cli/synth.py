"""`swarmtrack synth`: write a synthetic multi-camera sequence with exact ground truth."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

EPILOG = """\
The output folder holds the swarmtrack sequence layout (see swarmtrack.datasets.ours): PNG frames per camera,
calibration/CameraN.cal, the subject's BodyShapeParameters.txt and PoseParameters.txt, ground-truth poses
and 15 markers per frame, background frames, true silhouettes, the motion prior learned from a separate
training motion, and contact_sheet.png. Load it with swarmtrack.datasets.load(OUT_DIR).

examples:
  swarmtrack synth out/walk --frames 200 --seed 1 --noise hard
  swarmtrack synth out/jump --motion humanoid3d_jump.txt --noise 0.5 --colour
"""


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    return v


def add_parser(sub):
    p = sub.add_parser(
        "synth", help="write a synthetic multi-camera sequence with ground truth",
        description="Render a Brown-like 4-camera sequence of a person (procedural walk in a circle with a "
                    "turn, or a DeepMimic/BVH motion retargeted onto the 31-DOF model) in a cluttered room, "
                    "with exact ground truth, and write it to OUT_DIR.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out_dir", metavar="OUT_DIR", help="output folder (created; files in it are replaced)")
    p.add_argument("--frames", type=_positive_int, default=200, metavar="N", help="number of frames (default 200)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="random seed: subject, motion variation, room and noise (default 0)")
    p.add_argument("--motion", default="walk-circle", metavar="walk-circle|FILE",
                   help="'walk-circle' (default) or a DeepMimic clip (.txt/.json, e.g. pybullet_data's "
                        "data/motions/humanoid3d_walk.txt) or a .bvh file")
    p.add_argument("--noise", default="medium", metavar="LEVEL",
                   help="nuisance level: a number from 0 (clean) to 1 (hard, up to 2) or clean, easy, medium, "
                        "hard (default medium)")
    p.add_argument("--backgrounds", type=_positive_int, default=20, metavar="K",
                   help="background frames (empty room) per camera (default 20)")
    p.add_argument("--colour", "--color", action="store_true", help="RGB images (default greyscale, as Brown's)")
    p.add_argument("--cameras", type=_positive_int, default=4, metavar="C", help="number of cameras (default 4)")
    p.add_argument("--size", default="644x488", metavar="WxH", help="image size (default 644x488)")
    p.add_argument("--fps", type=float, default=60.0, help="frame rate (default 60)")
    p.add_argument("--no-contact-sheet", action="store_true", help="do not write contact_sheet.png")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def run(args):
    from swarmtrack.cli import UserError
    from swarmtrack.datasets import ours
    from swarmtrack.synth.contact_sheet import contact_sheet
    from swarmtrack.synth.generate import make_sequence

    if args.frames < 1:
        raise UserError(f"--frames: expected a positive number, got {args.frames}")
    if args.backgrounds < 0:
        raise UserError(f"--backgrounds: expected zero or more, got {args.backgrounds}")
    if args.cameras < 1:
        raise UserError(f"--cameras: expected a positive number, got {args.cameras}")
    try:
        w, h = (int(x) for x in args.size.lower().split("x"))
        if w < 16 or h < 16:
            raise ValueError
    except ValueError:
        raise UserError(f"--size: expected WIDTHxHEIGHT (at least 16x16), got {args.size!r}") from None
    if args.motion != "walk-circle" and not Path(args.motion).is_file():
        raise UserError(f"--motion: {args.motion!r} is neither 'walk-circle' nor an existing file")
    start = time.perf_counter()
    seq = make_sequence(frames=args.frames, seed=args.seed, motion=args.motion, noise=args.noise,
                        backgrounds=args.backgrounds, colour=args.colour, n_cameras=args.cameras,
                        width=w, height=h, fps=args.fps)
    out = Path(args.out_dir)
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=seq.n_frames, desc="rendering", unit="frame", file=sys.stderr)
    ours.write(seq, out, progress=(lambda done, total: bar.update(1)) if bar else None)
    if bar:
        bar.close()
    if not args.no_contact_sheet:
        contact_sheet(seq, out / "contact_sheet.png")
    if not args.quiet:
        extra = ""
        if "retarget_error_mm" in seq.metadata:
            extra = f", retargeting error {seq.metadata['retarget_error_mm']:.1f} mm"
        print(f"wrote {out}: {seq.n_frames} frames x {len(seq.cameras)} cameras, noise "
              f"{seq.metadata['noise']:g}{extra} ({time.perf_counter() - start:.1f} s)")
    return 0
