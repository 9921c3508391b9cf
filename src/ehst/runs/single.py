"""One co-simulation run into an output folder: ``results.csv`` (streamed), ``run.json`` (the
outcome) and, for a scenario with ``[metrics]``, ``metrics.json`` (marked incomplete for a run
an interlock or a signal ended early).

:func:`run_into` returns a :class:`FinishedRun` whatever the outcome
(:class:`~ehst.cosim.result.Outcome`: completed, interlock, interrupted, failed); it raises
only for what stops a run before it starts. :meth:`FinishedRun.message` is the one line a
command prints for a run that did not complete.
"""

from __future__ import annotations

import dataclasses
import signal
from pathlib import Path
from typing import NamedTuple

from ..cosim.loop_delay import loop_delay_record
from ..cosim.master import simulate
from ..cosim.result import Outcome, RunResult
from ..cosim.stopping import SignalStop
from ..files import write_json
from ..provenance import run_provenance, started_now
from .scoring import stopped_at, write_metrics

__all__ = ["FinishedRun", "Outcome", "RunInterrupted", "outcome_json", "run_into",
           "signal_exit_code"]


class RunInterrupted(BaseException):
    """A signal stopped ``ehst`` outside a run, or the runs of a pool (a BaseException, like
    KeyboardInterrupt: never swallowed)."""

    def __init__(self, name: str, detail: str = ""):
        super().__init__(name, detail)
        self.name, self.detail = name, detail

    @property
    def exit_code(self) -> int:
        """128 + the signal number (130 SIGINT, 143 SIGTERM)."""
        return signal_exit_code(self.name)


def signal_exit_code(name: str | None) -> int:
    """128 + the number of the signal called ``name`` (SIGINT's for an unknown one)."""
    return 128 + int(getattr(signal, name or "SIGINT", signal.SIGINT))


class FinishedRun(NamedTuple):
    """A run that ended, its files written: ``result`` (rows and :attr:`outcome`),
    ``metrics`` (metrics.json's content, None without [metrics] or for a failed run), the
    folder ``out``."""

    result: RunResult
    metrics: dict | None
    out: Path
    stopped_at: float  # s, the communication point where it ended

    @property
    def outcome(self) -> Outcome:
        return self.result.outcome

    def reason(self) -> str:
        """Why a run did not complete, on one line ('' for a completed run)."""
        result = self.result
        if self.outcome is Outcome.FAILED:
            return f"run failed {result.failure.describe()}"
        if self.outcome is Outcome.INTERLOCK:
            return result.interlock.describe()
        if self.outcome is Outcome.INTERRUPTED:
            return f"stopped by {result.stopped_by} at t = {self.stopped_at:.6g} s"
        return ""

    def message(self) -> str:
        """:meth:`reason` and what the run's folder keeps, on one line."""
        result, csv = self.result, self.out / "results.csv"
        if self.outcome is Outcome.COMPLETED:
            return ""
        if self.outcome is Outcome.FAILED:
            return (f"{self.reason()}; {csv} keeps {result.row_count} rows up to t = "
                    f"{result.time[-1]:.6g} s" if result.row_count else self.reason())
        marked = f", {self.out / 'metrics.json'} is marked incomplete" if self.metrics else ""
        return f"{self.reason()}; {csv} keeps {result.row_count} rows{marked}"


def run_into(system, out: Path, progress=None, options=None, checkpointing=None,
             resume=None, relayed=None, csv: bool = True) -> FinishedRun:
    """Run ``system`` into the folder ``out``: ``results.csv`` (unless ``csv`` is false),
    ``run.json`` and ``metrics.json`` (:func:`~ehst.runs.scoring.write_metrics`).

    ``progress``: ``progress(done, total)`` with a ``close()``, or None; ``options``: the
    command-line options recorded in run.json; ``checkpointing`` / ``resume``: the checkpoint
    policy and the checkpoint to go on from; ``relayed()``: a signal name relayed by a parent
    process (``compare --jobs``), or None. SIGINT and SIGTERM end the run at its next
    communication point (outcome interrupted).
    """
    out.mkdir(parents=True, exist_ok=True)
    started_at = started_now()
    sim = system.scenario.simulation
    spool = checkpointing.folder / "rows" if checkpointing is not None else None
    if checkpointing is not None:  # what --resume needs, even if this process is killed
        write_json(out / "run.json", {"status": "running", "scenario": system.scenario.source,
                                      "options": options})
    try:
        with SignalStop() as signals:
            stop = signals if relayed is None else (lambda: signals() or relayed())
            result = simulate(system, csv_path=out / "results.csv" if csv else None,
                              progress=progress, stop=stop, spool_dir=spool,
                              checkpoint_policy=checkpointing, resume=resume)
    finally:
        if progress is not None:
            progress.close()
    written = outcome_json(system, result)
    if options is not None:
        written["options"] = options
    if resume is not None:
        written["resumed_at"] = sim.start_time + resume.step * sim.step_size
    written["provenance"] = run_provenance(
        system.scenario.source, {c.name: str(c.interface.path) for c in system.components},
        started_at)
    write_json(out / "run.json", written)
    metrics = None if result.outcome is Outcome.FAILED else write_metrics(system, result, out)
    return FinishedRun(result, metrics, out, written["stopped_at"])


def outcome_json(system, result: RunResult) -> dict:
    """The content of ``run.json``: status, times, components, failure, warnings."""
    sim = system.scenario.simulation
    simulated = result.steps * sim.step_size
    failure = None if result.failure is None else {**dataclasses.asdict(result.failure),
                                                   "message": result.failure.describe()}
    return {
        "status": result.outcome.value,
        "stopped_by": result.stopped_by,
        "interlock": result.trip_json(),
        "stopped_at": stopped_at(system, result),
        "scenario": system.scenario.source,
        "algorithm": sim.algorithm,
        "loop_delay_steps": loop_delay_record(system),
        "start_time": sim.start_time, "stop_time": sim.stop_time, "step_size": sim.step_size,
        "steps_done": result.steps, "steps": sim.n_steps, "steps_run": result.steps_run,
        "components": {c.name: {"model": c.interface.model_name, "fmu": str(c.interface.path)}
                       for c in system.components},
        "origins": dict(system.scenario.origins),
        "wall_time_s": result.wall_time,
        "real_time_factor": simulated / result.wall_time if result.wall_time > 0 else None,
        "failure": failure,
        "warnings": [str(m) for m in result.messages if m.status == 1][:100],
    }

