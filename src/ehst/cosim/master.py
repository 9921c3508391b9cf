"""Fixed-step FMI 2.0 co-simulation master on fmpy.

Semantics (``t_k = t0 + k*h`` from the integer step count ``k``; never ``t += h``):

Initialization
    Every FMU is instantiated (its log captured), gets ``fmi2SetupExperiment(t0, t_stop)``
    and its parameters, then enters initialization mode. While all are in initialization mode
    the connected values are propagated once in dependency order (the gauss-seidel order
    below), so outputs that depend on inputs see their inputs; then every FMU exits
    initialization mode.

``gauss-seidel`` (default): a sampled-data block diagram with zero-order hold
    At each communication point ``t_k`` the master first makes all connected values
    consistent at ``t_k``: it visits input and output scalars in a topological order of the
    graph "output -> connected input" plus "input -> output that depends on it directly"
    (ModelStructure ``dependencies``; an output without declared dependencies depends on
    every input), calling fmi2SetReal on inputs and fmi2GetReal on outputs, merged into one
    call per FMU wherever the order allows. So in a chain ``A -> F -> B`` where F's output
    depends on its input (a DOF mapping, a gain), B receives ``F(A(t_k))``: a feedthrough
    block adds no delay. Then the row at ``t_k`` is recorded, and every FMU steps from ``t_k``
    to ``t_k+1`` with its inputs held. An output without feedthrough (a state: integrator,
    delay, plant) read at ``t_k`` is the FMU's value after its step to ``t_k``. A cycle of
    feedthrough dependencies (an algebraic loop) has no such order and is refused with
    :class:`~ehst.cosim.errors.AlgebraicLoopError` naming the cycle.

``jacobi`` (libcosim's fixed-step algorithm)
    After the initial propagation, every FMU steps from ``t_k`` to ``t_k+1``; then all
    connected outputs are read (all reads before any write), and all inputs are written.
    A feedthrough output is therefore read with the inputs of the previous step: each
    feedthrough link adds one step of delay. Algebraic loops are allowed (the initial
    propagation breaks them at their first scalar).

Recording: the row at ``t_k`` holds the outputs that were transferred at ``t_k`` and the
inputs and other variables read at ``t_k``; rows at every ``record.interval`` from ``t0`` to
``t_stop`` inclusive.

Failures: every FMI status is checked. fmi2Warning is logged and the run goes on; Discard,
Error or Fatal stop the run cleanly: the rows recorded so far are kept (and flushed to the CSV),
FMUs are terminated and freed, extracted folders removed, and the result carries a
:class:`RunFailure` saying at which time which FMU failed in which call and what it logged.

Stopping: ``simulate(..., stop=...)`` asks ``stop()`` after each communication point's row;
a non-empty answer (e.g. ``"SIGTERM"``) ends the run there just as cleanly, with
``RunResult.stopped_by`` set. :class:`SignalStop` turns SIGINT and SIGTERM into such a request.

Interlocks (:mod:`ehst.cosim.interlocks`): at the same place, and at the last point, the values
of ``t_k`` are checked against the scenario's ``[interlocks]`` and for non-finite values on
connections; a trip ends the run there just as cleanly, with ``RunResult.interlock`` set.

The recorder, the interlocks with the trip hold, the stop request and the progress report are
the run's participants by role (:mod:`ehst.cosim.participants`): the loops of
:mod:`ehst.cosim.stepping` call every observer the same way and return why they ended, the plan
calls every manipulator's override after the reads of its component, and the checkpoint taker
keeps the state of every stateful one. :attr:`RunResult.outcome` says how the run ended.
"""

from __future__ import annotations

import shutil
import tempfile
import time as _time
from collections.abc import Callable
from pathlib import Path

