"""bench/speed_side_by_side.py on Brown folders, against a copy of this very build as the baseline (so the
ratios are of one build with itself), and its one-line refusals."""
import importlib.util
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import swarmtrack
from swarmtrack.datasets.brown import export_brown
from swarmtrack.synth import make_sequence

_PATH = Path(__file__).resolve().parents[1] / "bench" / "speed_side_by_side.py"
_spec = importlib.util.spec_from_file_location("speed_side_by_side", _PATH)
sbs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sbs)


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """This build as a baseline folder: its Python package with the compiled module copied in."""
    root = tmp_path_factory.mktemp("baseline")
    package = Path(swarmtrack.__file__).parent
    shutil.copytree(package, root / "swarmtrack", ignore=shutil.ignore_patterns("__pycache__", "_core*.so"))
    shutil.copy(swarmtrack._core.__file__, root / "swarmtrack")
    return root


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A 4-frame walk in the Brown layout."""
    return export_brown(make_sequence(frames=4, seed=0, n_cameras=2, width=128, height=96, backgrounds=2),
                        tmp_path_factory.mktemp("brown") / "walk")


def test_brown_folders_side_by_side(baseline, folder, tmp_path, capsys):
    out = tmp_path / "sbs.json"
    assert sbs.main(["--baseline", str(baseline), "--rounds", "1", "--brown", str(folder), "--json", str(out)]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| walk |")]
    assert len(rows) == 8  # four trackers on 1 and 2 threads
    medians = json.loads(out.read_text())["medians"]
    for name in ("pf", "apf", "psopf", "apsopf"):
        cell = medians[f"walk:{name}_threads_1"]
        assert cell["this"][f"{folder}:evaluations_threads_1"] == cell["baseline"][f"{folder}:evaluations_threads_1"]
        assert np.isfinite(cell["ratio"]) and cell["ratio"] > 0


def test_refusals(baseline, tmp_path, capsys):
    with pytest.raises(SystemExit):
        sbs.main(["--baseline", str(tmp_path)])
    assert f"--baseline {tmp_path}: no swarmtrack/_core*.so in it" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        sbs.main(["--baseline", str(baseline), "--brown", str(tmp_path)])
    assert f"--brown {tmp_path}: not a Brown-layout folder (no CALIB/ in it)" in capsys.readouterr().err


def test_preset_paper_runs_this_build_at_the_papers_settings(baseline, folder, tmp_path):
    # The baseline (this build) keeps its defaults, where APSOPF runs its whole budget; at the paper's
    # settings this build's APSOPF stops early, so it used fewer evaluations per frame.
    out = tmp_path / "sbs.json"
    argv = ["--baseline", str(baseline), "--rounds", "1", "--brown", str(folder), "--json", str(out)]
    assert sbs.main([*argv, "--preset", "paper"]) == 0
    record = json.loads(out.read_text())
    assert record["preset"] == "paper"
    cell = record["medians"]["walk:apsopf_threads_1"]
    key = f"{folder}:evaluations_threads_1"
    assert cell["baseline"][key] == 1000 and cell["this"][key] < 1000
