"""Experiments: (data set x strategy x seed) cells run on a local process pool or a Dask cluster.

Each cell is one `track_sequence` run and owns one folder, `OUT/cells/[GROUP/]ALGORITHM-seedS/`, whose
`result.json` (with `poses.txt`) is written atomically when the cell finishes. A cell whose result exists
with the same configuration is skipped, so an interrupted sweep resumes and loses nothing; a folder from
another configuration is refused before any work starts.

Executors:
- "local" (default): a process pool of min(cells, cores) workers, each cell's likelihood given
  cores // workers threads, so cores are not oversubscribed. Workers write their cell folders themselves
  (with per-frame resume inside a cell).
- "dask": a `distributed.LocalCluster` (one single-threaded worker process per core);
  "dask:tcp://HOST:PORT": an existing scheduler. Workers compute and return the result; this process writes
  the cell folder, so workers need no shared file system (only swarmtrack and, for a path data set, the data
  at the same path).
Results do not depend on the executor or the thread count: the trackers' random numbers are keyed by
(seed, frame, particle, iteration, draw), never by thread or process.

Sweeps: the comparison (strategies x seeds), the robustness experiment (synthetic noise levels) and the
budget curve (evaluations per frame); `compare` runs any of them and writes the report.
"""
from __future__ import annotations

import json
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field, replace
from pathlib import Path

from swarmtrack import dataspec
from swarmtrack.tracking import (
    ALGORITHMS,
    PROGRESS_FILE,
    RESULT_FILE,
    ConfigMismatch,
    _read_progress,
    check_algorithm,
    config_differences,
    load_result,
    make_config,
    track_sequence,
    write_result_dir,
)

PAPER_CONFIGURATION = {"budget": 1000, "cameras": 4}
DEFAULT_BUDGETS = (250, 500, 1000, 2000, 4000)
DEFAULT_NOISE_LEVELS = (0.0, 0.5, 1.0, 1.5)


@dataclass(frozen=True)
class Cell:
    """One run: a data set spec, a strategy, a seed, a budget, frames; group names its sweep point."""
    dataset: str
    algorithm: str
    seed: int
    budget: int = 1000
    frames: object = None                      # None, N or (start, stop)
    options: tuple = ()                        # sorted (name, value) tracker options
    load_options: tuple = ()                   # sorted (name, value) for swarmtrack.datasets.load
    likelihood_options: tuple = ()
    preset: str = "default"                    # swarmtrack.presets
    group: str = ""                            # "" (the comparison), "noise-0.5", "budget-250", ...
    sweep: dict = field(default=None, compare=False, hash=False)   # the sweep value(s), for the report

    @property
    def name(self) -> str:
        return (self.group + "/" if self.group else "") + f"{self.algorithm}-seed{self.seed}"

    def folder(self, out_dir) -> Path:
        return Path(out_dir) / "cells" / self.name

    def open(self):
        return dataspec.open_dataset(self.dataset, dict(self.load_options))

    def config(self, seq=None) -> dict:
        seq = seq if seq is not None else self.open()
        return make_config(seq, self.algorithm, self.seed, self.budget, self.frames, dict(self.options),
                           dict(self.likelihood_options), dataspec.canonical(self.dataset, dict(self.load_options)),
                           self.preset)


def run_cell(cell: Cell, threads: int = 1, folder=None) -> dict:
    """Run one cell in this process (the task every executor runs); with folder, write the cell's files."""
    seq = cell.open()
    return track_sequence(seq, cell.algorithm, seed=cell.seed, threads=threads, budget=cell.budget,
                          out_dir=folder, frames=cell.frames, progress=False, plots=False, exports=False,
                          likelihood_options=dict(cell.likelihood_options),
                          dataset=dataspec.canonical(cell.dataset, dict(cell.load_options)), preset=cell.preset,
                          **dict(cell.options))


