"""The stepping of a co-simulation run: initialization and the gauss-seidel and jacobi loops
over communication points (the semantics are described in :mod:`ehst.cosim.master`).

The loops call FMI and, at each point, the run's observers
(:mod:`ehst.cosim.participants`), all given in one :class:`Loop`, and return why they ended
(:class:`LoopEnd`). Every FMI status goes
through one check: a Discard, Error or Fatal raises :class:`StepFailed` carrying the instance,
the call and the step (raw calls: :func:`run_calls` and :func:`step_all`, the same two lines;
fmpy's wrappers, which raise on such a status: :func:`fmpy_call`), which the master turns into a
:class:`~ehst.cosim.result.RunFailure`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from fmpy.fmi1 import FMICallException

from .instance import STATUS_NAMES, FmuInstance, LogMessage
from .plan import Plan
from .result import RunFailure
from .system import System

__all__ = ["Loop", "LoopEnd", "StepFailed", "failure_of", "fmpy_call", "initialize",
           "run_gauss_seidel", "run_jacobi"]


class StepFailed(Exception):
    """An FMI call returned Discard, Error or Fatal (status), at communication step ``step``."""

    def __init__(self, instance: int, function: str, status: int, step: int = 0):
        super().__init__(function)
        self.instance, self.function, self.status, self.step = instance, function, status, step


def fmpy_call(inst: FmuInstance, function: str, call: Callable[[], object],
              step: int = 0) -> None:
    """``call()`` through fmpy's wrappers, whose failed status becomes StepFailed."""
    try:
        call()
    except FMICallException as error:
        raise StepFailed(inst.index, function, int(error.status), step) from None


def run_calls(calls) -> None:
    """Make ``calls`` ((function, arguments, instance index, name) each, see :func:`flat`);
    a status above fmi2Warning raises StepFailed."""
    for call, arguments, instance, name in calls:
        status = call(*arguments)
        if status > 1:
            raise StepFailed(instance, name, status)


def step_all(steppers, t: float, h: float) -> None:
    """fmi2DoStep from ``t`` over ``h`` on every FMU (``steppers``: see :class:`Loop`)."""
    for do_step, handle, instance in steppers:
        status = do_step(handle, t, h, 1)
        if status > 1:
            raise StepFailed(instance, "fmi2DoStep", status)


def failure_of(inst: FmuInstance, failed: StepFailed, now: float, messages) -> RunFailure:
    said = tuple(m.message for m in messages if m.component == inst.name and m.status >= 1)
    status = STATUS_NAMES[failed.status] if 0 <= failed.status < len(STATUS_NAMES) else str(
        failed.status)
    return RunFailure(now, inst.name, inst.interface.model_name, failed.function, status,
                      said[-5:])


def initialize(system: System, instances: list[FmuInstance], plan: Plan, t0: float,
               t_stop: float, messages: list[LogMessage]) -> None:
    """Instantiate, set parameters, propagate in initialization mode, exit it.

    An FMU that logs an fmi2Error-level message while initializing is refused here even when
    the call returned fmi2OK: that is how our PythonFMU slaves refuse bad parameters (see
    ``ehst.fmi.slave``), and it stops the run before its first step.
    """
    for inst in instances:
        try:
            inst.instantiate()
        except Exception:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            raise StepFailed(inst.index, "fmi2Instantiate", 3) from None
    for inst in instances:
        comp = system.components[inst.index]
        fmpy_call(inst, "fmi2SetupExperiment",
                  lambda inst=inst: inst.fmu.setupExperiment(startTime=t0, stopTime=t_stop))
        for assignment in comp.parameters:
            setter = {"Real": inst.fmu.setReal, "Integer": inst.fmu.setInteger,
                      "Enumeration": inst.fmu.setInteger, "Boolean": inst.fmu.setBoolean,
                      "String": inst.fmu.setString}[assignment.type]
            fmpy_call(inst, f"fmi2Set{assignment.type} ({assignment.name})",
                      lambda s=setter, a=assignment: s(list(a.vrs), list(a.values)))
    for inst in instances:
        fmpy_call(inst, "fmi2EnterInitializationMode", inst.fmu.enterInitializationMode)
    run_calls(flat(plan.propagate))
    for inst in instances:
        fmpy_call(inst, "fmi2ExitInitializationMode", inst.fmu.exitInitializationMode)
        inst.initialized = True
        if any(m.component == inst.name and m.status >= 3 for m in messages):
            raise StepFailed(inst.index, "fmi2ExitInitializationMode", 3)


