"""A run's metrics at the plant's own time: the alignment of the measured signals to their
references, from the wiring (:func:`ehst.cosim.loop_delay.output_age`), and
:func:`ehst.analysis.metrics.run_metrics` with it.

Under jacobi each direct-feedthrough FMU between the plant and the scored output (the
DofMapping's ``pose``/``acc``) adds one communication step, the same hops as a controller's
``measurement_delay_steps``; the reference's own hops are subtracted. Under gauss-seidel the
alignment is 0 and metrics.json is what it always was.
"""

from __future__ import annotations

from ..cosim.loop_delay import output_age

__all__ = ["metrics_alignment", "scored_metrics"]


def metrics_alignment(system) -> dict | None:
    """``{"pose_steps", "acc_steps", "pose_rows", "acc_rows", "source"}``: the communication
    steps and recorded rows by which the scored pose and acceleration lag their references;
    None where both are 0 (or a lag is no whole number of recorded rows)."""
    spec, sim = system.scenario.metrics, system.scenario.simulation
    interval = system.scenario.record.interval
    steps_per_row = 1 if interval is None else max(1, round(interval / sim.step_size))
    lags = {name: max(0, _age(system, measured) - _age(system, reference))
            for name, reference, measured in (("pose", spec.reference_pose, spec.pose),
                                              ("acc", spec.reference_acc, spec.acc))}
    if not any(lags.values()) or any(lag % steps_per_row for lag in lags.values()):
        return None
    return {"pose_steps": lags["pose"], "acc_steps": lags["acc"],
            "pose_rows": lags["pose"] // steps_per_row, "acc_rows": lags["acc"] // steps_per_row,
            "source": "wiring"}


def scored_metrics(system, result) -> dict:
    """The metrics.json content of a recorded run of ``system``, aligned per
    :func:`metrics_alignment`."""
    from ..analysis.metrics import run_metrics

    return run_metrics(result, system.scenario.metrics, metrics_alignment(system))


def _age(system, ref) -> int:
    """Jacobi steps of ``component.port`` (a vector's element ``port[k]`` counts as ``port``)."""
    port = ref.variable.split("[", 1)[0]
    try:
        system.index(ref.component)
    except StopIteration:
        return 0
    return output_age(system, ref.component, port)
