"""``sweep(...)``: the whole grid (or Monte Carlo table) of a scenario, each run a
co-simulation in a Dask worker process; an embedded LocalCluster by default, or an existing
Dask cluster given its scheduler address."""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import time as _time
from collections.abc import Callable
from pathlib import Path

from ..cosim.errors import CosimError
from ..files import write_json
from ..scenario.errors import ScenarioError
from .runner import finished_row, prepare_system, run_one
from .spec import (
    RunSpec,
    SweepError,
    parse_param,
    parse_swap_values,
    parse_vary,
    run_table,
)
from .table import SweepTable, make_table, write_csv

Progress = Callable[[int, int, dict], None]


def sweep(scenario, out, params=(), vary=(), samples: int | None = None, seed: int = 0,
          swaps=(), overrides=(), workers: int = 2, scheduler: str | None = None,
          connect_timeout: float = 10.0, keep_results: bool = True,
          progress: Progress | None = None, warn=None) -> SweepTable:
    """Run a scenario over a grid of parameter values or Monte Carlo samples.

    Parameters
    ----------
    scenario : str or Path
        Scenario TOML file.
    out : str or Path
        Output folder: ``sweep.csv``, ``sweep.json``, ``runs/<key>/`` per run. Runs completed
        in an earlier sweep into the same folder (same scenario text, overrides and values)
        are not run again.
    params : sequence of str or (str, sequence)
        ``"NAME.PARAM=V1,V2,..."`` or ``(NAME.PARAM, values)``: the full grid is run.
    vary : sequence of str or (str, Distribution)
        ``"NAME.PARAM=uniform(a,b)"`` (also ``normal(mu,sigma)``, ``loguniform(a,b)``,
        ``choice(v1,...)``); ``samples`` draws of each, the same draws at every grid point.
    samples, seed : int (optional), int
        Monte Carlo samples; the seed of numpy's Generator (same seed, same sample table).
    swaps : sequence of str or (str, sequence)
        ``"COMPONENT=FMU1,FMU2"``: FMU alternatives, a grid dimension (column COMPONENT.fmu).
    overrides : sequence of str
        ``--set``-style overrides applied to every run (before the swept values).
    workers : int
        Worker processes of the embedded LocalCluster (one thread each: FMUs hold the GIL);
        0 runs every co-simulation in this process, one after the other.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); ``workers`` is ignored.
    connect_timeout, keep_results : float, bool
        s to wait for the scheduler; keep every run's ``results.csv``.
    progress : callable, optional
        ``progress(done, total, row)`` after each run (skipped runs included).
    warn : callable, optional
        ``warn(text)`` for each warning of the runs' preparation, as ``ehst run`` warns.

    Returns
    -------
    SweepTable
        One row per run, in the table's order.

    Raises
    ------
    SweepError
        Before any run: malformed option, empty value list, malformed distribution, unknown
        component or parameter, a value the FMU refuses, unreachable scheduler.
    """
    scenario, out, overrides = Path(scenario).resolve(), Path(out), tuple(overrides)
    dims = _dimensions(params, swaps, vary, workers, scheduler)  # grid, alternatives, dists
    pins, runs = _pinned_runs(scenario, overrides, *dims, samples, seed, scheduler is None,
                              warn)
    header = {"scenario": str(scenario), "overrides": list(overrides), **_dimensions_json(
        *dims, samples, seed), "engine": _engine_json(scheduler, workers), "fmus": _pins_json(pins)}
    names = _param_names(*dims)
    with _client(scheduler, workers, connect_timeout) as client:
        rows = _execute(client, scenario, overrides, runs, out, keep_results, progress, pins,
                        lambda rows: _write(out, header, names, rows))
    return _write(out, header, names, rows)


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int, timeout: float):
    """A Dask client (None: the runs go in this process), closed (with an own cluster) after."""
    client = _connect(scheduler, workers, timeout) if (scheduler or workers) else None
    try:
        yield client
    finally:
        if client is not None:
            _close(client, own_cluster=scheduler is None)


