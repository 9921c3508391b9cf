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
"""

from __future__ import annotations

import shutil
import tempfile
import time as _time
from collections.abc import Callable
from ctypes import c_char_p, c_double, c_int, c_size_t, c_void_p
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .errors import AlgebraicLoopError, SimulationError
from .graph import CycleError, evaluation_order
from .recorder import Recorder
from .system import System

STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")


@dataclass(frozen=True)
class LogMessage:
    """One message an FMU logged through the fmi2 logger callback."""

    component: str
    status: int
    category: str
    message: str

    def __str__(self) -> str:
        return f"[{STATUS_NAMES[self.status][4:]}] {self.component}: {self.message}"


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
        """One line: when, who, which call, which status, and the FMU's last message."""
        said = f": {self.messages[-1]}" if self.messages else " (the FMU logged nothing)"
        return (f"at t = {self.time:.6g} s, component '{self.component}' ({self.model}) "
                f"{self.function} returned {self.status}{said}")


@dataclass
class RunResult:
    """Recorded rows and the outcome of a run."""

    columns: tuple[str, ...]
    rows: np.ndarray  # column 0: time (s), then one column per recorded scalar
    steps: int  # communication steps completed
    wall_time: float  # s
    failure: RunFailure | None = None
    messages: tuple[LogMessage, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return self.failure is None

    @property
    def time(self) -> np.ndarray:
        return self.rows[:, 0]

    def column(self, name: str) -> np.ndarray:
        """One recorded scalar, e.g. ``'plant.x_act[3]'``."""
        return self.rows[:, 1 + self.columns.index(name)]

    def vector(self, ref: str) -> np.ndarray:
        """A recorded vector ``'component.port'`` as (rows, n), or a scalar as (rows, 1)."""
        if ref in self.columns:
            return self.rows[:, [1 + self.columns.index(ref)]]
        index, k = [], 1
        while f"{ref}[{k}]" in self.columns:
            index.append(1 + self.columns.index(f"{ref}[{k}]"))
            k += 1
        if not index:
            raise KeyError(f"'{ref}' was not recorded")
        return self.rows[:, index]

    def raise_for_failure(self) -> None:
        """Raise :class:`SimulationError` if the run failed."""
        if self.failure is not None:
            raise SimulationError(self.failure)


class _StepFailed(Exception):
    """Internal: an FMI call returned Discard, Error or Fatal."""

    def __init__(self, instance: int, function: str, status: int, step: int = 0):
        super().__init__(function)
        self.instance, self.function, self.status, self.step = instance, function, status, step


class _Instance:
    """One instantiated FMU with raw ctypes entry points for the hot loop."""

    def __init__(self, index: int, name: str, interface, unzip_dir: str, sink: list):
        self.index, self.name, self.interface = index, name, interface
        self.failed = False
        self.initialized = False
        self.fmu = FMU2Slave(guid=interface.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=interface.model_identifier, instanceName=name)

        def log(env, instance, status, category, message):
            sink.append(LogMessage(name, int(status), _text(category), _text(message)))

        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        dll = self.fmu.dll
        self.get_real = dll["fmi2GetReal"]  # fresh function objects: our own argtypes
        self.set_real = dll["fmi2SetReal"]
        self.do_step = dll["fmi2DoStep"]
        for fn in (self.get_real, self.set_real):
            fn.argtypes, fn.restype = [c_void_p, c_void_p, c_size_t, c_void_p], c_int
        self.do_step.argtypes = [c_void_p, c_double, c_double, c_int]
        self.do_step.restype = c_int

    def instantiate(self) -> None:
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.handle = self.fmu.component

    def free(self) -> None:
        try:
            if self.initialized and not self.failed:
                self.fmu.terminate()
        except FMICallException:
            pass  # already stopping; the status was logged
        finally:
            if getattr(self, "handle", None) is not None:
                self.fmu.freeInstance()
            else:
                self.fmu.freeLibrary()


def _text(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return (c_char_p(value).value or b"").decode("utf-8", "replace")


class _Plan:
    """Value buffer layout and evaluation order of one system (built once, before a run)."""

    def __init__(self, system: System):
        self.system = system
        self.sources = {}  # (comp, input vr) -> (comp, output vr)
        for link in system.links:
            for s, t in zip(link.source_vrs, link.target_vrs, strict=True):
                self.sources[(link.target, t)] = (link.source, s)
        needed = {(link.source, vr) for link in system.links for vr in link.source_vrs}
        needed |= {(r.component, vr) for r in system.recorded if r.causality == "output"
                   for vr in r.vrs}
        self.outputs = sorted(needed)
        self.inputs = sorted(self.sources)
        self.jacobi = system.scenario.simulation.algorithm == "jacobi"
        self.order = self._order()
        slots = self.outputs if self.jacobi else [node[:2] for node in self.order
                                                  if node[2] == "out"]
        self.slot = {key: i for i, key in enumerate(slots)}
        self.extra = sorted({(r.component, vr) for r in system.recorded
                             if r.causality != "output" for vr in r.vrs})
        for key in self.extra:
            self.slot[key] = len(self.slot)
        self.values = np.zeros(max(len(self.slot), 1))
        self.record_index = np.array([self.slot[(r.component, vr)] for r in system.recorded
                                      for vr in r.vrs], dtype=np.intp)
        self.columns = tuple(c for r in system.recorded for c in r.columns)

    def bind(self, instances: list[_Instance]) -> None:
        """Make the merged FMI calls on the instantiated FMUs."""
        self.instances = instances
        self.propagate = self._calls(self.order)
        self.jacobi_transfer = self._calls(
            [(c, vr, "out") for c, vr in self.outputs] + [(c, vr, "in") for c, vr in self.inputs])
        self.record_extra = self._calls([(c, vr, "extra") for c, vr in self.extra])

    def _order(self) -> list:
        system = self.system
        nodes = [(c, vr, "out") for c, vr in self.outputs] + [(c, vr, "in")
                                                               for c, vr in self.inputs]
        edges: dict = {node: [] for node in nodes}
        for (tc, tvr), (sc, svr) in self.sources.items():
            edges[(sc, svr, "out")].append((tc, tvr, "in"))
        inputs_of: dict = {}
        for c, vr in self.inputs:
            inputs_of.setdefault(c, []).append(vr)
        for c, vr in self.outputs:
            deps = system.components[c].interface.feedthrough(vr)
            for ivr in inputs_of.get(c, []) if deps is None else deps:
                if (c, ivr, "in") in edges:
                    edges[(c, ivr, "in")].append((c, vr, "out"))
        nodes.sort(key=lambda node: (node[0], node[2] == "out", node[1]))
        try:
            return evaluation_order(nodes, edges, group=lambda node: (node[0], node[2]),
                                    break_cycles=self.jacobi)
        except CycleError as error:
            names: list[str] = []
            for c, vr, _kind in error.cycle:
                name = system.port_name(c, vr)
                if not names or names[-1] != name:
                    names.append(name)
            raise AlgebraicLoopError(names) from None

    def _calls(self, nodes: list) -> list:
        """Merge runs of nodes of one FMU and kind into one getReal/setReal call each."""
        calls, run = [], []
        for node in nodes:
            if run and (run[-1][0], run[-1][2]) != (node[0], node[2]):
                calls.append(self._call(run))
                run = []
            run.append(node)
        if run:
            calls.append(self._call(run))
        return calls

    def _call(self, run: list):
        inst = self.instances[run[0][0]]
        write = run[0][2] == "in"
        vrs = np.array([vr for _, vr, _ in run], dtype=np.uint32)
        keys = [self.sources[(c, vr)] if write else (c, vr) for c, vr, _ in run]
        index = np.array([self.slot[key] for key in keys], dtype=np.intp)
        fn = inst.set_real if write else inst.get_real
        name = "fmi2SetReal" if write else "fmi2GetReal"
        return _make_call(fn, inst, vrs, self.values, index, write), inst.index, name


def _make_call(fn, inst: _Instance, vrs: np.ndarray, values: np.ndarray, index: np.ndarray,
               write: bool) -> Callable[[], int]:
    n = len(vrs)
    vr_ptr = vrs.ctypes.data
    contiguous = bool(np.all(np.diff(index) == 1)) if n > 1 else True
    if contiguous:
        ptr = values.ctypes.data + values.itemsize * int(index[0])

        def direct(keep=(vrs, values)):  # keep: the arrays the raw pointers point into
            return fn(inst.handle, vr_ptr, n, ptr)
        return direct
    buffer = np.zeros(n)
    buf_ptr = buffer.ctypes.data
    if write:
        def gather_and_set():
            np.take(values, index, out=buffer)
            return fn(inst.handle, vr_ptr, n, buf_ptr)
        gather_and_set.keep = (vrs, buffer, values)
        return gather_and_set

    def get_and_scatter():
        status = fn(inst.handle, vr_ptr, n, buf_ptr)
        values[index] = buffer
        return status
    get_and_scatter.keep = (vrs, buffer, values)
    return get_and_scatter


def plan_order(system: System) -> list[str]:
    """The gauss-seidel evaluation order as ``'set comp.var'``/``'get comp.var'`` strings
    (for inspection and tests; raises AlgebraicLoopError for a loop)."""
    return [("get " if kind == "out" else "set ") + system.scalar_name(c, vr)
            for c, vr, kind in _Plan(system).order]


def simulate(system: System, csv_path: Path | None = None,
             progress: Callable[[int, int], None] | None = None,
             flush_seconds: float = 1.0) -> RunResult:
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

    Returns
    -------
    RunResult
        The rows recorded (also those before a failure) and the failure, if any.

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
    instances: list[_Instance] = []
    recorder = None
    started = _time.perf_counter()
    done = 0
    failure = None
    plan = _Plan(system)  # an algebraic loop is refused before any FMU is loaded
    workdir = tempfile.mkdtemp(prefix="ehst_cosim_")
    try:
        unzipped: dict[Path, str] = {}
        for index, comp in enumerate(system.components):
            path = comp.interface.path
            if path not in unzipped:
                unzipped[path] = extract(str(path), unzipdir=f"{workdir}/{index}")
            instances.append(_Instance(index, comp.name, comp.interface, unzipped[path],
                                       messages))
        plan.bind(instances)
        recorder = Recorder(plan.columns, n_steps // every + 1, csv_path, flush_seconds)
        now = t0
        try:
            _initialize(system, instances, plan, t0, sim.stop_time)
            if sim.algorithm == "jacobi":
                done = _run_jacobi(instances, plan, recorder, t0, h, n_steps, every, progress)
            else:
                done = _run_gauss_seidel(instances, plan, recorder, t0, h, n_steps, every,
                                         progress)
        except _StepFailed as failed:
            done = failed.step
            now = t0 + done * h
            inst = instances[failed.instance]
            inst.failed = True
            failure = _failure(inst, failed, now, messages)
    finally:
        try:
            if recorder is not None:
                recorder.close()
        finally:
            for inst in reversed(instances):
                inst.free()
            shutil.rmtree(workdir, ignore_errors=True)
    rows = recorder.rows.copy()
    return RunResult(plan.columns, rows, done, _time.perf_counter() - started, failure,
                     tuple(messages))


def _failure(inst: _Instance, failed: _StepFailed, now: float, messages) -> RunFailure:
    said = tuple(m.message for m in messages if m.component == inst.name and m.status >= 1)
    status = STATUS_NAMES[failed.status] if 0 <= failed.status < len(STATUS_NAMES) else str(
        failed.status)
    return RunFailure(now, inst.name, inst.interface.model_name, failed.function, status,
                      said[-5:])


def _initialize(system: System, instances: list[_Instance], plan: _Plan, t0: float,
                t_stop: float) -> None:
    """Instantiate, set parameters, propagate in initialization mode, exit it."""
    def checked(inst: _Instance, function: str, call):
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


def _run_gauss_seidel(instances, plan, recorder, t0, h, n_steps, every, progress) -> int:
    steppers = _steppers(instances)
    propagate, extra = plan.propagate, plan.record_extra
    values, index = plan.values, plan.record_index
    report = _progress_every(n_steps)
    k = 0
    try:
        for k in range(n_steps + 1):
            t = t0 + k * h
            _run_calls(propagate)
            if k % every == 0:
                if extra:
                    _run_calls(extra)
                recorder.append(t, values, index)
            if k == n_steps:
                break
            _step_all(steppers, t, h)
            if progress is not None and k % report == 0:
                progress(k, n_steps)
    except _StepFailed as failed:
        failed.step = k
        raise
    if progress is not None:
        progress(n_steps, n_steps)
    return n_steps


def _run_jacobi(instances, plan, recorder, t0, h, n_steps, every, progress) -> int:
    steppers = _steppers(instances)
    transfer, extra = plan.jacobi_transfer, plan.record_extra
    values, index = plan.values, plan.record_index
    report = _progress_every(n_steps)
    at = 0  # the communication point the master is at: a failure happens at t_at
    try:
        _run_calls(plan.propagate)  # consistent values at t0 after initialization
        if extra:
            _run_calls(extra)
        recorder.append(t0, values, index)
        for k in range(n_steps):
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
