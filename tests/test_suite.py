"""The accuracy suite on a short camouflaged walk (masks with holes from background differencing): the
default trackers stay on the subject, cells resume, and the table reads as it should."""
import json

import numpy as np
import pytest

from swarmtrack import suite

FRAMES = 25
# Measured (25 frames, default preset with the foreground and floor terms, commit a1c9bba): run means over
# tracker seeds 1-10 APF 14.7-20.3 mm (median 17.6), PSOPF 18.0-23.3 (20.5), APSOPF 18.6-24.6 (21.7), PF
# 31.6-39.9 (34.5); the bounds are about twice the medians, so losing the subject fails them.
BOUNDS_MM = {"apf": 35.0, "psopf": 40.0, "apsopf": 40.0, "pf": 70.0}


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("suite")
    return out, suite.run_suite(out, sequences=["walk-camouflage"], seeds=3, frames=FRAMES, progress=lambda s: None)


@pytest.mark.parametrize("name", suite.TRACKERS)
def test_default_trackers_stay_on_the_subject(result, name):
    _, r = result
    means = [r["cells"][("walk-camouflage", name, seed)]["mean_mm"] for seed in (1, 2, 3)]
    assert np.median(means) < BOUNDS_MM[name], np.round(means, 1)


def test_cells_resume_and_refuse_another_configuration(result):
    out, r = result
    cell = out / "cells" / "walk-camouflage" / "apf-s1.json"
    before = cell.stat().st_mtime_ns
    again = suite.run_suite(out, sequences=["walk-camouflage"], trackers=["apf"], seeds=1, frames=FRAMES,
                            progress=lambda s: None)
    assert cell.stat().st_mtime_ns == before  # read back, not recomputed
    assert again["cells"][("walk-camouflage", "apf", 1)] == r["cells"][("walk-camouflage", "apf", 1)]
    with pytest.raises(ValueError, match="a cell of another configuration"):
        suite.run_suite(out, sequences=["walk-camouflage"], trackers=["apf"], seeds=1, frames=FRAMES,
                        preset="paper", progress=lambda s: None)
    later = suite.run_suite(out, sequences=["walk-camouflage"], trackers=["apf"], seeds=1, first_seed=3,
                            frames=FRAMES, progress=lambda s: None)
    assert list(later["cells"]) == [("walk-camouflage", "apf", 3)]
    assert later["cells"][("walk-camouflage", "apf", 3)] == r["cells"][("walk-camouflage", "apf", 3)]
    stamp = json.loads((out / "data" / "walk-camouflage" / "suite.json").read_text())
    assert stamp["frames"] == FRAMES


def test_table_rows(result):
    _, r = result
    rows = {(x["sequence"], x["tracker"]): x for x in r["table"]}
    apf = rows[("walk-camouflage", "apf")]
    means = [r["cells"][("walk-camouflage", "apf", s)]["mean_mm"] for s in (1, 2, 3)]
    assert apf["seeds"] == 3 and apf["mean_mm"] == pytest.approx(np.mean(means))
    assert apf["std_mm"] == pytest.approx(np.std(means, ddof=1))
    text = suite.markdown(r["table"])
    assert text.splitlines()[0] == "| sequence | PF | APF | PSOPF | APSOPF |"
    assert "| walk-camouflage | " in text and "| **mean** | " in text


def test_lost_run_and_bad_names():
    assert suite.lost_run([50, 120, 130, 90, 101, 102, 103]) == 3
    assert suite.cell_stats([50, 150])["over_100mm"] == 0.5
    with pytest.raises(ValueError, match="suite sequence 'nope': expected one of walk"):
        suite.sequence_named("nope")
