"""Experiment cells: skipping finished cells, refusing other configurations, local pool = Dask, sweeps."""
import numpy as np
import pytest

from swarmtrack import experiments as E
from swarmtrack.tracking import ConfigMismatch, poses_of

SPEC = "synthetic:backgrounds=4,frames=4,height=244,width=322"
SMALL = dict(seeds=2, budget=60)


def _cells(algorithms=("pf", "apsopf"), **kw):
    return E.comparison_cells(SPEC, algorithms=algorithms, **{**SMALL, **kw})


def _same(a, b):
    np.testing.assert_array_equal(poses_of(a), poses_of(b))
    np.testing.assert_array_equal(poses_of(a, "best_pose"), poses_of(b, "best_pose"))
    for key in ("error_mm", "error_weighted_mm", "iterations", "evaluations", "loglik_best"):
        assert [r[key] for r in a["frames"]] == [r[key] for r in b["frames"]], key


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    cells = _cells()
    # Two workers: the spawned process pool, one likelihood thread each on 2 cores.
    return out, cells, E.run_cells(cells, out, "local", workers=2, progress=False)


def test_one_result_file_per_cell_and_done_cells_are_skipped(local_run):
    out, cells, results = local_run
    assert len(results) == 4
    for c in cells:
        assert (c.folder(out) / "result.json").is_file() and (c.folder(out) / "poses.txt").is_file()
        assert results[c]["algorithm"] == c.algorithm and results[c]["seed"] == c.seed
    stamps = {c: (c.folder(out) / "result.json").stat().st_mtime_ns for c in cells}
    again = E.run_cells(cells, out, "local", progress=False)
    assert {c: (c.folder(out) / "result.json").stat().st_mtime_ns for c in cells} == stamps
    for c in cells:
        _same(again[c], results[c])


def test_a_lost_cell_is_recomputed_alone_and_identically(local_run, tmp_path):
    out, cells, results = local_run
    import shutil
    shutil.copytree(out, tmp_path / "copy")
    lost = cells[1]
    (tmp_path / "copy" / "cells" / lost.name / "result.json").unlink()
    stamps = {c: (c.folder(tmp_path / "copy") / "result.json").stat().st_mtime_ns for c in cells if c != lost}
    again = E.run_cells(cells, tmp_path / "copy", "local", progress=False)
    assert {c: (c.folder(tmp_path / "copy") / "result.json").stat().st_mtime_ns for c in cells if c != lost} == stamps
    _same(again[lost], results[lost])


def test_sweep_into_other_configuration_is_refused_before_any_work(local_run):
    out, cells, _ = local_run
    before = {p: p.read_bytes() for p in (out / "cells").rglob("*") if p.is_file()}
    with pytest.raises(ConfigMismatch, match="budget"):
        E.run_cells(_cells(budget=70), out, "local", progress=False)
    assert {p: p.read_bytes() for p in (out / "cells").rglob("*") if p.is_file()} == before


def test_dask_gives_the_same_results_as_the_local_pool(local_run, tmp_path):
    pytest.importorskip("distributed")
    _, cells, local = local_run
    dask = E.run_cells(cells, tmp_path, "dask", progress=False,
                       dask_options={"processes": False, "n_workers": 1})
    for c in cells:
        _same(dask[c], local[c])
        assert (c.folder(tmp_path) / "result.json").is_file()


def test_threads_do_not_change_results(local_run, tmp_path):
    _, cells, local = local_run
    c = cells[0]
    _same(E.run_cell(c, threads=2), local[c])


def test_worker_plan_does_not_oversubscribe():
    assert E.plan_workers(8, cores=2) == (2, 1)
    assert E.plan_workers(1, cores=2) == (1, 2)
    assert E.plan_workers(3, workers=1, cores=4) == (1, 4)
    for n in range(1, 9):
        w, t = E.plan_workers(n, cores=8)
        assert w * t <= 8


def test_executor_names():
    assert E.parse_executor("local") == ("local", None)
    assert E.parse_executor("dask") == ("dask", None)
    assert E.parse_executor("dask:tcp://10.0.0.1:8786") == ("dask", "tcp://10.0.0.1:8786")
    with pytest.raises(ValueError):
        E.parse_executor("dask:")


def test_sweep_cells():
    robust = E.robustness_cells(SPEC, [0.0, 1.5], algorithms=["pf", "apf"], seeds=2, budget=60)
    assert len(robust) == 8 and {c.group for c in robust} == {"noise-0", "noise-1.5"}
    assert {c.dataset for c in robust} == {"synthetic:backgrounds=4,frames=4,height=244,noise=0,width=322",
                                          "synthetic:backgrounds=4,frames=4,height=244,noise=1.5,width=322"}
    curve = E.budget_cells(SPEC, [250, 4000], algorithms=["apsopf"], seeds=[3, 4])
    assert [(c.budget, c.seed) for c in curve] == [(250, 3), (250, 4), (4000, 3), (4000, 4)]
    assert len({c.name for c in robust + curve}) == len(robust + curve)
    with pytest.raises(ValueError, match="synthetic"):
        E.robustness_cells("/data/brown", [0.5])