def _status(cell: Cell, out_dir, seq_cache) -> str:
    """'done', 'partial' or 'new'; ConfigMismatch when the folder holds another configuration."""
    folder = cell.folder(out_dir)
    if not (folder / RESULT_FILE).exists() and not (folder / PROGRESS_FILE).exists():
        return "new"
    key = (cell.dataset, cell.load_options)
    if key not in seq_cache:
        seq_cache[key] = cell.open()
    config = cell.config(seq_cache[key])
    if (folder / RESULT_FILE).exists():
        old = load_result(folder).get("config", {})
        state = "done"
    else:
        old, _ = _read_progress(folder / PROGRESS_FILE)
        state = "partial"
    diff = config_differences(old, config)
    if diff:
        raise ConfigMismatch(f"{folder} holds a run of another configuration ({'; '.join(diff)}); "
                             "use another output folder")
    return state


def parse_executor(executor: str):
    """'local' | 'dask' | 'dask:ADDRESS' -> (kind, address)."""
    executor = (executor or "local").strip()
    if executor == "local":
        return "local", None
    if executor == "dask":
        return "dask", None
    if executor.startswith("dask:") and len(executor) > 5:
        return "dask", executor[5:]
    raise ValueError(f"unknown executor {executor!r} (expected local, dask or dask:tcp://HOST:PORT)")


def plan_workers(n_cells, workers=None, cores=None):
    """(processes, likelihood threads per cell) that keep processes x threads within the cores."""
    cores = cores or os.cpu_count() or 1
    workers = max(1, min(n_cells, workers or cores))
    return workers, max(1, cores // workers)


def run_cells(cells, out_dir, executor="local", workers=None, threads=None, progress=True, dask_options=None):
    """Run every cell not done yet; returns {cell: result} for all cells (done ones loaded from disk)."""
    out_dir = Path(out_dir)
    kind, address = parse_executor(executor)
    cells = list(dict.fromkeys(cells))
    seq_cache = {}
    status = {c: _status(c, out_dir, seq_cache) for c in cells}      # refuses mismatches before any work
    results = {c: load_result(c.folder(out_dir)) for c in cells if status[c] == "done"}
    pending = [c for c in cells if status[c] != "done"]
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(cells), initial=len(cells) - len(pending), desc="cells", unit="cell",
                   file=sys.stderr, dynamic_ncols=True)

    def finished(cell, result):
        results[cell] = result
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(f"{cell.name}: {result['mean_error_weighted_mm']:.1f} mm", refresh=True)

    try:
        if pending and kind == "local":
            _run_local(pending, out_dir, workers, threads, finished)
        elif pending:
            _run_dask(pending, out_dir, address, workers, threads, finished, dask_options or {})
    finally:
        if bar is not None:
            bar.close()
    return {c: results[c] for c in cells}


def _in_cell(exc, cell):
    """The worker's exception with the cell named (same type where it can be rebuilt, so bad input stays one line)."""
    try:
        return type(exc)(f"cell {cell.name}: {exc}")
    except Exception:
        return RuntimeError(f"cell {cell.name}: {type(exc).__name__}: {exc}")


