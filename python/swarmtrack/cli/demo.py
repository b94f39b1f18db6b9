"""`swarmtrack demo`: the paper's comparison on the built-in synthetic sequence, end to end."""
from __future__ import annotations

from swarmtrack.cli import UserError
from swarmtrack.cli import compare as C
from swarmtrack.cli import options as O

# The built-in default walk (4 views, a turn, hard nuisances) at a length that runs in a few minutes on
# 2 cores: 5 seeds x 4 strategies x DEMO_FRAMES frames at the paper's 1000 evaluations per frame.
DEMO_FRAMES = 200
DEFAULTS = {**C.DEFAULTS, "out": "demo-out", "frames": DEMO_FRAMES, "noise": "hard", "robustness": False,
            "budget_curve": False}
ROBUSTNESS_LEVELS = [0.0, 0.5, 1.0, 1.5]
BUDGET_CURVE = [250, 500, 1000, 2000, 4000]

EPILOG = f"""\
The data: the built-in synthetic sequence (swarmtrack.synth.generate.default_sequence: a person walking a
circle with a turn, 4 cameras at 644x488, cluttered room, hard nuisances, exact ground truth), generated in
memory. The comparison: PF (1000 particles), APF (5 layers x 200), PSOPF and APSOPF (50 particles x up to 20
iterations), all at 1000 likelihood evaluations per frame, first-order dynamics, edge + silhouette likelihood,
5 seeds: the paper's configurations. Output as `swarmtrack compare` (report.md, figures, overlay.mp4, BVH).

--robustness adds the noise sweep {",".join(f"{x:g}" for x in ROBUSTNESS_LEVELS)}; --budget-curve adds
{",".join(str(b) for b in BUDGET_CURVE)} evaluations per frame (each multiplies the run time).

examples:
  swarmtrack demo                       # about 3 minutes on 2 cores
  swarmtrack demo --out /tmp/demo --frames 60 --seeds 3 --robustness --budget-curve
"""


def add_parser(sub):
    p = sub.add_parser("demo", help="run the paper's comparison on the built-in synthetic sequence",
                       description="Reproduce the paper's comparison (PF, APF, PSOPF, APSOPF at an equal budget, "
                                   "4 views, several seeds) on the built-in synthetic walk and write the report.",
                       epilog=EPILOG, formatter_class=O.RAW)
    p.add_argument("--out", "-o", metavar="DIR", help="report folder (default demo-out)")
    C.add_sweep_arguments(p)
    p.add_argument("--noise", metavar="LEVEL", help="nuisance level of the sequence: clean, easy, medium, hard or "
                                                    "0..2 (default hard)")
    p.add_argument("--robustness", action="store_true", default=None, help="also run the noise-level sweep")
    p.add_argument("--budget-curve", action="store_true", default=None, help="also run the budget curve")
    O.common_arguments(p)
    p.set_defaults(frames=None)
    for action in p._actions:
        if action.dest == "frames":
            action.help = f"frames of the synthetic walk to track (default {DEMO_FRAMES})"
    return p


def run(args):
    from swarmtrack import dataspec
    s = O.resolve(args, "demo", DEFAULTS)
    frames = O.parse_frames(s["frames"])
    if not isinstance(frames, int):
        raise UserError("--frames: the demo takes a frame count N")
    frames = O.whole_number("frames", frames)
    noise = str(s["noise"])
    from swarmtrack.synth.scene import parse_noise
    try:
        parse_noise(noise)
    except ValueError as exc:
        raise UserError(f"--noise: {exc}") from None
    dataset = dataspec.synthetic_spec(frames=frames, noise=noise)
    s["frames"] = None                                   # the sequence has exactly that many frames
    if s["robustness"] and s["noise_levels"] is None:
        s["noise_levels"] = ROBUSTNESS_LEVELS
    if s["budget_curve"] and s["budgets"] is None:
        s["budgets"] = BUDGET_CURVE
    return C.run_and_print(dataset, s["out"], C.sweep_settings(s))