from .checkpoint import Checkpoint, Checkpointing
from .checkpoint_taker import CheckpointTaker, restore
from .instance import FmuInstance, LogMessage
from .interlocks import InterlockTrip
from .participants import Observer, Progress, Stateful, StopRequest, overrides_by_component
from .plan import Plan, plan_order
from .recorder import Recorder
from .result import Outcome, RunFailure, RunResult
from .spool import ColumnSpool, TemporaryFolder
from .stepping import (
    Loop,
    LoopEnd,
    StepFailed,
    failure_of,
    flat,
    initialize,
    run_gauss_seidel,
    run_jacobi,
)
from .stopping import SignalStop
from .system import System
from .trip_hold import TripHold
from .unpacked import unpacked_fmu

__all__ = ["InterlockTrip", "LogMessage", "RunFailure", "RunResult", "SignalStop", "plan_order",
           "simulate"]


def simulate(system: System, csv_path: Path | None = None,
             progress: Callable[[int, int], None] | None = None,
             flush_seconds: float = 1.0,
             stop: Callable[[], str | None] | None = None,
             spool_dir: Path | None = None,
             checkpoint_policy: Checkpointing | None = None,
             resume: Checkpoint | None = None) -> RunResult:
    """Run ``system`` to its stop time (or to the first FMU failure).

    Parameters
    ----------
    system : System
        From :func:`ehst.cosim.system.resolve_system`.
    csv_path : Path, optional
        Stream the recorded rows to this CSV file while running.
    progress : callable, optional
        ``progress(steps_done, steps_total)``, called about every 1 % of the run.
    flush_seconds : float
        Longest wall time (s) between CSV flushes.
    stop : callable, optional
        ``stop()`` is asked after each communication point's row; a non-empty string (the
        reason, e.g. a :class:`SignalStop`'s signal name) ends the run cleanly there.
    spool_dir : Path, optional
        Folder for the recorded rows (see :mod:`ehst.cosim.spool`), kept after the run and
        owned by the caller. By default a temporary folder owned by the result: removed by
        ``RunResult.close()``, when the result is garbage-collected, or at exit.
    checkpoint_policy : Checkpointing, optional
        Where and how often to write checkpoints (:mod:`ehst.cosim.checkpoint`): one every
        ``every_steps`` steps.
    resume : Checkpoint, optional
        Go on from this checkpoint of the same system: the FMUs are initialised as usual,
        then get their serialised states back; the master resumes at its step, and the CSV
        and the spool (``spool_dir``: the checkpointed run's) are cut back to its position.

    Returns
    -------
    RunResult
        The rows recorded (also those before a failure or a stop), read lazily from the
        spool, the failure if any, ``stopped_by`` if a stop was requested before the
        stop time, and ``steps_run``: the steps this call stepped (after a resume, those
        from the checkpoint's step on).

    Raises
    ------
    AlgebraicLoopError
        Under gauss-seidel, for a cycle of direct-feedthrough dependencies (before any FMU
        is instantiated).
    """
    run = _Run(system, spool_dir)  # an algebraic loop is refused before any FMU is loaded
    try:
        run.load()
        run.step(csv_path, flush_seconds, progress, stop, checkpoint_policy, resume)
    except BaseException:
        if run.owner is not None:
            run.owner.remove()
        raise
    finally:
        run.close()
    return run.result()


