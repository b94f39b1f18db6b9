"""The Pose2Sim demo (`pip download --no-deps pose2sim`, the wheel unzipped), when it is on this machine:
its calibration and videos as the Pose2Sim layout reads them, and (SWARMTRACK_SLOW=1) the whole command.

Set SWARMTRACK_POSE2SIM_DEMO to the Demo_SinglePerson folder; /tmp/p2s/w/Pose2Sim/Demo_SinglePerson is tried
otherwise. CI has neither and skips with that message."""
import json
import os
from pathlib import Path

import numpy as np
import pytest

DEMO = Path(os.environ.get("SWARMTRACK_POSE2SIM_DEMO", "/tmp/p2s/w/Pose2Sim/Demo_SinglePerson"))
pytestmark = pytest.mark.skipif(not (DEMO / "calibration" / "Calib.qca.txt").is_file(),
                                reason=f"no Pose2Sim demo at {DEMO} (pip download --no-deps pose2sim, unzip the "
                                       "wheel, set SWARMTRACK_POSE2SIM_DEMO to its Pose2Sim/Demo_SinglePerson)")


def test_demo_calibration_and_videos():
    from swarmtrack.datasets import pose2sim
    assert pose2sim.detect(DEMO)
    named, path = pose2sim.read_calibration(DEMO)
    pairs = pose2sim.pair_videos(named, pose2sim.video_files(DEMO), path)
    assert [(nc.name, v.name) for nc, v in pairs] == [(f"cam0{i}", f"cam0{i}.mp4") for i in range(1, 5)]
    assert all(nc.size == (1088, 1920) for nc in named)           # portrait, 64 sub-pixels a pixel
    assert all(1670 < nc.camera.fx < 1690 for nc in named)
    # Each camera sees the force platform's corner at the world origin and every other camera, in its image
    # (checked by eye on the frames: docs/data-formats.md#pose2sim-projects).
    for nc in named:
        cam = nc.camera
        others = np.array([o.camera.centre for o in named if o is not nc])
        uv, front = cam.project(np.vstack([[0.0, 0.0, 0.0], others]))
        inside = front & (uv[:, 0] >= 0) & (uv[:, 0] < 1080) & (uv[:, 1] >= 0) & (uv[:, 1] < 1920)
        assert inside[0] and inside[1:].sum() >= 1, (nc.name, uv)
        assert cam.centre[2] > 1500                                # cameras on stands above the floor (z up)


@pytest.mark.skipif(os.environ.get("SWARMTRACK_SLOW") != "1", reason="the whole demo run: set SWARMTRACK_SLOW=1")
def test_demo_track_command(tmp_path):
    from swarmtrack.cli import main
    out = tmp_path / "r"
    assert main(["track", str(DEMO), "-a", "apsopf", "--video", "--quiet", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["n_frames"] == 100 and (out / "overlay.mp4").stat().st_size > 100_000
    prep = result["preparation"]
    assert 1600 < prep["start"]["height_mm"] < 1900
    pelvis = np.array(result["frames"][0]["mean_pose"][3:6])
    assert np.linalg.norm(pelvis[:2] - [-1350, 0]) < 250          # on the platform, where the subject starts
    from swarmtrack.datasets.pose2sim import keypoints_available
    if keypoints_available():                                      # BlazePose's joints in nearly every view-frame
        assert prep["keypoints"]["found_share"] > 0.9, prep["keypoints"]
    else:
        assert prep["keypoints"] is None
