"""bench/accuracy_suite.py end to end on one short sequence: the table, the plot, the skipped bodytrack row
and bad options."""
import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "accuracy_suite.py"


def _script():
    spec = importlib.util.spec_from_file_location("accuracy_suite", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_one_sequence_writes_the_table_and_skips_bodytrack(tmp_path, capsys):
    out = tmp_path / "suite"
    args = ["--out", str(out), "--sequences", "walk-camouflage", "--frames", "8", "--seeds", "2", "--trackers",
            "apf", "--option", "apf:layers=4"]
    assert _script().main(args) == 0
    captured = capsys.readouterr()
    assert "bodytrack rows are skipped" in captured.err
    rows = json.loads((out / "table.json").read_text())
    assert [(r["sequence"], r["tracker"], r["seeds"]) for r in rows] == [("walk-camouflage", "apf", 2)]
    cell = json.loads((out / "cells" / "walk-camouflage" / "apf-s1.json").read_text())
    assert cell["config"]["options"]["layers"] == "4"  # the option reached the tracker's configuration
    assert len(cell["errors_mm"]) == 7  # frames 1-7
    assert (out / "suite.png").stat().st_size > 0 and "| walk-camouflage |" in (out / "table.md").read_text()


def test_bad_options_are_one_line_and_status_2(tmp_path, capsys):
    script = _script()
    assert script.main(["--out", str(tmp_path), "--option", "apf-layers"]) == 2
    assert "expected TRACKER:KEY=VALUE" in capsys.readouterr().err
    assert script.main(["--out", str(tmp_path), "--sequences", "nope"]) == 2
    assert "suite sequence 'nope'" in capsys.readouterr().err
