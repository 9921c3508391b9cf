"""A run's metrics at the plant's own time, and the one writer of ``metrics.json``.

The alignment of the measured signals to their references comes from the wiring
(:func:`ehst.cosim.loop_delay.output_age`), and :func:`ehst.analysis.metrics.run_metrics` is
given it. Under jacobi each direct-feedthrough FMU between the plant and the scored output (the
DofMapping's ``pose``/``acc``) adds one communication step, the same hops as a controller's
``measurement_delay_steps``; the reference's own hops are subtracted. Under gauss-seidel the
alignment is 0 and metrics.json is what it always was.
"""

from __future__ import annotations

from pathlib import Path

from ..cosim.loop_delay import output_age
from ..cosim.result import Outcome
from ..files import write_json

__all__ = ["metrics_alignment", "scored_metrics", "stopped_at", "write_metrics"]


def stopped_at(system, result) -> float:
    """The time (s) of the communication point where the run of ``system`` ended."""
    sim = system.scenario.simulation
    return sim.start_time + result.steps * sim.step_size


def metrics_alignment(system) -> dict | None:
    """``{"pose_steps", "acc_steps", "pose_rows", "acc_rows", "source"}``: the communication
    steps and recorded rows by which the scored pose and acceleration lag their references;
    None where both are 0 (or a lag is no whole number of recorded rows)."""
    spec, steps_per_row = system.scenario.metrics, system.scenario.steps_per_row
    lags = {name: max(0, _age(system, measured) - _age(system, reference))
            for name, reference, measured in (("pose", spec.reference_pose, spec.pose),
                                              ("acc", spec.reference_acc, spec.acc))}
    if not any(lags.values()) or any(lag % steps_per_row for lag in lags.values()):
        return None
    return {"pose_steps": lags["pose"], "acc_steps": lags["acc"],
            "pose_rows": lags["pose"] // steps_per_row, "acc_rows": lags["acc"] // steps_per_row,
            "source": "wiring"}


def scored_metrics(system, result) -> dict:
    """The metrics of a recorded run of ``system``, aligned per :func:`metrics_alignment`."""
    from ..analysis.metrics import run_metrics

    return run_metrics(result, system.scenario.metrics, metrics_alignment(system))


def write_metrics(system, result, out: Path) -> dict | None:
    """Write ``out/metrics.json`` for a run of ``system`` with [metrics]; its content (None
    without [metrics]). A run that ended early (an interlock, a signal) is marked
    ``"complete": false`` with where and why it stopped, and scored on its rows so far."""
    if not system.scenario.metrics.enabled:
        return None
    if result.outcome is Outcome.COMPLETED:
        metrics = scored_metrics(system, result)
    else:
        metrics = {**_incomplete_marks(system, result), **_scored_so_far(system, result)}
    write_json(out / "metrics.json", metrics)
    return metrics


def _incomplete_marks(system, result) -> dict:
    return {"complete": False, "stopped_at": stopped_at(system, result),
            "stopped_by": result.stopped_by, "rows": result.row_count,
            "interlock": result.trip_json()}


def _scored_so_far(system, result) -> dict:
    try:
        return scored_metrics(system, result) if result.row_count > 1 else {}
    except (ValueError, IndexError):  # too few rows for the spectral estimates
        return {}


def _age(system, ref) -> int:
    """Jacobi steps of ``component.port`` (a vector's element ``port[k]`` counts as ``port``)."""
    port = ref.variable.split("[", 1)[0]
    try:
        system.index(ref.component)
    except StopIteration:
        return 0
    return output_age(system, ref.component, port)
