"""bench/bodytrack_peer.py without the real bodytrack: the skip path, argument checks, and (with a fake
bodytrack that writes poses.txt into its folder as the real one does) frame alignment and an untouched input."""
import hashlib
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from swarmtrack.datasets.brown import export_brown
from swarmtrack.synth import make_sequence

_PATH = Path(__file__).resolve().parents[1] / "bench" / "bodytrack_peer.py"
_spec = importlib.util.spec_from_file_location("bodytrack_peer", _PATH)
peer = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(peer)

# Like bodytrack: reads DIR NCAM NFRAMES ..., writes DIR/poses.txt, one line per frame from frame 0. Its poses
# are the folder's ground truth, with frame 2 moved 150 mm along x; it logs its arguments to $FAKE_LOG.
FAKE = """#!/bin/sh
echo "$@" > "$FAKE_LOG"
awk -v n="$3" 'NR == 3 {$4 += 150} NR <= n {print}' "$1/ground_truth_poses.txt" > "$1/poses.txt"
"""
# Like bodytrack when it cannot load its data: the error on stdout, exit status 0, no poses.
FAILING = """#!/bin/sh
echo "Error loading initialization data."
"""


def _script(path, text):
    path.write_text(text)
    path.chmod(0o755)
    return path


def _snapshot(folder):
    return {str(p.relative_to(folder)): (hashlib.sha1(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    seq = make_sequence(frames=4, seed=0, n_cameras=1, width=96, height=72, backgrounds=2)
    return export_brown(seq, tmp_path_factory.mktemp("brown") / "seq")


def test_cli_skips_without_a_binary(folder, tmp_path, capsys):
    assert peer.main([str(folder)]) == 0
    assert "skipping the bodytrack row: --bodytrack is not given" in capsys.readouterr().err
    assert peer.main(["--bodytrack", str(tmp_path / "missing"), str(folder)]) == 0
    captured = capsys.readouterr()
    assert "skipping the bodytrack row" in captured.err and "missing" in captured.err and captured.out == ""


def test_run_refuses_a_non_executable_binary(folder, tmp_path):
    plain = tmp_path / "bodytrack"
    plain.write_text(FAKE)
    with pytest.raises(ValueError, match="^binary: "):
        peer.run_bodytrack(plain, folder)


def test_scoring_aligns_frames_and_leaves_the_folder_alone(folder, tmp_path, monkeypatch, capsys):
    fake = _script(tmp_path / "bodytrack", FAKE)
    log = tmp_path / "args.txt"
    monkeypatch.setenv("FAKE_LOG", str(log))
    before = _snapshot(folder)
    r = peer.score_bodytrack(fake, folder, frames=3)
    args = log.read_text().split()
    assert args[0] != str(folder) and args[1:] == ["1", "3", "200", "5", "3", "2", "0"]
    # Row k is frame k: frames 0, 1 exact, frame 2 off by its 150 mm shift; frame 3 not asked for.
    assert r["frames"] == r["frames_scored"] == 3
    np.testing.assert_allclose(r["errors_mm"], [0, 0, 150], atol=1e-3)
    assert r["mean_error_mm"] == pytest.approx(50, abs=1e-3)
    assert r["frames_over_100mm"] == 1 and r["share_over_100mm"] == pytest.approx(1 / 3)
    assert peer.run_bodytrack(fake, folder).shape == (4, 31)

    out = tmp_path / "r.json"
    assert peer.main(["--bodytrack", str(fake), "--json", str(out), str(folder)]) == 0
    assert f"| {folder} | 37.5 | 1/4 (25%) |" in capsys.readouterr().out
    assert json.loads(out.read_text())[0]["errors_mm"][3] == pytest.approx(0, abs=1e-3)
    assert _snapshot(folder) == before


def test_a_failed_run_names_folder_status_and_last_line(folder, tmp_path, capsys):
    failing = _script(tmp_path / "bodytrack", FAILING)
    # A poses.txt in the input folder must not pass for the failed run's output.
    stale = folder / "poses.txt"
    stale.write_text((folder / "ground_truth_poses.txt").read_text())
    try:
        with pytest.raises(peer.BodytrackError, match="exit status 0.*Error loading initialization data"):
            peer.run_bodytrack(failing, folder)
        assert peer.main(["--bodytrack", str(failing), str(folder)]) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(folder) in err[0] and "exit status 0" in err[0]
    finally:
        stale.unlink()
