"""bench/evidence_demo.py without the models: it says what it needs, and names a folder it cannot open."""
import importlib.util
from pathlib import Path

from swarmtrack import models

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
