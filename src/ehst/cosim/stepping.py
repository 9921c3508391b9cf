"""The stepping of a co-simulation run: initialization and the gauss-seidel and jacobi loops
over communication points (the semantics are described in :mod:`ehst.cosim.master`).

Every FMI call's status is checked; a Discard, Error or Fatal raises :class:`StepFailed`
carrying the instance, the call and the step, which the master turns into a
:class:`~ehst.cosim.result.RunFailure`.
"""

from __future__ import annotations

from fmpy.fmi1 import FMICallException

from .instance import STATUS_NAMES, FmuInstance, LogMessage
from .plan import Plan
from .result import RunFailure
from .system import System

__all__ = ["StepFailed", "failure_of", "initialize", "run_gauss_seidel", "run_jacobi"]


class StepFailed(Exception):
    """An FMI call returned Discard, Error or Fatal (status), at communication step ``step``."""

    def __init__(self, instance: int, function: str, status: int, step: int = 0):
        super().__init__(function)
        self.instance, self.function, self.status, self.step = instance, function, status, step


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
    def checked(inst: FmuInstance, function: str, call):
        try:
            call()
        except FMICallException as error:
            raise StepFailed(inst.index, function, int(error.status)) from None

    for inst in instances:
        try:
            inst.instantiate()
        except Exception:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            raise StepFailed(inst.index, "fmi2Instantiate", 3) from None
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
    run_calls(plan.propagate)
    for inst in instances:
        checked(inst, "fmi2ExitInitializationMode", inst.fmu.exitInitializationMode)
        inst.initialized = True
        if any(m.component == inst.name and m.status >= 3 for m in messages):
            raise StepFailed(inst.index, "fmi2ExitInitializationMode", 3)


def run_calls(calls) -> None:
    for call, index, name in calls:
        status = call()
        if status > 1:
            raise StepFailed(index, name, status)


def _step_all(steppers, t: float, h: float) -> None:
    for do_step, handle, index in steppers:
        status = do_step(handle, t, h, 1)
        if status > 1:
            raise StepFailed(index, "fmi2DoStep", status)


def _steppers(instances):
    return [(inst.do_step, inst.handle_arg, inst.index) for inst in instances]


def _flat(calls) -> list:
    """``(function, arguments, instance index, name)`` of each call of ``calls`` (after
    instantiation): a direct call's ctypes function with its argument objects, so that the
    loop calls it without the wrapper's Python frame; any other call as it is."""
    flat = []
    for call, index, name in calls:
        raw = getattr(call, "arguments", None)
        if raw is None:
            flat.append((call, (), index, name))
        else:
            fn, inst, *args = raw
            flat.append((fn, (inst.handle_arg, *args), index, name))
    return flat


def _progress_every(n_steps: int) -> int:
    return max(1, n_steps // 100)


def run_gauss_seidel(instances, plan, recorder, t0, h, n_steps, every, progress, interlock, stop,
                      start=0, checkpoint=None) -> int:
    """Step from ``start`` to ``n_steps``; return the steps done (fewer if stopped).

    ``interlock(k)`` checks the values of ``t_k`` (a reason if an interlock trips) and
    ``stop()`` asks for a stop request, both after the row of ``t_k``; ``checkpoint(k)``
    takes a checkpoint at its due step and returns the next one; ``progress(k, n_steps)``.
    """
    steppers = _steppers(instances)
    propagate, extra = _flat(plan.propagate), plan.record_extra
    values, index, append = plan.values, plan.record_index, recorder.append
    report = _progress_every(n_steps)
    due = checkpoint.first_due if checkpoint is not None else -1
    k = start
    try:
        for k in range(start, n_steps + 1):
            if k == due and k < n_steps:
                due = checkpoint(k)
            t = t0 + k * h
            for call, arguments, instance, name in propagate:  # run_calls, inlined
                status = call(*arguments)
                if status > 1:
                    raise StepFailed(instance, name, status)
            if k % every == 0:
                if extra:
                    run_calls(extra)
                append(t, values, index)
            if k == n_steps:
                break
            if interlock(k) or stop():  # an interlock trips, or a stop was requested
                return k
            for do_step, handle, instance in steppers:  # _step_all, inlined
                status = do_step(handle, t, h, 1)
                if status > 1:
                    raise StepFailed(instance, "fmi2DoStep", status)
            if progress is not None and k % report == 0:
                progress(k, n_steps)
    except StepFailed as failed:
        failed.step = k
        raise
    if progress is not None:
        progress(n_steps, n_steps)
    return n_steps


def run_jacobi(instances, plan, recorder, t0, h, n_steps, every, progress, interlock, stop,
                start=0, checkpoint=None) -> int:
    steppers = _steppers(instances)
    transfer, extra = plan.jacobi_transfer, plan.record_extra
    values, index = plan.values, plan.record_index
    report = _progress_every(n_steps)
    due = checkpoint.first_due if checkpoint is not None else -1
    at = start  # the communication point the master is at: a failure happens at t_at
    try:
        if start == 0:
            run_calls(plan.propagate)  # consistent values at t0 after initialization
            if extra:
                run_calls(extra)
            recorder.append(t0, values, index)
        for k in range(start, n_steps):
            if k == due:
                due = checkpoint(k)
            if interlock(k) or stop():  # an interlock trips, or a stop was requested
                return k
            _step_all(steppers, t0 + k * h, h)
            at = k + 1
            run_calls(transfer)
            if at % every == 0:
                if extra:
                    run_calls(extra)
                recorder.append(t0 + at * h, values, index)
            if progress is not None and k % report == 0:
                progress(k, n_steps)
    except StepFailed as failed:
        failed.step = at
        raise
    if progress is not None:
        progress(n_steps, n_steps)
    return n_steps
