"""bench/evidence_demo.py and evidence_reference_fit.py without the models: they say what they need, name a
folder they cannot open, and the reference fit finds a pose from its joints."""
import importlib.util
from pathlib import Path

import numpy as np

from swarmtrack import keypoints, models

_PATH = Path(__file__).resolve().parents[1] / "bench" / "evidence_demo.py"
_spec = importlib.util.spec_from_file_location("evidence_demo", _PATH)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def test_without_the_models_it_says_how_to_get_them(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SWARMTRACK_MODELS", str(tmp_path))
    assert bench.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "swarmtrack fetch-models" in err and "ai-edge-litert" in err


def test_a_folder_it_cannot_open_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(models, "available", lambda *a, **k: True)
    monkeypatch.setattr(models, "backend", lambda: "litert")
    assert bench.main([str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nothing" in err and "does not exist" in err


_PATH_FIT = Path(__file__).resolve().parents[1] / "bench" / "evidence_reference_fit.py"
_spec_fit = importlib.util.spec_from_file_location("evidence_reference_fit", _PATH_FIT)
fit = importlib.util.module_from_spec(_spec_fit)
_spec_fit.loader.exec_module(fit)


def test_reference_fit_finds_a_pose_with_the_peers_joints(body):
    truth = body.default_pose()
    truth[[3, 4]] = [200.0, -100.0]
    truth[2] = 0.4
    truth[[16, 22]] = 0.3                                  # arms out a little
    target = keypoints.model_points(body, truth[None])
    got = fit.fit_poses(body, target, body.default_pose())
    err = np.linalg.norm(keypoints.model_points(body, got) - target, axis=-1)
    assert err.max() < 5.0


def test_reference_fit_says_what_it_needs(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SWARMTRACK_MODELS", str(tmp_path))
    assert fit.main([str(tmp_path)]) == 2
    assert "swarmtrack fetch-models" in capsys.readouterr().err
