"""DeepMimic clips (pybullet's examples) read and retargeted onto the Brown model. A file of its own: its
15 fits are the suite's longest file, which pytest-xdist (--dist loadfile) then runs beside the rest."""
from pathlib import Path

import numpy as np
import pytest

from swarmtrack.synth.retarget import J, SkeletonClip, motion_from_file

pybullet_data = pytest.importorskip("pybullet_data")
MOTIONS = Path(pybullet_data.getDataPath()) / "data" / "motions"


SHIPPED_CLIPS = sorted(p.stem.removeprefix("humanoid3d_") for p in MOTIONS.glob("humanoid3d_*.txt"))


def test_the_shipped_clips_are_found():
    assert len(SHIPPED_CLIPS) >= 10 and "walk" in SHIPPED_CLIPS  # else the test below would run on nothing


@pytest.mark.parametrize("clip", SHIPPED_CLIPS)
def test_deepmimic_retargeting_error_is_small(clip):
    # Every clip pybullet ships (15, from walking to backflips and getting up from the floor).
    c = motion_from_file(MOTIONS / f"humanoid3d_{clip}.txt")
    # Forward kinematics is rigid: bone lengths do not change over the clip.
    for a, b in (("left_hip", "left_knee"), ("right_knee", "right_ankle"), ("left_elbow", "left_wrist")):
        d = np.linalg.norm(c.positions[:, J[a]] - c.positions[:, J[b]], axis=1)
        assert d.std() < 1e-6 and 200 < d.mean() < 500
    # The first 30 of every third frame (10 of the clips' 30 fps; each fit starts from the previous frame's,
    # so the steps are larger than at full rate): about 30 s CPU for the 15 clips instead of 112 at full rate.
    # Largest mean error 17.2 mm (cartwheel), the others 1.4-16.1 mm (every third frame of the whole clips:
    # 17.6 mm, dance_a); measured by `SkeletonClip(c.positions[::3][:30], c.times[::3][:30], c.loop)
    # .retarget().mean_error_mm` per clip.
    c = SkeletonClip(c.positions[::3][:30], c.times[::3][:30], c.loop, c.name)
    fit = c.retarget()
    assert fit.body.within_limits(fit.poses).all()
    assert fit.mean_error_mm < 20.0, f"{clip}: mean joint distance {fit.mean_error_mm:.1f} mm"


def test_deepmimic_clip_is_upright_and_walks_forward():
    c = motion_from_file(MOTIONS / "humanoid3d_walk.txt")
    p = c.positions
    assert c.loop and abs(c.fps - 30) < 1
    assert np.all(p[:, J["head_top"], 2] > p[:, J["pelvis"], 2] + 500)        # z is up
    left = p[:, J["left_hip"]] - p[:, J["right_hip"]]
    assert np.all(left[:, 1] > 100)                                          # left is +y, facing +x
    assert p[-1, J["pelvis"], 0] - p[0, J["pelvis"], 0] > 1000              # walks about 1.2 m along +x
