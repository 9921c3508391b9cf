"""Comparing controllers on one scenario: each controller is swapped into the scenario's
``controller`` component and run into ``OUT/<name>/`` (in this process, or in ``jobs`` spawned
processes), then scored with the scenario's ``[metrics]``.

A signal stops every run at its next communication point (each keeps its files) and raises
:class:`~ehst.runs.single.RunInterrupted` once all have ended.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from ..cosim.result import Outcome, RunResult
from ..scenario.errors import Problem, ScenarioError
from .preparing import prepare
from .single import RunInterrupted, run_into

__all__ = ["Controller", "ControllerRun", "WorkerPool", "check_comparable",
           "controller_system", "run_controllers"]


class Controller(NamedTuple):
    """A controller to compare: as given (built-in name or .fmu path), its checked system and
    its label (the FMU's model name)."""

    given: str
    system: object
    label: str


class ControllerRun(NamedTuple):
    """How one controller's run ended: its ``outcome`` (None: not started, a signal came
    first); ``message`` why it did not complete; ``metrics`` of a completed run; its
    ``result`` (rows) if it completed."""

    outcome: Outcome | None
    message: str
    metrics: dict | None
    result: RunResult | None = None

    @property
    def completed(self) -> bool:
        return self.outcome is Outcome.COMPLETED


def check_comparable(scenario) -> None:
    """ScenarioError unless ``scenario`` has a 'controller' component and a [metrics] table."""
    if not any(c.name == "controller" for c in scenario.components):
        raise ScenarioError([Problem(scenario.source, "components.controller",
                                     "compare swaps each controller into the component "
                                     "'controller': expected one in the scenario")])
    if not scenario.metrics.enabled:
        raise ScenarioError([Problem(scenario.source, "metrics", "compare needs a [metrics] "
                                     "table (which signals to score)")])


def controller_system(scenario_path: Path, overrides, given: str):
    """The run of the scenario with ``given`` swapped into 'controller', prepared
    (:func:`.preparing.prepare`: a :class:`~.preparing.PreparedRun`)."""
    return prepare(scenario_path, overrides, [("controller", given)])


def run_controllers(scenario_path: Path, overrides, controllers: dict[str, Controller],
                    out: Path, jobs: int = 1, progress_for=None,
                    pool: WorkerPool | None = None) -> dict[str, ControllerRun]:
    """name -> :class:`ControllerRun`, each run into ``out/<name>``; in ``jobs`` processes if
    more than 1 (those of ``pool`` if given, already started). ``progress_for(label,
    duration)``: a progress callable (or None) per run in this process."""
    if pool is not None:
        return pool.run(scenario_path, overrides, controllers, out)
    jobs = min(jobs, len(controllers))
    if jobs == 1:
        runs = {}
        for name, (_given, system, label) in controllers.items():
            sim = system.scenario.simulation
            progress = (progress_for(f"{Path(scenario_path).name} [{label}]",
                                     sim.stop_time - sim.start_time)
                        if progress_for is not None else None)
            runs[name] = _controller_run(run_into(system, out / name, progress=progress))
        return runs
    with WorkerPool(jobs) as pool:
        return pool.run(scenario_path, overrides, controllers, out)


class WorkerPool:
    """``jobs`` spawned processes for controller runs (a context manager).

    Entering it starts the processes and warms each up (ehst imported, numba's CPU target
    initialised: about 1 s, measured), so that they start while this process still checks
    the controllers. Inside the block SIGINT and SIGTERM stop every run at its next
    communication point (:class:`~ehst.cosim.stopping.SignalRelay`).
    """

    def __init__(self, jobs: int):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        from ..cosim.stopping import SignalRelay, start_relayed_worker

        self.jobs = jobs
        context = multiprocessing.get_context("spawn")
        self.relay = SignalRelay(context)
        self.executor = ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                                            initializer=start_relayed_worker,
                                            initargs=(self.relay.shared,))

    def __enter__(self) -> WorkerPool:
        self.relay.__enter__()
        try:
            with self.relay.spawning():  # the workers start with SIGINT and SIGTERM ignored
                for _ in range(self.jobs):  # one process per submission while none is idle
                    self.executor.submit(_warm_up)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc_info) -> None:
        try:
            self.executor.shutdown(wait=True)
        finally:
            self.relay.__exit__(*exc_info)

    def run(self, scenario_path, overrides, controllers, out: Path) -> dict:
        """Run every controller in the processes; name -> :class:`ControllerRun`."""
        import sys
        from concurrent.futures import CancelledError
        from concurrent.futures.process import BrokenProcessPool

        from ..cosim.recorder import read_results_csv

        relay, runs = self.relay, {}
        if relay() is not None:  # a signal while the controllers were checked: no run
            raise RunInterrupted(relay(), f": no run started; {out} holds nothing new")
        futures = {name: self.executor.submit(_controller_worker, str(scenario_path),
                                              list(overrides), given, str(out / name))
                   for name, (given, _system, _label) in controllers.items()}
        for name, future in futures.items():
            try:
                run = future.result()
            except CancelledError:  # not started when a signal came
                run = ControllerRun(None, "not started", None)
            except BrokenProcessPool as error:
                run = ControllerRun(Outcome.FAILED,
                                    f"run failed (its worker process died: {error})", None)
            if relay() is not None:  # no new run after a signal
                for waiting in futures.values():
                    waiting.cancel()
            if run.completed and run.result is None:  # (the worker sends them)
                columns, rows = read_results_csv(out / name / "results.csv")
                run = run._replace(result=RunResult(columns, rows, 0, 0.0))
            runs[name] = run
            if relay() is None:
                state = ("done" if run.completed else run.outcome.value if run.outcome
                         else "not started")
                print(f"ehst: {controllers[name].label}: {state}", file=sys.stderr)
        if relay() is not None:
            stopped = sum(r.outcome is Outcome.INTERRUPTED for r in runs.values())
            raise RunInterrupted(relay(), f": {stopped} of {len(controllers)} runs stopped "
                                 "early, each keeping its results.csv, run.json and "
                                 f"metrics.json (marked incomplete) in {out}/<controller>")
        return runs


def _warm_up() -> None:
    """In a new worker: import what a run needs and initialise numba's CPU target."""
    import numpy as np

    from ..cosim import master  # noqa: F401
    from ..fmi.ports import all_finite

    all_finite(np.zeros(1))


def _controller_worker(scenario_path: str, overrides: list, given: str,
                       out_dir: str) -> ControllerRun:
    """One controller's run in a worker process; a completed run's rows come back in memory
    (pickled: 8 MB for the paper run, against 0.6 s for the parent to parse its CSV)."""
    from ..cosim.stopping import relayed_signal

    system = controller_system(Path(scenario_path), overrides, given).system
    finished = run_into(system, Path(out_dir), relayed=relayed_signal)
    with finished.result as result:
        run = _controller_run(finished)
        if run.completed:
            run = run._replace(result=RunResult(result.columns, result.rows, 0, 0.0))
    return run


def _controller_run(finished) -> ControllerRun:
    """The :class:`ControllerRun` of a finished run (its rows kept if it completed)."""
    result = finished.result
    if result.outcome is Outcome.COMPLETED:
        return ControllerRun(Outcome.COMPLETED, "", finished.metrics, result)
    return ControllerRun(result.outcome, finished.message(), None)