def _dimensions(params, swaps, vary, workers, scheduler) -> tuple[list, list, list]:
    """The grid (name, values), the FMU alternatives (component, FMUs: paths made absolute)
    and the distributions (name, Distribution) of ``sweep``'s options (SweepError if one, or
    ``workers``, is malformed)."""
    if workers < 0 or (scheduler is None and not isinstance(workers, int)):
        raise SweepError(f"--workers: expected a number of processes >= 0, got {workers}")
    grid = [parse_param(p) if isinstance(p, str) else (p[0], tuple(p[1])) for p in params]
    alternatives = [parse_swap_values(s) if isinstance(s, str) else (s[0], tuple(s[1]))
                    for s in swaps]
    alternatives = [(c, tuple(_absolute_fmu(f) for f in fmus)) for c, fmus in alternatives]
    dists = [parse_vary(v) if isinstance(v, str) else tuple(v) for v in vary]
    return grid, alternatives, dists


def _param_names(grid, alternatives, dists) -> list[str]:
    """The columns of the swept values in sweep.csv."""
    return [f"{c}.fmu" for c, _ in alternatives] + [n for n, _ in grid] + [n for n, _ in dists]


def _engine_json(scheduler: str | None, workers: int) -> dict:
    return ({"scheduler": scheduler} if scheduler else
            {"local_workers": workers} if workers else {"in_process": True})


def _pins_json(pins: dict) -> dict:
    return {f"{c}={name}": path for (c, name), path in pins.items()}


def _dimensions_json(grid, alternatives, dists, samples, seed) -> dict:
    return {"grid": {n: list(v) for n, v in grid},
            "swaps": {c: list(f) for c, f in alternatives},
            "vary": {n: str(d) for n, d in dists}, "samples": samples, "seed": seed}


def _pinned_runs(scenario: Path, overrides, grid, alternatives, dists, samples, seed,
                 local: bool, warn=None) -> tuple[dict, list[RunSpec]]:
    """The FMU files pinned for a local sweep and the checked run table (the warnings of its
    preparation told to ``warn``).

    On this machine every run uses FMU files built once here, before the first run: workers
    never build (two builds of one FMU at once race), a source edit during a long sweep
    cannot mix FMU versions, and a run is "finished" only for the same FMU files (they are
    in the run keys); a remote cluster's workers resolve their own built-in FMUs."""
    pins = pinned_fmus(scenario, overrides, alternatives) if local else {}
    fingerprint = _fingerprint(scenario, overrides, sorted(pins.values()))
    runs = run_table(grid, alternatives, dists, samples, seed, fingerprint)
    for note in check_runs(scenario, overrides, runs, grid, alternatives, dists):
        if warn is not None:
            warn(note)
    return pins, runs


def check_runs(scenario: Path, overrides, runs, grid, alternatives, dists) -> list[str]:
    """Load and check the scenario for every distinct swept value (others at the first run's
    values) against the FMUs' model descriptions; raise one SweepError with every problem;
    the warnings of the preparations (each once)."""
    first = runs[0]
    variants = [(first.overrides, first.swaps)]
    for name, values in grid + [(n, d.args) for n, d in dists if d.kind == "choice"]:
        for value in values:
            variants.append((tuple((k, value if k == name else v) for k, v in first.overrides),
                             first.swaps))
    for component, fmus in alternatives:
        for fmu in fmus:
            variants.append((first.overrides, tuple((c, fmu if c == component else f)
                                                    for c, f in first.swaps)))
    problems: dict[str, None] = {}
    notes: dict[str, None] = {}
    seen = set()
    for values, swaps in variants:
        signature = repr((values, swaps))
        if signature in seen:
            continue
        seen.add(signature)
        try:
            prepared = prepare_system(scenario, list(overrides) + list(values), swaps)
            notes.update(dict.fromkeys(prepared.notes))
        except (ScenarioError, CosimError) as error:
            for line in str(error).splitlines():
                problems.setdefault(line.replace("--set ", "--param "), None)
    if problems:
        raise SweepError("\n".join(problems))
    return list(notes)


def pinned_fmus(scenario: Path, overrides, alternatives) -> dict:
    """``(component, built-in name) -> .fmu path`` of every built-in FMU a run may use."""
    from ..cosim.interface import FmuLoadError
    from ..cosim.system import builtin_or_file
    from ..fmi.build import BuildError, builtin_fmu
    from ..runs.loading import load_any
    from ..scenario.paths import is_fmu_path

    try:
        base = load_any(scenario, list(overrides))
        pins = {(c.name, c.builtin): str(builtin_or_file(c)) for c in base.components
                if c.builtin is not None}
        for component, fmus in alternatives:
            for fmu in fmus:
                if not is_fmu_path(fmu) and component in {c.name for c in base.components}:
                    pins[(component, fmu)] = str(builtin_fmu(fmu))
    except (ScenarioError, BuildError, FmuLoadError) as error:
        raise SweepError(str(error)) from None
    return pins


