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

import shutil
import tempfile
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

from ..archive import safe_extract
from .checkpoint import Checkpoint, Checkpointing, write_checkpoint
from .errors import InterlockError, SimulationError
from .instance import STATUS_NAMES, FmuInstance, LogMessage
from .interlocks import Interlocks, InterlockTrip
from .plan import Plan, plan_order
from .recorder import Recorder
from .spool import ArrayRows, ColumnSpool, TemporaryFolder
from .stopping import SignalStop
from .system import System

__all__ = ["InterlockTrip", "LogMessage", "RunFailure", "RunResult", "SignalStop", "plan_order",
           "simulate"]


@dataclass(frozen=True)
class RunFailure:
    """Where a run stopped: the time, the component, the FMI call, its status, its log."""

    time: float
    component: str
    model: str
    function: str
    status: str
    messages: tuple[str, ...]

    def describe(self) -> str:
        """One line: when, who, which call, which status, and what the FMU said about it."""
        said = f": {self.reason}" if self.messages else " (the FMU logged nothing)"
        return (f"at t = {self.time:.6g} s, component '{self.component}' ({self.model}) "
                f"{self.function} returned {self.status}{said}")


    @property
    def reason(self) -> str:
        """The FMU's own last message, on one line (pythonfmu's generic 'Fatal py exception'
        wrapper is skipped when the slave logged its reason before it)."""
        own = [m for m in self.messages if not m.startswith("Fatal py exception")]
        return " ".join((own or list(self.messages) or [""])[-1].split())


class RunResult:
    """Recorded rows and the outcome of a run.

    The rows live in a row spool on disk (:mod:`ehst.cosim.spool`) and are read lazily, one
    column at a time: :attr:`time`, :meth:`column` and :meth:`vector` load only what they
    return, so a long run's result costs no memory until asked. :attr:`rows` loads every row
    at once (for small runs and tests). A spool that belongs to the result (a temporary
    folder) is removed by :meth:`close` (``with simulate(...) as result:``), when the result
    is garbage-collected, or at exit.

    Parameters
    ----------
    columns : tuple of str
        Recorded scalars, without ``time``.
    rows : ndarray or ColumnSpool
        (rows, 1 + len(columns)) in memory (column 0: time), or a spool on disk.
    """

    def __init__(self, columns, rows, steps: int, wall_time: float,
                 failure: RunFailure | None = None, messages: tuple[LogMessage, ...] = (),
                 stopped_by: str | None = None, interlock: InterlockTrip | None = None):
        self.columns = tuple(columns)
        self._store = rows if hasattr(rows, "read") else ArrayRows(rows)
        self.steps = steps  # communication steps completed
        self.wall_time = wall_time  # s
        self.failure = failure
        self.messages = tuple(messages)
        self.stopped_by = stopped_by  # why a stop was requested (e.g. "SIGINT"), if it was
        self.interlock = interlock  # the interlock that stopped the run, if one did

    def __enter__(self) -> RunResult:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Remove the result's temporary row spool (the rows can no longer be read)."""
        self._store.close()

    @property
    def ok(self) -> bool:
        """True if no FMU failed and no interlock tripped (a stop request is ok)."""
        return self.failure is None and self.interlock is None

    @property
    def complete(self) -> bool:
        """True if the run reached its stop time (no failure, no trip, no stop request)."""
        return self.ok and self.stopped_by is None

    @property
    def row_count(self) -> int:
        """Rows recorded."""
        return self._store.row_count

    @property
    def rows(self) -> np.ndarray:
        """Every row as one (rows, 1 + columns) array: loads the whole run into memory."""
        return self._store.read(range(1 + len(self.columns)))

    @property
    def time(self) -> np.ndarray:
        """The recorded times (s), loaded from the spool."""
        return self._store.read_column(0)

    def column(self, name: str) -> np.ndarray:
        """One recorded scalar, e.g. ``'plant.x_act[3]'`` (loaded from the spool)."""
        return self._store.read_column(1 + self._index(name))

    def columns_of(self, ref: str) -> tuple[str, ...]:
        """The column names of ``'component.port'``: itself for a scalar, else its elements
        ``ref[1]``, ``ref[2]``, ...; KeyError if it was not recorded."""
        if ref in self.columns:
            return (ref,)
        names, k = [], 1
        while f"{ref}[{k}]" in self.columns:
            names.append(f"{ref}[{k}]")
            k += 1
        if not names:
            raise KeyError(f"'{ref}' was not recorded")
        return tuple(names)

    def vector(self, ref: str) -> np.ndarray:
        """A recorded vector ``'component.port'`` as (rows, n), or a scalar as (rows, 1)."""
        return self._store.read([1 + self._index(name) for name in self.columns_of(ref)])

    def _index(self, name: str) -> int:
        try:
            return self.columns.index(name)
        except ValueError:
            raise KeyError(f"'{name}' was not recorded") from None

    def raise_for_failure(self) -> None:
        """Raise :class:`SimulationError` if the run failed, :class:`InterlockError` (one)
        if an interlock tripped."""
        if self.failure is not None:
            raise SimulationError(self.failure)
        if self.interlock is not None:
            raise InterlockError(self.interlock)


