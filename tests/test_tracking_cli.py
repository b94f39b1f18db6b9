"""track_sequence and the track/compare/demo command line: result layout, resume, bad input."""
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from swarmtrack import dataspec
from swarmtrack.body import read_poses
from swarmtrack.cli import main
from swarmtrack.datasets import GroundTruth
from swarmtrack.tracking import ConfigMismatch, poses_of, track_sequence

SPEC = "synthetic:backgrounds=4,frames=6,height=244,width=322"
FAST = dict(budget=100, threads=1, progress=False)


@pytest.fixture(scope="module")
def seq():
    return dataspec.open_dataset(SPEC)


@pytest.fixture(scope="module")
def reference(seq):
    """An uninterrupted APSOPF run (in memory)."""
    return track_sequence(seq, "apsopf", seed=3, plots=False, exports=False, **FAST)


def _same_track(a, b):
    np.testing.assert_array_equal(poses_of(a), poses_of(b))
    for key in ("error_mm", "error_weighted_mm", "iterations", "evaluations"):
        assert [r[key] for r in a["frames"]] == [r[key] for r in b["frames"]], key


def test_result_layout(seq, tmp_path, reference):
    out = tmp_path / "run"
    result = track_sequence(seq, "apsopf", seed=3, out_dir=out, **FAST)
    for name in ("result.json", "poses.txt", "best_poses.txt", "progress.jsonl", "error.png", "likelihood.png",
                 "motion.bvh", "markers.csv", "markers.npz"):
        assert (out / name).is_file(), name
    on_disk = json.loads((out / "result.json").read_text())
    for key in ("algorithm", "seed", "frames", "mean_error_mm", "config"):
        assert key in on_disk
    assert on_disk["algorithm"] == "apsopf" and on_disk["seed"] == 3 and on_disk["config"]["budget"] == 100
    assert len(on_disk["frames"]) == len(seq)
    for rec in on_disk["frames"]:
        assert {"frame", "error_mm", "error_weighted_mm", "iterations", "evaluations", "seconds"} <= set(rec)
        assert rec["has_truth"] and rec["error_weighted_mm"] > 0 and 0 < rec["evaluations"] <= 100
    assert on_disk["mean_error_mm"] == pytest.approx(np.mean([r["error_mm"] for r in on_disk["frames"]]))
    assert on_disk["mean_error_weighted_mm"] == pytest.approx(
        np.mean([r["error_weighted_mm"] for r in on_disk["frames"]]))
    np.testing.assert_allclose(read_poses(out / "poses.txt"), poses_of(result), rtol=0, atol=1e-12)
    # Writing the folder does not change the numbers, and a second run of the same seed is identical.
    _same_track(result, reference)
    # The errors are what swarmtrack.evaluation says of the poses written.
    from swarmtrack.evaluation import score_poses
    gt = seq.ground_truth
    np.testing.assert_allclose(score_poses(seq.body, read_poses(out / "poses.txt"), gt).per_frame,
                               [r["error_mm"] for r in result["frames"]], rtol=1e-9)
    # A finished folder is returned as it is.
    mtime = (out / "result.json").stat().st_mtime_ns
    assert track_sequence(seq, "apsopf", seed=3, out_dir=out, **FAST)["frames"] == on_disk["frames"]
    assert (out / "result.json").stat().st_mtime_ns == mtime


class _Stop(Exception):
    pass


def _interrupted(seq, after):
    """seq whose observation() fails once `after` frames were tracked, as a kill would."""
    calls = {"n": 0}
    original = seq.observation

    def observation(t, options=None, out=None):
        if calls["n"] >= after:
            raise _Stop()
        calls["n"] += 1
        return original(t, options, out)
    s = dataclasses.replace(seq)
    s._extractors = seq._extractors
    s.observation = observation
    return s


def test_resume_after_interruption_matches_uninterrupted_run(seq, tmp_path, reference):
    out = tmp_path / "run"
    with pytest.raises(_Stop):
        track_sequence(_interrupted(seq, 3), "apsopf", seed=3, out_dir=out, plots=False, exports=False, **FAST)
    assert not (out / "result.json").exists()
    lines = (out / "progress.jsonl").read_text().splitlines()
    assert len(lines) == 1 + 3
    # A kill in the middle of a line leaves a torn last line; it must be dropped, not fail.
    with open(out / "progress.jsonl", "a") as f:
        f.write('{"frame": 3, "error_mm": 1')
    resumed = track_sequence(seq, "apsopf", seed=3, out_dir=out, plots=False, exports=False, **FAST)
    assert resumed["resumed_from_frame"] == 3
    _same_track(resumed, reference)
    assert len((out / "progress.jsonl").read_text().splitlines()) == 1 + len(seq)


