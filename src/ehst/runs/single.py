"""One co-simulation run into an output folder: ``results.csv`` (streamed), ``run.json`` (the
outcome) and, for a run stopped early, ``metrics.json`` of the rows so far.

:func:`run_into` raises :class:`RunInterrupted` when a signal stopped the run and
:class:`InterlockTripped` when an interlock did, each after both files are written; a failed
run returns its :class:`~ehst.cosim.result.RunResult` (``ok`` False).
"""

from __future__ import annotations

import dataclasses
import signal
from pathlib import Path

from ..cosim.loop_delay import loop_delay_record
from ..cosim.master import simulate
from ..cosim.result import RunResult
from ..cosim.stopping import SignalStop
from ..errors import EhstError
from ..files import write_json
from ..provenance import run_provenance, started_now

__all__ = ["InterlockTripped", "RunInterrupted", "outcome", "run_into", "stopped_at"]


class RunInterrupted(BaseException):
    """A signal stopped ``ehst`` (a BaseException, like KeyboardInterrupt: never swallowed)."""

    def __init__(self, name: str, detail: str = ""):
        super().__init__(name, detail)
        self.name, self.detail = name, detail

    @property
    def exit_code(self) -> int:
        """128 + the signal number (130 SIGINT, 143 SIGTERM)."""
        return 128 + int(getattr(signal, self.name, signal.SIGINT))


class InterlockTripped(EhstError):
    """A run stopped by an interlock (run.json and metrics.json already written)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


def run_into(system, out: Path, progress=None, options=None, checkpointing=None,
             resume=None, relayed=None) -> RunResult:
    """Run ``system`` into the folder ``out`` and write its ``run.json``.

    ``progress``: ``progress(done, total)`` with a ``close()``, or None; ``options``: the
    command-line options recorded in run.json; ``checkpointing`` / ``resume``: the checkpoint
    policy and the checkpoint to go on from; ``relayed()``: a signal name relayed by a parent
    process (``compare --jobs``), or None.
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
            result = simulate(system, csv_path=out / "results.csv", progress=progress,
                              stop=stop, spool_dir=spool, checkpoint_policy=checkpointing,
                              resume=resume)
    finally:
        if progress is not None:
            progress.close()
    written = outcome(system, result)
    if options is not None:
        written["options"] = options
    if resume is not None:
        written["resumed_at"] = sim.start_time + resume.step * sim.step_size
    written["provenance"] = run_provenance(
        system.scenario.source, {c.name: str(c.interface.path) for c in system.components},
        started_at)
    write_json(out / "run.json", written)
    if result.interlock is not None:
        detail = _write_incomplete_metrics(system, result, out)
        raise InterlockTripped(f"{result.interlock.describe()}; {out / 'results.csv'} keeps "
                               f"{result.row_count} rows{detail}")
    if result.ok and not result.complete:
        detail = _write_incomplete_metrics(system, result, out)
        raise RunInterrupted(result.stopped_by, f" at t = {stopped_at(system, result):.6g} s; "
                             f"{out / 'results.csv'} keeps {result.row_count} rows{detail}")
    return result


def stopped_at(system, result: RunResult) -> float:
    """The time (s) of the communication point where the run ended."""
    sim = system.scenario.simulation
    return sim.start_time + result.steps * sim.step_size


def _write_incomplete_metrics(system, result: RunResult, out: Path) -> str:
    """metrics.json of the rows so far, marked ``"complete": false``; '' or a note on it."""
    spec = system.scenario.metrics
    if not spec.enabled:
        return ""
    from .scoring import scored_metrics

    marks = {"complete": False, "stopped_at": stopped_at(system, result),
             "stopped_by": result.stopped_by, "rows": result.row_count,
             "interlock": _trip_json(result)}
    try:
        metrics = scored_metrics(system, result) if result.row_count > 1 else {}
    except (ValueError, IndexError):  # too few rows for the spectral estimates
        metrics = {}
    write_json(out / "metrics.json", {**marks, **metrics})
    return f", {out / 'metrics.json'} is marked incomplete"


def outcome(system, result: RunResult) -> dict:
    """The content of ``run.json``: status, times, components, failure, warnings."""
    sim = system.scenario.simulation
    simulated = result.steps * sim.step_size
    failure = None if result.failure is None else {**dataclasses.asdict(result.failure),
                                                   "message": result.failure.describe()}
    status = ("failed" if result.failure is not None else "interlock" if result.interlock
              else "completed" if result.complete else "interrupted")
    return {
        "status": status,
        "stopped_by": result.stopped_by,
        "interlock": _trip_json(result),
        "stopped_at": sim.start_time + simulated,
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


def _trip_json(result: RunResult) -> dict | None:
    trip = result.interlock
    return None if trip is None else {**dataclasses.asdict(trip), "message": trip.describe()}
