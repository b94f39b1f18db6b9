"""Named tracker settings. The options classes' own defaults (st.ApfOptions() etc.) are the paper's
settings; `make_tracker`, `track_sequence`, the command line and the accuracy suite start from the preset
"default" unless told otherwise, and the options a user gives go on top of either.

"default" is what measured best over the accuracy suite (swarmtrack.suite; docs/accuracy.md):
- APF, PSOPF and APSOPF: first-order dynamics on the horizontal position only (q3-q4; z is up): a body's
  path is smooth, but its joints swing back and forth and its height bobs with each step, so repeating
  their last change overshoots every half step (first order on every DOF lost the subject on walks; zero
  order lags on the turn and the run; first order on q3-q5 as well lost PSOPF and APSOPF the subject in
  15 of 200 runs of the walks, against 1);
- APF: P_0 = 0.7 of the learned maximum step, crossover of body parts between particles (rate 0.8), and
  a survival rate of 0.3 per layer (a sharper annealing);
- APSOPF and PSOPF: no early stop (the swarm's best settles for a few iterations before moving again);
  the swarm gathers on one pose within a frame (its personal bests end a frame within about 4 mm of the
  output, where the APF's particles spread about 28 mm), so two rules keep it apart longer: crossover of
  body parts at rate 0.8 after each move (a particle tries another particle's best legs, arms or torso)
  and a ring topology (each particle is drawn to the best of its 2 neighbours on either side, not to the
  swarm's best); and the velocity clamped at half the learned maximum step rather than a third, APSOPF
  also with 3 neighbours on either side (both explore longer; 3 neighbours did not help PSOPF);
- PF: the horizontal dynamics too, its weights sharpened to a survival rate of 0.1 each frame (the beta
  an APF layer would pick; the paper's exp(log w) is nearly flat at this likelihood's scale, so the
  particles drift off the subject on every walk) and the diffusion at 2.5 times the learned inter-frame
  std, so that a single layer explores far enough for the sharper selection to find the subject, and
  crossover of body parts between the resampled parents at rate 0.5 (as the APF's: a leg one particle
  holds right joins a body another holds right; PF lost 10 of 800 walk runs without it, 1 with it);
- the likelihood, for every tracker: the foreground term at weight 0.5 (st.LikelihoodOptions'
  foreground_weight; docs/design.md), which charges a pose for the foreground its outline leaves uncovered,
  so the model no longer shrinks into the silhouettes; the floor term at weight 5 (docs/design.md), which
  charges a pose whose ankles sink more than 20 mm below the start pose's lower ankle (the walks' bodies
  sank where the image terms barely see it); and the keypoint term at weight 1 (sigma 15 px),
  which adds nothing unless the data come with 2D keypoints (a video project with BlazePose's; docs/real-video.md).
"paper" is the paper's reading in docs/design.md: first-order dynamics on every DOF, P_0 = the maximum
step, survival rate 0.5, APSOPF's early stop, PF's weights exp(log w) and diffusion at the learned std, and
the paper's likelihood (Eq. 1-3 only).
"""
from __future__ import annotations

import numpy as np

from swarmtrack.body import JOINT_NAMES

_POSITION = {"dynamics": "first_order_horizontal"}
_KEEP_APART = {"early_stop": False, "crossover_rate": 0.8, "neighbours": 2, "clamp_fraction": 0.5}

PRESETS = {
    "default": {
        "pf": {**_POSITION, "survival_rate": 0.1, "noise_scale": 2.5, "crossover_rate": 0.5},
        "apf": {**_POSITION, "p0_scale": 0.7, "crossover": True, "crossover_rate": 0.8, "survival_rate": 0.3},
        "psopf": {**_POSITION, **_KEEP_APART},
        "apsopf": {**_POSITION, **_KEEP_APART, "neighbours": 3},
    },
    "paper": {"pf": {}, "apf": {}, "psopf": {}, "apsopf": {}},
}


LIKELIHOOD = {
    "default": {"foreground_weight": 0.5, "keypoint_weight": 1.0, "keypoint_sigma_px": 15.0, "floor_weight": 5.0},
    "paper": {},
}
# How far below the start pose's lower ankle the floor term's floor lies: the walks' ankles dip 7-10 mm
# below their height in a first frame.
FLOOR_TOLERANCE_MM = 20.0


def with_floor(likelihood: dict, body, start_pose) -> dict:
    """The likelihood options with the floor term's floor_z set from the start pose (its lower ankle joint,
    z up, less FLOOR_TOLERANCE_MM: a tracked sequence starts with a foot on the floor), unless given; with
    no start pose known, the floor term off. A copy."""
    out = dict(likelihood)
    if out.get("floor_weight", 0) > 0 and "floor_z" not in out:
        if start_pose is None:
            out["floor_weight"] = 0.0
        else:
            joints = np.asarray(body.joint_centres(np.asarray(start_pose, dtype=float)))
            ankles = joints[[JOINT_NAMES.index("left_ankle"), JOINT_NAMES.index("right_ankle")], 2]
            out["floor_z"] = float(ankles.min() - FLOOR_TOLERANCE_MM)
    return out


def preset_likelihood(preset, given=None) -> dict:
    """The st.LikelihoodOptions fields a preset sets, with the given ones on top (a copy)."""
    if preset not in LIKELIHOOD:
        raise ValueError(f"preset {preset!r}: expected one of {', '.join(LIKELIHOOD)}")
    return {**LIKELIHOOD[preset], **(given or {})}


def preset_options(preset, algorithm) -> dict:
    """The options a preset sets for one tracker (a copy)."""
    if preset not in PRESETS:
        raise ValueError(f"preset {preset!r}: expected one of {', '.join(PRESETS)}")
    return dict(PRESETS[preset][str(algorithm).lower()])
