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
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
import time as _time
from collections.abc import Callable
from pathlib import Path

from .checkpoint import Checkpoint, Checkpointing
from .checkpoint_taker import CheckpointTaker, restore
from .instance import FmuInstance, LogMessage
from .interlocks import Interlocks, InterlockTrip
from .plan import Plan, plan_order
from .recorder import Recorder
from .result import RunFailure, RunResult
from .spool import ColumnSpool, TemporaryFolder
from .stepping import StepFailed, failure_of, initialize, run_gauss_seidel, run_jacobi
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
    sim = system.scenario.simulation
    t0, h, n_steps = sim.start_time, sim.step_size, sim.n_steps
    interval = system.scenario.record.interval
    every = 1 if interval is None else max(1, round(interval / h))
    messages: list[LogMessage] = []
    instances: list[FmuInstance] = []
    recorder = None
    started = _time.perf_counter()
    done = start = 0
    failure = None
    plan = Plan(system)  # an algebraic loop is refused before any FMU is loaded
    interlocks = Interlocks(system, plan)
    owner = TemporaryFolder() if spool_dir is None else None
    spool = Path(spool_dir) if spool_dir is not None else owner.path
    workdir = tempfile.mkdtemp(prefix="ehst_cosim_")
    try:
        unzipped: dict[Path, str] = {}
        for index, comp in enumerate(system.components):
            path = comp.interface.path
            if path not in unzipped:
                unzipped[path] = unpacked_fmu(path, f"{workdir}/{index}")
            instances.append(FmuInstance(index, comp.name, comp.interface, unzipped[path],
                                       messages))
        plan.bind(instances)
        hold = TripHold(system, plan, interlocks)
        recorder = Recorder(plan.columns, spool, csv_path, flush_seconds, resume=None
                            if resume is None else (resume.rows, resume.csv_bytes))
        now = t0
        try:
            initialize(system, instances, plan, t0, sim.stop_time, messages)
            start = 0 if resume is None else restore(instances, plan, resume, interlocks)
            taker = None if checkpoint_policy is None else CheckpointTaker(
                checkpoint_policy, instances, plan, recorder, start, interlocks)
            run = run_jacobi if sim.algorithm == "jacobi" else run_gauss_seidel
            interlock = (hold.check if hold.holding else interlocks.check
                         if interlocks.watching else _never_at)
            done = run(instances, plan, recorder, t0, h, n_steps, every, progress,
                       interlock, stop or _never, start, taker)
            if done == n_steps:
                interlocks.check(n_steps)  # the last point, where no stop is asked
        except StepFailed as failed:
            done = failed.step
            now = t0 + done * h
            inst = instances[failed.instance]
            inst.failed = True
            inst.failed_status = failed.status
            failure = failure_of(inst, failed, now, messages)
    except BaseException:
        if owner is not None:
            owner.remove()
        raise
    finally:
        try:
            if recorder is not None:
                recorder.close()
        finally:
            for inst in reversed(instances):
                inst.free()
            shutil.rmtree(workdir, ignore_errors=True)
    rows = ColumnSpool(spool, 1 + len(plan.columns), recorder.count, owner)
    trip = interlocks.trip if failure is None else None
    if trip is not None and hold.active:
        trip = dataclasses.replace(trip, action=hold.note())
    stopped_by = ((stop() or "stop requested") if failure is None and trip is None
                  and done < n_steps else None)
    return RunResult(plan.columns, rows, done, _time.perf_counter() - started, failure,
                     tuple(messages), stopped_by, trip, steps_run=done - start)


def _never() -> None:
    return None


def _never_at(k: int) -> None:
    return None