def _run_local(cells, out_dir, workers, threads, finished):
    n, per_cell = plan_workers(len(cells), workers)
    per_cell = threads or per_cell
    if n == 1:
        for c in cells:
            finished(c, run_cell(c, per_cell, c.folder(out_dir)))
        return
    import multiprocessing
    # spawn: the parent may hold the core's thread pools, which a forked child must not inherit.
    with ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(run_cell, c, per_cell, str(c.folder(out_dir))): c for c in cells}
        try:
            todo = set(futures)
            while todo:
                done, todo = wait(todo, return_when=FIRST_COMPLETED)
                for f in done:
                    c = futures[f]
                    try:
                        finished(c, f.result())
                    except Exception as exc:
                        raise _in_cell(exc, c) from exc
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _run_dask(cells, out_dir, address, workers, threads, finished, dask_options):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ValueError("the dask executor needs dask[distributed]: pip install 'swarmtrack[dask]'") from None
    cluster = None
    if address is None:
        n, _ = plan_workers(len(cells), workers)
        options = {"n_workers": n, "threads_per_worker": 1, "processes": True, "dashboard_address": None}
        options.update(dask_options)
        cluster = LocalCluster(**options)
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout=dask_options.get("timeout", 30))
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        per_cell = threads or 1
        futures = [client.submit(run_cell, c, per_cell, None, pure=False) for c in cells]
        by_key = {f.key: c for f, c in zip(futures, cells)}
        for f in as_completed(futures):
            c = by_key[f.key]
            try:
                result = f.result()
            except Exception as exc:
                raise _in_cell(exc, c) from exc
            write_result_dir(c.folder(out_dir), result, plots=False, exports=False)
            finished(c, result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# -------------------------------------------------------------------------------------------- the sweeps

def _seeds(seeds):
    return list(range(int(seeds))) if isinstance(seeds, int) else [int(s) for s in seeds]


def _items(d):
    return tuple(sorted((d or {}).items()))


def comparison_cells(dataset, algorithms=ALGORITHMS, seeds=5, budget=1000, frames=None, options=None,
                     load_options=None, likelihood_options=None, preset="default"):
    algorithms = [check_algorithm(a) for a in algorithms]
    frames = tuple(frames) if isinstance(frames, (list, tuple)) else frames     # cells are hashable
    return [Cell(str(dataset), a, s, int(budget), frames, _items(options), _items(load_options),
                 _items(likelihood_options), preset, "", {"budget": int(budget)})
            for a in algorithms for s in _seeds(seeds)]


def robustness_cells(dataset, noise_levels=DEFAULT_NOISE_LEVELS, **kw):
    """The comparison at each synthetic noise level (the sequence re-rendered with more nuisances)."""
    if not dataspec.is_synthetic(dataset):
        raise ValueError("the robustness experiment re-renders the sequence at other noise levels, so it needs "
                         "the synthetic data set (synthetic[:...]), not a recorded one")
    settings = dataspec.parse_synthetic(dataset)
    cells = []
    for level in noise_levels:
        spec = dataspec.synthetic_spec(**{**settings, "noise": f"{float(level):g}"})
        cells += [replace(c, group=f"noise-{float(level):g}", sweep={"noise": float(level)})
                  for c in comparison_cells(spec, **kw)]
    return cells


def budget_cells(dataset, budgets=DEFAULT_BUDGETS, **kw):
    """The comparison at each budget (likelihood evaluations per frame)."""
    cells = []
    for b in budgets:
        kw2 = {**kw, "budget": int(b)}
        cells += [replace(c, group=f"budget-{int(b)}", sweep={"budget": int(b)})
                  for c in comparison_cells(dataset, **kw2)]
    return cells


def compare(dataset, algorithms=ALGORITHMS, seeds=5, out_dir="compare-out", executor="local", budget=1000,
            frames=None, workers=None, threads=None, noise_levels=None, budgets=None, options=None,
            load_options=None, likelihood_options=None, report=True, video=True, progress=True,
            dask_options=None, preset="default") -> dict:
    """Run the comparison (and, when asked, the robustness and budget sweeps) and write the report.

    dataset: a path or a synthetic spec (see swarmtrack.dataspec); seeds: a count or a list. Returns
    {"comparison": {cell: result}, "robustness": {...}, "budget": {...}, "report": path or None}.
    """
    dataspec.check(dataset)
    common = dict(algorithms=algorithms, seeds=seeds, frames=frames, options=options, load_options=load_options,
                  likelihood_options=likelihood_options, preset=preset)
    main = comparison_cells(dataset, budget=budget, **common)
    robust = robustness_cells(dataset, noise_levels, budget=budget, **common) if noise_levels else []
    curve = budget_cells(dataset, budgets, **common) if budgets else []
    t0 = time.perf_counter()
    results = run_cells(main + robust + curve, out_dir, executor, workers, threads, progress, dask_options)
    out = {"comparison": {c: results[c] for c in main}, "robustness": {c: results[c] for c in robust},
           "budget": {c: results[c] for c in curve}, "seconds": time.perf_counter() - t0, "report": None}
    if report:
        from swarmtrack.report import write_report
        seq = dataspec.open_dataset(dataset, load_options)
        out["report"] = write_report(out_dir, seq, out["comparison"], robustness=out["robustness"],
                                     budget_curve=out["budget"], video=video, progress=progress,
                                     settings={"dataset": dataspec.canonical(dataset, load_options),
                                               "executor": executor, "sweep_seconds": out["seconds"]})
    return out


def summary_json(results: dict) -> str:
    """{cell name: mean errors} of a results dict, for logs."""
    return json.dumps({c.name: {"error_weighted_mm": r["mean_error_weighted_mm"], "error_mm": r["mean_error_mm"]}
                       for c, r in results.items()}, indent=1)