class _Run:
    """One run of :func:`simulate`: its FMUs, its participants and what came of it."""

    def __init__(self, system: System, spool_dir: Path | None):
        self.system, self.sim = system, system.scenario.simulation
        self.started = _time.perf_counter()
        self.plan = Plan(system)
        self.hold = TripHold(system, self.plan)
        self.messages: list[LogMessage] = []
        self.instances: list[FmuInstance] = []
        self.recorder: Recorder | None = None
        self.failure: RunFailure | None = None
        self.end = LoopEnd(0, None)
        self.start = 0
        self.owner = TemporaryFolder() if spool_dir is None else None
        self.spool = Path(spool_dir) if spool_dir is not None else self.owner.path
        self.workdir = tempfile.mkdtemp(prefix="ehst_cosim_")

    def load(self) -> None:
        """Unpack and load every FMU (not instantiated yet)."""
        unzipped: dict[Path, str] = {}
        for index, comp in enumerate(self.system.components):
            path = comp.interface.path
            if path not in unzipped:
                unzipped[path] = unpacked_fmu(path, f"{self.workdir}/{index}")
            self.instances.append(FmuInstance(index, comp.name, comp.interface, unzipped[path],
                                              self.messages))

    def participants(self, stop, progress) -> list:
        """The run's participants in the order the loops call the observers: the recorder,
        the interlocks with their hold, the stop request, the progress report."""
        parts = [self.recorder] + ([self.hold] if self.hold.needed else [])
        parts += [StopRequest(stop)] if stop is not None else []
        parts += [Progress(progress, self.sim.n_steps)] if progress is not None else []
        return parts

    def step(self, csv_path, flush_seconds, progress, stop, policy: Checkpointing | None,
             resume: Checkpoint | None) -> None:
        """Initialize, restore a checkpoint if resuming, and step to the end (or a stop)."""
        sim = self.sim
        self.recorder = Recorder(self.plan.columns, self.spool, csv_path, flush_seconds,
                                 resume=None if resume is None else (resume.rows,
                                                                     resume.csv_bytes))
        parts = self.participants(stop, progress)
        stateful = [p for p in dict.fromkeys([*parts, self.hold]) if isinstance(p, Stateful)]
        # the plan's calls on the FMUs, every manipulator's override after the reads of its
        # component
        self.plan.bind(self.instances, overrides_by_component(parts))
        try:
            initialize(self.system, self.instances, self.plan, sim.start_time, sim.stop_time,
                       self.messages)
            self.recorder.bind(self.plan.values, self.plan.record_index,
                               flat(self.plan.record_extra), sim.start_time, sim.step_size,
                               self.system.scenario.steps_per_row)
            if resume is not None:
                self.start = restore(self.instances, self.plan, resume, stateful)
            taker = None if policy is None else CheckpointTaker(
                policy, self.instances, self.plan, stateful, self.start)
            loop = Loop(self.instances, self.plan, sim.start_time, sim.step_size, sim.n_steps,
                        tuple(p for p in parts if isinstance(p, Observer)), taker)
            run = run_jacobi if sim.algorithm == "jacobi" else run_gauss_seidel
            self.end = run(loop, self.start)
        except StepFailed as failed:
            self.end = LoopEnd(failed.step, None)
            inst = self.instances[failed.instance]
            inst.failed, inst.failed_status = True, failed.status
            self.failure = failure_of(inst, failed,
                                      sim.start_time + failed.step * sim.step_size,
                                      self.messages)

    def close(self) -> None:
        """Close the recorder, free every FMU, remove the unpacked copies."""
        try:
            if self.recorder is not None:
                self.recorder.close()
        finally:
            for inst in reversed(self.instances):
                inst.free()
            shutil.rmtree(self.workdir, ignore_errors=True)

    def outcome(self) -> tuple[Outcome, str | None, InterlockTrip | None]:
        """How the run ended, from the loop's reason: the outcome, the stop request's reason
        and the trip (None where they do not apply)."""
        reason = self.end.reason
        if self.failure is not None:
            return Outcome.FAILED, None, None
        if reason == "interlock" or (reason is None and self.hold.trip is not None):
            return Outcome.INTERLOCK, None, self.hold.trip
        if reason is not None:  # a stop request, also one inside a trip's hold
            return Outcome.INTERRUPTED, reason, None
        return Outcome.COMPLETED, None, None

    def result(self) -> RunResult:
        """The run's rows (read lazily from the spool) and outcome."""
        rows = ColumnSpool(self.spool, 1 + len(self.plan.columns), self.recorder.count,
                           self.owner)
        outcome, stopped_by, trip = self.outcome()
        return RunResult(self.plan.columns, rows, self.end.step,
                         _time.perf_counter() - self.started, self.failure,
                         tuple(self.messages), stopped_by, trip,
                         steps_run=self.end.step - self.start, outcome=outcome)