def test_resume_into_other_configuration_is_refused_and_keeps_the_folder(seq, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(_Stop):
        track_sequence(_interrupted(seq, 2), "pf", seed=0, out_dir=out, plots=False, exports=False, **FAST)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(ConfigMismatch, match="algorithm"):
        track_sequence(seq, "apf", seed=0, out_dir=out, **FAST)
    with pytest.raises(ConfigMismatch, match="budget"):
        track_sequence(seq, "pf", seed=0, out_dir=out, budget=200, threads=1, progress=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_frames_without_ground_truth_are_flagged_not_averaged(seq):
    markers = seq.ground_truth.markers.copy()
    markers[2, 4] = np.nan
    s = dataclasses.replace(seq, ground_truth=GroundTruth(markers=markers, poses=seq.ground_truth.poses))
    s._extractors = seq._extractors
    result = track_sequence(s, "pf", seed=0, plots=False, exports=False, **FAST)
    rec = result["frames"][2]
    assert rec["has_truth"] is False and rec["error_mm"] is None and rec["error_weighted_mm"] is None
    assert result["frames_without_truth"] == [2] and result["frames_scored"] == len(seq) - 1
    others = [r["error_weighted_mm"] for r in result["frames"] if r["has_truth"]]
    assert result["mean_error_weighted_mm"] == pytest.approx(np.mean(others))


def test_unknown_algorithm_and_bad_frames(seq):
    with pytest.raises(ValueError, match="unknown algorithm"):
        track_sequence(seq, "gradient", **FAST)
    with pytest.raises(ValueError, match="frames"):
        track_sequence(seq, "pf", frames=(0, 99), **FAST)


# ------------------------------------------------------------------------------------------ command line

def _one_line_error(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and "error:" in err[0] and "Traceback" not in err[0], err
    return err[0]


def test_cli_bad_input_is_one_line_exit_2(capsys, tmp_path):
    out = str(tmp_path / "r")
    assert "does not exist" in _one_line_error(capsys, ["track", str(tmp_path / "nope"), "-a", "pf", "--out", out])
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "not a recognised" in _one_line_error(capsys, ["track", str(empty), "-a", "pf", "--out", out])
    assert "unknown algorithm" in _one_line_error(capsys, ["track", SPEC, "-a", "pso", "--out", out])
    assert "bogus" in _one_line_error(capsys, ["track", SPEC, "-a", "pf", "--out", out, "--option", "bogus=1"])
    assert "not a likelihood option" in _one_line_error(capsys, ["track", SPEC, "-a", "pf", "--out", out,
                                                                 "--likelihood", "bogus=1"])
    assert "foreground_weight must be" in _one_line_error(capsys, ["track", SPEC, "-a", "pf", "--out", out,
                                                                   "--likelihood", "foreground_weight=-1"])
    assert "--out" in _one_line_error(capsys, ["track", SPEC, "-a", "pf"])
    assert "HumanEva" in _one_line_error(capsys, ["track", SPEC, "-a", "pf", "--out", out, "--subject", "S1"])
    assert "unknown algorithm" in _one_line_error(capsys, ["compare", SPEC, "--algorithms", "pf,nope", "--out", out])
    assert "executor" in _one_line_error(capsys, ["compare", SPEC, "--executor", "slurm", "--out", out])
    assert "synthetic" in _one_line_error(capsys, ["compare", SPEC + ",colour=1,bogus=2", "--out", out])
    assert "at least 32 x 32" in _one_line_error(capsys, ["track", "synthetic:width=8", "-a", "pf", "--out", out])
    assert not (tmp_path / "r").exists()          # nothing was started


def test_cli_track_config_file_and_refused_resume(capsys, tmp_path):
    out = tmp_path / "r"
    cfg = tmp_path / "run.toml"
    cfg.write_text('budget = 80\nthreads = 1\n[track]\nalgorithm = "psopf"\nseed = 2\nframes = 3\nquiet = true\n')
    assert main(["track", SPEC, "--out", str(out), "--config", str(cfg), "--no-plots"]) == 0
    result = json.loads((out / "result.json").read_text())
    assert (result["algorithm"], result["seed"], result["budget"], len(result["frames"])) == ("psopf", 2, 80, 3)
    # The command line wins over the file.
    out2 = tmp_path / "r2"
    assert main(["track", SPEC, "--out", str(out2), "--config", str(cfg), "--seed", "5", "--no-plots"]) == 0
    assert json.loads((out2 / "result.json").read_text())["seed"] == 5
    before = (out / "result.json").read_bytes()
    assert "another configuration" in _one_line_error(capsys, ["track", SPEC, "--out", str(out), "--config", str(cfg),
                                                                "--budget", "90"])
    assert (out / "result.json").read_bytes() == before
    # Likelihood options go on top of the preset's and into the configuration.
    out3 = tmp_path / "r3"
    assert main(["track", SPEC, "--out", str(out3), "--config", str(cfg), "--likelihood", "foreground_points=8",
                 "--no-plots"]) == 0
    likelihood = json.loads((out3 / "result.json").read_text())["config"]["likelihood_options"]
    floor_z = likelihood.pop("floor_z")  # from the start pose (presets.with_floor)
    assert likelihood == {"foreground_weight": 0.5, "keypoint_weight": 1.0, "keypoint_sigma_px": 15.0,
                          "floor_weight": 5.0, "foreground_points": 8}
    assert 0 < floor_z < 200
    cfg.write_text("budgett = 3\n")
    assert "unknown setting" in _one_line_error(capsys, ["track", SPEC, "--out", str(out), "--config", str(cfg)])
    cfg.write_text("budget = \n")
    assert "not valid TOML" in _one_line_error(capsys, ["track", SPEC, "--out", str(out), "--config", str(cfg)])


def test_cli_help_explains_every_option(capsys):
    for command in ("track", "compare", "demo"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = capsys.readouterr().out
        parser_actions = [a for a in __import__("swarmtrack.cli", fromlist=["x"]).build_parser()._subparsers
                          ._group_actions[0].choices[command]._actions]
        for action in parser_actions:
            assert action.help, f"{command} {action.option_strings}: no help"
        assert "examples:" in text


def test_killed_track_process_resumes_to_the_uninterrupted_result(tmp_path):
    spec = "synthetic:backgrounds=2,frames=30,height=244,width=322"
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "swarmtrack.cli", "track", spec, "-a", "pf", "--budget", "100", "--threads", "1",
           "--out", str(out), "--quiet", "--no-plots"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = out / "progress.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if log.exists() and len(log.read_text().splitlines()) >= 1 + 5:
            os.kill(proc.pid, signal.SIGKILL)
            break
        time.sleep(0.01)
    proc.wait()
    assert not (out / "result.json").exists(), "the run finished before it could be killed"
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    resumed = json.loads((out / "result.json").read_text())
    assert resumed["resumed_from_frame"] >= 5
    fresh = track_sequence(dataspec.open_dataset(spec), "pf", seed=0, plots=False, exports=False, **FAST)
    _same_track(resumed, fresh)


def test_the_resume_log_is_flushed_every_frame_and_synced_at_most_once_a_second(seq, tmp_path, monkeypatch):
    from swarmtrack import tracking
    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(tracking.os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    seen = []
    real_record = tracking._frame_record

    def record(*args):   # each frame's line is in the file (flushed) before the next frame is scored
        seen.append((tmp_path / "run" / "progress.jsonl").read_text().count("\n"))
        return real_record(*args)
    monkeypatch.setattr(tracking, "_frame_record", record)
    monkeypatch.setattr(tracking._Log, "SYNC_SECONDS", 1e9)
    track_sequence(seq, "pf", seed=0, out_dir=tmp_path / "run", plots=False, exports=False, **FAST)
    assert seen == list(range(1, len(seq) + 1))
    assert len(synced) == 1                       # at the end only (result.json has its own atomic write)


def test_cli_evidence_scores_each_held_out_view(capsys, tmp_path):
    # --evidence: one more track per camera without it, whose model in that camera overlaps the view's
    # foreground (the likelihood's silhouette map, shadows and noise included) about as well as the true
    # pose does; a lost track would score near 0. Without the learned models the keypoint peer says why it
    # was skipped.
    from swarmtrack.evidence import foreground
    from swarmtrack.heldout_view import silhouette_iou
    seq = dataspec.open_dataset(SPEC)
    fg = foreground(seq)
    out = tmp_path / "e"
    assert main(["track", SPEC, "-a", "apf", "--budget", "300", "--out", str(out), "--no-plots", "--evidence",
                 "--quiet"]) == 0
    ev = json.loads((out / "result.json").read_text())["evidence"]
    views = ev["held_out_view"]["views"]
    assert sorted(views) == ["1", "2", "3", "4"]
    for v, r in views.items():
        c = int(v) - 1
        truth = silhouette_iou(seq.body, seq.ground_truth.poses, seq.cameras[c], lambda t: fg(t)[c])
        assert 0.6 * truth.mean() < r["mean_iou"] <= 1 and len(r["per_frame"]) == 6, (v, r["mean_iou"], truth)
        assert c + 1 not in r["tracked_with"] and len(r["tracked_with"]) == 3
    assert "distance" in ev["keypoint_peer"] or "swarmtrack fetch-models" in ev["keypoint_peer"]["skipped"]
    assert main(["track", SPEC, "-a", "apf", "--out", str(tmp_path / "f"), "--frames", "0:3", "--evidence"]) == 2
    assert "--evidence: track the whole sequence" in capsys.readouterr().err
