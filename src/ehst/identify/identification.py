"""The whole method: closed-form start, output-error refinement, intervals, fit errors.

:func:`identify` takes a :class:`~.data.RecordedTest` and the scenario's plant parameters
and returns the content of identification.json (docs/identification.md).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import EhstError
from ..physics.parameters import PlantParameters
from . import closed_form
from .data import DataError, RecordedTest
from .output_error import refine, window_data, window_residuals
from .parameters import COMBINATIONS, IDENTIFIABLE, missing_signals, unit_of
from .signals import derivative, pose_from_strokes
from .uncertainty import RELATIVE_HALF_WIDTH_LIMIT, uncertainty

FLOW_PARAMETERS = ("rated_flow", "leakage_coefficient", "bulk_modulus", "dead_zone")


class IdentifyError(ValueError, EhstError):
    """A request ``ehst identify`` cannot carry out (the message says what was expected)."""


def checked_names(names, test: RecordedTest) -> list[str]:
    """The parameters asked for, checked; IdentifyError naming an unknown one."""
    for name in names:
        if name not in IDENTIFIABLE:
            raise IdentifyError(f"--parameters: '{name}' cannot be identified: expected "
                                f"some of {', '.join(IDENTIFIABLE)}")
    if not test.has("x_act"):
        raise DataError(f"{test.source}: no stroke columns x_act[1..8]: every parameter "
                        "needs the strokes' response to the valve current")
    return list(dict.fromkeys(names))


def closed_form_start(test: RecordedTest, params: PlantParameters) -> dict[str, float]:
    """The closed-form estimates the record's signals allow (may be empty)."""
    step = test.step
    velocity = derivative(test.signals["x_act"], step)
    start: dict[str, float] = {}
    pressure = test.signals.get("p_load")
    if pressure is not None:
        start.update(closed_form.flow_fit(test.current(), velocity, pressure,
                                          derivative(pressure, step), params, step))
    force = test.signals.get("f_act") if pressure is None else None
    if pressure is not None or force is not None:
        acc = (test.signals["a_act"] if test.has("a_act")
               else derivative(test.signals["x_act"], step, order=2))
        start.update(closed_form.motion_fit(pose_from_strokes(acc, params.rotation_scale),
                                            velocity, pressure, force, params))
    return {k: v for k, v in start.items() if math.isfinite(v)}


def closed_form_only(test: RecordedTest, params: PlantParameters, names) -> dict:
    """{name: (estimate, low, high)} of the parameters the closed form gives better than the
    output-error fit can: the payload's mass from load cells without load pressures (the
    windows' force balance would rest on the unidentified oil column and friction)."""
    if "payload_mass" not in names or test.has("p_load") or not test.has("f_act"):
        return {}
    acc = (test.signals["a_act"] if test.has("a_act")
           else derivative(test.signals["x_act"], test.step, order=2))
    pose_acc = pose_from_strokes(acc, params.rotation_scale)
    return {"payload_mass": closed_form.load_cell_mass(pose_acc, test.signals["f_act"],
                                                       params)}


def identify(test: RecordedTest, initial: PlantParameters, names) -> dict:
    """identification.json's content for ``test`` from the scenario's ``initial``."""
    names = checked_names(names, test)
    lacking = {n: missing_signals(n, test.signals) for n in names}
    start_values = closed_form_start(test, initial)
    closed = closed_form_only(test, initial, names)
    fitted = [n for n in names if lacking[n] is None and n not in closed]
    start = replace(initial, **{n: max(v, 0.0) for n, v in start_values.items()
                                if n in fitted},
                    **{n: value[0] for n, value in closed.items()})
    fit = refine(test, start, fitted) if fitted else None
    spread = uncertainty(fitted, fit.jacobian, fit.residuals) if fit else None
    parameters = {}
    for name in names:
        entry = {"estimate": None, "initial": getattr(initial, name), "unit": unit_of(name),
                 "interval95": None, "closed_form": start_values.get(name),
                 "identified": False}
        if name in COMBINATIONS:
            entry["combination"] = COMBINATIONS[name]
        if lacking[name] is not None:
            entry["note"] = f"not identified: the record has no {lacking[name]}"
        elif name in closed:
            estimate, low, high = closed[name]
            entry.update(estimate=estimate, interval95=[low, high], identified=True,
                         note="from the load cells' force balance alone (closed form): "
                         "without load pressures the simulation's forces are not known")
        else:
            estimate = fit.estimates[name]
            low, high = spread.interval95(name, estimate)
            wide = (high - low) / 2.0 > RELATIVE_HALF_WIDTH_LIMIT * max(abs(estimate), 1e-300)
            entry.update(interval95=[low, high], identified=not wide,
                         estimate=None if wide else estimate)
            if wide:
                entry["note"] = ("not identified: the data leave it undetermined (95 % "
                                 f"interval {low:.4g} .. {high:.4g} {unit_of(name)})")
        if spread is not None and name in fitted:
            partners = [b if a == name else a for a, b, _ in spread.correlated_pairs()
                        if name in (a, b)]
            if partners:
                entry["not_separated_from"] = partners
        parameters[name] = entry
    return {"record": test.source, "samples": int(test.time.size), "step": test.step,
            "signals": sorted(test.signals), "parameters": parameters,
            **(_fit_summary(test, start, fit, spread) if fit else {})}


def _fit_summary(test, start, fit, spread) -> dict:
    return {
        "not_separated": [{"parameters": [a, b], "correlation": r}
                          for a, b, r in spread.correlated_pairs()],
        "condition_number": spread.condition,
        "autocorrelation_samples": spread.autocorrelation_samples,
        "evaluations": fit.evaluations,
        "fit_error": fit_errors(test, fit.residuals, fit.signals),
    }


def estimated_parameters(identification: dict, initial: PlantParameters) -> PlantParameters:
    """``initial`` with the identified estimates (the others as they were)."""
    return replace(initial, **{n: e["estimate"] for n, e in
                               identification["parameters"].items() if e["identified"]})


def fit_errors(test: RecordedTest, residuals: np.ndarray, signals) -> dict[str, list]:
    """Per signal, per actuator: RMS of simulated minus recorded over the windows, over the
    RMS of the recorded signal's variation (0: exact; 1: as large as the signal)."""
    windows = window_data(test, PlantParameters())
    out = {}
    for j, name in enumerate(signals):
        recorded = test.signals[name]
        spread = np.std(recorded, axis=0)
        error = np.sqrt(np.mean(residuals[:, :, j] ** 2, axis=(0, 1))) * windows.scales[name]
        out[name] = [float(e / s) for e, s in zip(error, spread, strict=True)]
    return out


def prediction_errors(test: RecordedTest, params: PlantParameters) -> dict[str, float]:
    """Per signal, the normalised error (as :func:`fit_errors`, mean over the actuators)
    of ``params``' model predicting the windows of ``test``."""
    if not test.has("x_act"):
        raise DataError(f"{test.source}: no stroke columns x_act[1..8]: a validation record "
                        "needs the strokes (to start each window from)")
    windows = window_data(test, params)
    residuals = window_residuals(params, test, windows)
    return {name: float(np.mean(errors))
            for name, errors in fit_errors(test, residuals, tuple(windows.scales)).items()}