def _swaps_for(run: RunSpec, pins: dict) -> list:
    """The run's swaps with every built-in FMU replaced by its pinned file."""
    chosen = dict(run.swaps)
    swaps = {component: path for (component, name), path in pins.items()
             if component not in chosen}
    for component, fmu in chosen.items():
        swaps[component] = pins.get((component, fmu), fmu)
    return list(swaps.items())


def _execute(client, scenario, overrides, runs: list[RunSpec], out: Path, keep_results,
             progress, pins, checkpoint) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    rows: dict[int, dict] = {}
    pending = []
    for run in runs:
        earlier = finished_row(out / "runs" / run.key)
        if earlier is not None:
            rows[run.index] = _row(run, earlier, skipped=True)
        else:
            pending.append(run)
    total, done = len(runs), len(rows)
    if progress is not None and rows:
        for row in rows.values():
            progress(done, total, row)
    arguments = {run.index: (str(scenario), list(overrides) + list(run.overrides),
                             _swaps_for(run, pins), str((out / "runs" / run.key).resolve()),
                             keep_results) for run in pending}
    by_index = {run.index: run for run in pending}
    last_write = 0.0

    def finish(index: int, result: dict) -> None:
        nonlocal done, last_write
        rows[index] = _row(by_index[index], result, skipped=False)
        done += 1
        if progress is not None:
            progress(done, total, rows[index])
        if _time.monotonic() - last_write > 2.0:
            checkpoint([rows[i] for i in sorted(rows)])
            last_write = _time.monotonic()

    if client is None:
        for index, args in arguments.items():
            finish(index, run_one(*args))
    else:
        from dask.distributed import as_completed

        futures = {client.submit(run_one, *args, pure=False,
                                 key=f"ehst-run-{by_index[index].key}-{index}"): index
                   for index, args in arguments.items()}
        for future in as_completed(futures):
            index = futures[future]
            # A worker that dies (or any Dask failure) makes this run's row, never the sweep's.
            try:
                result = future.result()
            except Exception as error:  # noqa: BLE001 - the Dask boundary, see above
                result = {"status": "failed", "error": f"{type(error).__name__}: {error}",
                          "wall_time_s": None, "metrics": None}
            finish(index, result)
    return [rows[i] for i in sorted(rows)]


def _row(run: RunSpec, result: dict, skipped: bool) -> dict:
    return {"run": run.index, "values": run.values, "key": run.key, "skipped": skipped,
            "status": result.get("status"), "error": result.get("error"),
            "wall_time_s": result.get("wall_time_s"), "metrics": result.get("metrics")}


def _write(out: Path, header: dict, param_names, rows) -> SweepTable:
    table = make_table(param_names, rows)
    write_csv(table, out / "sweep.csv")
    write_json(out / "sweep.json", {**header, "columns": list(table.columns), "runs": [
        {**{k: v for k, v in row.items() if k != "values"}, "values": dict(row["values"])}
        for row in rows]})
    return table


def _connect(scheduler: str | None, workers: int, timeout: float):
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as error:
            raise SweepError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler "
                             f"within {timeout:g} s ({error})") from None
    # Two Dask defaults slow the co-simulation's Python loop in a worker (measured, see
    # docs/performance.md, benchmark 4): the nanny's MALLOC_TRIM_THRESHOLD_=65536 (glibc then
    # returns heap memory at almost every free: a plant step took 19.3 instead of 11.9 us),
    # and the statistical profiler sampling the task's stack every 10 ms (a profiled 10-s run
    # took 10.3 s with it, 7.8 s without). Workers are spawned with the config of this moment.
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                          "distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster)


def _close(client, own_cluster: bool) -> None:
    cluster = client.cluster if own_cluster else None
    client.close()
    if cluster is not None:
        cluster.close()


def _absolute_fmu(fmu: str) -> str:
    from ..scenario.paths import is_fmu_path

    return str(Path(fmu).resolve()) if is_fmu_path(fmu) else fmu


def _fingerprint(scenario: Path, overrides, fmus=()) -> str:
    try:
        text = scenario.read_text(encoding="utf-8")
    except OSError as error:
        raise SweepError(f"{scenario}: cannot read the scenario: "
                         f"{error.strerror or error}") from None
    data = json.dumps([text, [str(o) for o in overrides], list(fmus)])
    return hashlib.sha256(data.encode()).hexdigest()