class _StepFailed(Exception):
    """Internal: an FMI call returned Discard, Error or Fatal."""

    def __init__(self, instance: int, function: str, status: int, step: int = 0):
        super().__init__(function)
        self.instance, self.function, self.status, self.step = instance, function, status, step


def simulate(system: System, csv_path: Path | None = None,
             progress: Callable[[int, int], None] | None = None,
             flush_seconds: float = 1.0,
             stop: Callable[[], str | None] | None = None,
             spool_dir: Path | None = None,
             checkpoint: Checkpointing | None = None,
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
    checkpoint : Checkpointing, optional
        Write a checkpoint (:mod:`ehst.cosim.checkpoint`) every ``every_steps`` steps.
    resume : Checkpoint, optional
        Go on from this checkpoint of the same system: the FMUs are initialised as usual,
        then get their serialised states back; the master resumes at its step, and the CSV
        and the spool (``spool_dir``: the checkpointed run's) are cut back to its position.

    Returns
    -------
    RunResult
        The rows recorded (also those before a failure or a stop), read lazily from the
        spool, the failure if any, and ``stopped_by`` if a stop was requested before the
        stop time.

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
    done = 0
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
                unzipped[path] = str(safe_extract(path, f"{workdir}/{index}"))
            instances.append(FmuInstance(index, comp.name, comp.interface, unzipped[path],
                                       messages))
        plan.bind(instances)
        recorder = Recorder(plan.columns, spool, csv_path, flush_seconds, resume=None
                            if resume is None else (resume.rows, resume.csv_bytes))
        now = t0
        try:
            _initialize(system, instances, plan, t0, sim.stop_time, messages)
            start = 0 if resume is None else _restore(instances, plan, resume)
            taker = None if checkpoint is None else _CheckpointTaker(
                checkpoint, instances, plan, recorder, start)
            run = _run_jacobi if sim.algorithm == "jacobi" else _run_gauss_seidel
            done = run(instances, plan, recorder, t0, h, n_steps, every, progress,
                       interlocks.asking(stop or _never), start, taker)
            if done == n_steps:
                interlocks.check(n_steps)  # the last point, where no stop is asked
        except _StepFailed as failed:
            done = failed.step
            now = t0 + done * h
            inst = instances[failed.instance]
            inst.failed = True
            inst.failed_status = failed.status
            failure = _failure(inst, failed, now, messages)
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
    stopped_by = ((stop() or "stop requested") if failure is None and trip is None
                  and done < n_steps else None)
    return RunResult(plan.columns, rows, done, _time.perf_counter() - started, failure,
                     tuple(messages), stopped_by, trip)


def _never() -> None:
    return None


def _failure(inst: FmuInstance, failed: _StepFailed, now: float, messages) -> RunFailure:
    said = tuple(m.message for m in messages if m.component == inst.name and m.status >= 1)
    status = STATUS_NAMES[failed.status] if 0 <= failed.status < len(STATUS_NAMES) else str(
        failed.status)
    return RunFailure(now, inst.name, inst.interface.model_name, failed.function, status,
                      said[-5:])


def _initialize(system: System, instances: list[FmuInstance], plan: Plan, t0: float,
                t_stop: float, messages: list[LogMessage]) -> None:
    """Instantiate, set parameters, propagate in initialization mode, exit it.

    An FMU that logs an fmi2Error-level message while initializing is refused here even when
    the call returned fmi2OK: that is how our PythonFMU slaves refuse bad parameters (see
    ``ehst.fmi.slave``), and it stops the run before its first step.
    """
    def checked(inst: FmuInstance, function: str, call):
        try:
            call()
        except FMICallException as error:
            raise _StepFailed(inst.index, function, int(error.status)) from None

    for inst in instances:
        try:
            inst.instantiate()
        except Exception:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            raise _StepFailed(inst.index, "fmi2Instantiate", 3) from None
    for inst in instances:
        comp = system.components[inst.index]
        checked(inst, "fmi2SetupExperiment",
                lambda inst=inst: inst.fmu.setupExperiment(startTime=t0, stopTime=t_stop))
        for assignment in comp.parameters:
            setter = {"Real": inst.fmu.setReal, "Integer": inst.fmu.setInteger,
                      "Enumeration": inst.fmu.setInteger, "Boolean": inst.fmu.setBoolean,
                      "String": inst.fmu.setString}[assignment.type]
            checked(inst, f"fmi2Set{assignment.type} ({assignment.name})",
                    lambda s=setter, a=assignment: s(list(a.vrs), list(a.values)))
    for inst in instances:
        checked(inst, "fmi2EnterInitializationMode", inst.fmu.enterInitializationMode)
    _run_calls(plan.propagate)
    for inst in instances:
        checked(inst, "fmi2ExitInitializationMode", inst.fmu.exitInitializationMode)
        inst.initialized = True
        if any(m.component == inst.name and m.status >= 3 for m in messages):
            raise _StepFailed(inst.index, "fmi2ExitInitializationMode", 3)


def _restore(instances: list[FmuInstance], plan: Plan, resume: Checkpoint) -> int:
    """Give every (initialised) FMU its checkpointed state and the master its value buffer;
    return the step to go on from."""
    if len(resume.states) != len(instances) or resume.values.shape != plan.values.shape:
        raise ValueError("the checkpoint does not fit this system")  # the fingerprint said so
    for inst, blob in zip(instances, resume.states, strict=True):
        try:
            state = inst.fmu.deSerializeFMUstate(blob)
            inst.fmu.setFMUstate(state)
            inst.fmu.freeFMUstate(state)
        except FMICallException as error:
            raise _StepFailed(inst.index, "fmi2SetFMUstate", int(error.status),
                              resume.step) from None
    plan.values[:] = resume.values
    return resume.step


class _CheckpointTaker:
    """``take(k)`` writes a checkpoint at communication point t_k, returns the next due k."""

    def __init__(self, checkpointing: Checkpointing, instances, plan, recorder, start: int):
        self.checkpointing, self.instances = checkpointing, instances
        self.plan, self.recorder = plan, recorder
        self.first_due = start + checkpointing.every_steps

    def __call__(self, k: int) -> int:
        states = []
        for inst in self.instances:
            try:
                state = inst.fmu.getFMUstate()
                states.append(bytes(inst.fmu.serializeFMUstate(state)))
                inst.fmu.freeFMUstate(state)
            except FMICallException as error:
                raise _StepFailed(inst.index, "fmi2SerializeFMUstate", int(error.status),
                                  k) from None
        self.recorder.sync()
        rows, csv_bytes = self.recorder.position()
        write_checkpoint(self.checkpointing.folder,
                         Checkpoint(k, rows, csv_bytes, self.plan.values.copy(), tuple(states),
                                    self.checkpointing.fingerprint))
        return k + self.checkpointing.every_steps


def _run_calls(calls) -> None:
    for call, index, name in calls:
        status = call()
        if status > 1:
            raise _StepFailed(index, name, status)


def _step_all(steppers, t: float, h: float) -> None:
    for do_step, handle, index in steppers:
        status = do_step(handle, t, h, 1)
        if status > 1:
            raise _StepFailed(index, "fmi2DoStep", status)


def _steppers(instances):
    return [(inst.do_step, inst.handle, inst.index) for inst in instances]


def _progress_every(n_steps: int) -> int:
    return max(1, n_steps // 100)


def _run_gauss_seidel(instances, plan, recorder, t0, h, n_steps, every, progress, stop,
                      start=0, checkpoint=None) -> int:
    steppers = _steppers(instances)
    propagate, extra = plan.propagate, plan.record_extra
    values, index = plan.values, plan.record_index
    report = _progress_every(n_steps)
    due = checkpoint.first_due if checkpoint is not None else -1
    k = start
    try:
        for k in range(start, n_steps + 1):
            if k == due and k < n_steps:
                due = checkpoint(k)
            t = t0 + k * h
            _run_calls(propagate)
            if k % every == 0:
                if extra:
                    _run_calls(extra)
                recorder.append(t, values, index)
            if k == n_steps:
                break
            if stop(k):
                return k
            _step_all(steppers, t, h)
            if progress is not None and k % report == 0:
                progress(k, n_steps)
    except _StepFailed as failed:
        failed.step = k
        raise
    if progress is not None:
        progress(n_steps, n_steps)
    return n_steps


def _run_jacobi(instances, plan, recorder, t0, h, n_steps, every, progress, stop,
                start=0, checkpoint=None) -> int:
    steppers = _steppers(instances)
    transfer, extra = plan.jacobi_transfer, plan.record_extra
    values, index = plan.values, plan.record_index
    report = _progress_every(n_steps)
    due = checkpoint.first_due if checkpoint is not None else -1
    at = start  # the communication point the master is at: a failure happens at t_at
    try:
        if start == 0:
            _run_calls(plan.propagate)  # consistent values at t0 after initialization
            if extra:
                _run_calls(extra)
            recorder.append(t0, values, index)
        for k in range(start, n_steps):
            if k == due:
                due = checkpoint(k)
            if stop(k):
                return k
            _step_all(steppers, t0 + k * h, h)
            at = k + 1
            _run_calls(transfer)
            if at % every == 0:
                if extra:
                    _run_calls(extra)
                recorder.append(t0 + at * h, values, index)
            if progress is not None and k % report == 0:
                progress(k, n_steps)
    except _StepFailed as failed:
        failed.step = at
        raise
    if progress is not None:
        progress(n_steps, n_steps)
    return n_steps