def flat(calls) -> list:
    """``(function, arguments, instance index, name)`` of each plan call (after
    instantiation): a direct call's ctypes function with its argument objects, so that the
    loop calls it without the wrapper's Python frame; any other call as it is."""
    out = []
    for planned in calls:
        raw = getattr(planned.call, "arguments", None)
        if raw is None:
            out.append((planned.call, (), planned.instance, planned.name))
        else:
            fn, inst, *args = raw
            out.append((fn, (inst.handle_arg, *args), planned.instance, planned.name))
    return out


class LoopEnd(NamedTuple):
    """Where and why a step loop ended: ``step`` k of the point ``t_k``; ``reason`` None when
    the run reached its stop time, else the observer's reason (``"interlock"``, a signal's
    name)."""

    step: int
    reason: str | None


@dataclass
class Loop:
    """What a step loop runs: the FMUs and their plan, the time grid ``t_k = t0 + k*h`` for
    ``k`` to ``n_steps``, the observers (:class:`~ehst.cosim.participants.Observer`, in order:
    the recorder first) and the checkpoint taker (None: no checkpoints)."""

    instances: list[FmuInstance]
    plan: Plan
    t0: float
    h: float
    n_steps: int
    observers: tuple
    checkpoint: Callable[[int], int] | None = None

    def steppers(self) -> list:
        return [(inst.do_step, inst.handle_arg, inst.index) for inst in self.instances]

    def first_due(self) -> int:
        return self.checkpoint.first_due if self.checkpoint is not None else -1

    def finish(self) -> LoopEnd:
        """Every observer's ``finish`` at the last point; the first reason given."""
        reasons = [observer.finish(self.n_steps) for observer in self.observers]
        return LoopEnd(self.n_steps, next((r for r in reasons if r), None))


def run_gauss_seidel(loop: Loop, start: int = 0) -> LoopEnd:
    """Step from ``start`` to ``loop.n_steps``. At each point: a checkpoint if due, the
    propagation, the observers (the first reason ends the loop there), the steps."""
    steppers, take = loop.steppers(), loop.checkpoint
    observers = tuple(observer.observe for observer in loop.observers)
    propagate = flat(loop.plan.propagate)
    t0, h, n_steps, due = loop.t0, loop.h, loop.n_steps, loop.first_due()
    k = start
    try:
        for k in range(start, n_steps):
            if k == due:
                due = take(k)
            t = t0 + k * h
            run_calls(propagate)
            for observe in observers:
                reason = observe(k)
                if reason:
                    return LoopEnd(k, reason)
            step_all(steppers, t, h)
        k = n_steps
        run_calls(propagate)
        return loop.finish()
    except StepFailed as failed:
        failed.step = k
        raise


def run_jacobi(loop: Loop, start: int = 0) -> LoopEnd:
    """As :func:`run_gauss_seidel`, jacobi's way: at each point a checkpoint if due, the
    observers, the steps, then every transfer of the next point."""
    steppers, take = loop.steppers(), loop.checkpoint
    observers = tuple(observer.observe for observer in loop.observers)
    transfer = flat(loop.plan.jacobi_transfer)
    t0, h, n_steps, due = loop.t0, loop.h, loop.n_steps, loop.first_due()
    at = start  # the communication point the master is at: a failure happens at t_at
    try:
        if start == 0:
            run_calls(flat(loop.plan.propagate))  # consistent values at t0 after initialization
        for k in range(start, n_steps):
            if k == due:
                due = take(k)
            for observe in observers:
                reason = observe(k)
                if reason:
                    return LoopEnd(k, reason)
            step_all(steppers, t0 + k * h, h)
            at = k + 1
            run_calls(transfer)
        return loop.finish()
    except StepFailed as failed:
        failed.step = at
        raise
