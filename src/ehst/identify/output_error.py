"""Refinement by output error: the plant's own model (the compiled kernel, in process)
driven by the recorded currents over short windows, each started from the state the
readings give at its start, fitted to the readings with scipy's least_squares.

Windows keep the strokes' integration drift (the table is an integrator of the valve flow)
from dominating: within WINDOW s an error of the flow gain shows as a growing stroke error,
not as a drift that the closed loop of the real test corrected long ago.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from ..physics.actuator import friction_force
from ..physics.geometry import (
    KinematicsError,
    actuator_geometry,
    forward_kinematics,
    stroke_jacobian,
)
from ..physics.kinematics import decomposition_matrix
from ..physics.parameters import ParameterError, PlantParameters
from ..physics.plant import PlantModel
from ..physics.rigid_body import mass_matrix, static_gravity_force
from ..physics.trajectory import simulate_outputs
from .data import RecordedTest
from .signals import derivative, pose_from_strokes, smoothed, spool_response

#: window length (s) and the most windows simulated per evaluation (evenly spread)
WINDOW = 0.1
MAX_WINDOWS = 40
#: the fitted signals (the record's, where it has them)
FITTED = ("x_act", "p_load", "a_act")
#: relative bounds of each parameter around its start
RELATIVE_BOUNDS = (0.05, 20.0)
#: a floor (in the parameter's unit) for a start of zero, so that it has a scale
SCALE_FLOOR = {"dead_zone": 1e-3, "leakage_coefficient": 1e-13, "stribeck_friction": 1.0,
               "coulomb_friction": 1.0, "viscous_damping": 10.0}


@dataclass(frozen=True)
class WindowData:
    """Readings and starting states of the windows the fit simulates."""

    starts: np.ndarray  # sample index of each window's start
    length: int  # samples a window compares (its steps + 1)
    pose: np.ndarray  # (windows, 6) at each start, exact forward kinematics of the strokes
    pose_rate: np.ndarray  # (windows, 6) at each start
    pressure: np.ndarray | None  # (windows, 8) at each start (None: the static ones)
    scales: dict  # signal -> RMS of its variation (the residuals' unit)


def window_data(test: RecordedTest, params: PlantParameters) -> WindowData:
    """The windows of ``test``: every WINDOW s, at most MAX_WINDOWS of them."""
    step, n = test.step, test.time.size
    length = max(int(round(WINDOW / step)), 20) + 1
    first, last = 50, n - length - 50
    if last <= first:
        starts = np.array([0])
        length = n
    else:
        count = min(MAX_WINDOWS, (last - first) // (length - 1) + 1)
        starts = np.linspace(first, last, count).round().astype(int)
    pose, pose_rate = start_poses(test, params, starts)
    pressure = start_pressures(test, params, starts)
    scales = {name: float(np.std(test.signals[name] - test.signals[name].mean(axis=0)))
              for name in fitted_signals(test)}
    return WindowData(starts, length, pose, pose_rate, pressure, scales)


def fitted_signals(test: RecordedTest) -> tuple[str, ...]:
    """The recorded signals the fit compares: all of FITTED the record has, but only the
    strokes without load pressures (the accelerations then rest on the unidentified oil
    column and friction: measured, they biased the flow gain by -18 %)."""
    if not test.has("p_load"):
        return ("x_act",)
    return tuple(name for name in FITTED if test.has(name))


def start_pressures(test: RecordedTest, params: PlantParameters, starts):
    """Load pressures (len(starts), 8) Pa at the window starts: the smoothed readings; else
    (f + friction(v)) / A with ``params``' friction and f the load cells' forces or, without
    them, the least-norm actuator forces the recorded motion needs (M q'' - Q_g)."""
    if test.has("p_load"):
        return smoothed(test.signals["p_load"])[starts]
    velocity = derivative(test.signals["x_act"], test.step)[starts]
    friction = friction_force(velocity, params.viscous_damping, params.coulomb_friction,
                              params.stribeck_friction, params.stribeck_velocity,
                              params.friction_velocity)
    if test.has("f_act"):
        force = smoothed(test.signals["f_act"])[starts]
    else:  # the forces the motion needs: M q'' - Q_g, spread at least norm (no internal)
        acc = (smoothed(test.signals["a_act"]) if test.has("a_act")
               else derivative(test.signals["x_act"], test.step, order=2))[starts]
        jac = decomposition_matrix(params.rotation_scale)
        pose_acc = pose_from_strokes(acc, params.rotation_scale)
        wrench = pose_acc @ mass_matrix(params).T - static_gravity_force(params)
        force = wrench @ np.linalg.pinv(jac)
    return (force + friction) / params.area


def start_poses(test: RecordedTest, params: PlantParameters, starts):
    """(pose, pose rate) (len(starts), 6) at the samples ``starts``: the exact forward
    kinematics of the smoothed strokes (a 45 mm stroke moves the others by about 1 mm from
    what the small-angle map says) and the exact Jacobian's least squares of their rates."""
    geometry = actuator_geometry(params)
    strokes = smoothed(test.signals["x_act"])[starts]
    rates = derivative(test.signals["x_act"], test.step)[starts]
    poses, pose_rates = np.empty((len(starts), 6)), np.empty((len(starts), 6))
    for w, (stroke, rate) in enumerate(zip(strokes, rates, strict=True)):
        try:
            poses[w] = forward_kinematics(stroke, geometry)
        except KinematicsError:  # strokes no pose explains (a broken channel): least squares
            poses[w] = pose_from_strokes(stroke[None], params.rotation_scale)[0]
        pose_rates[w] = np.linalg.lstsq(stroke_jacobian(poses[w], geometry), rate,
                                        rcond=None)[0]
    return poses, pose_rates


def window_residuals(params: PlantParameters, test: RecordedTest, windows: WindowData):
    """Residuals (simulated minus recorded, in units of each signal's RMS) of every
    window, stacked: (windows, samples, signals, 8)."""
    model = PlantModel(params)
    current = test.current()
    spool, spool_rate = spool_response(current, params, test.step)
    static = model.initial_state()[16:24]
    names = list(windows.scales)
    out = np.empty((windows.starts.size, windows.length, len(names), 8))
    for w, start in enumerate(windows.starts):
        stop = start + windows.length
        x0 = np.concatenate([spool[start], spool_rate[start],
                             windows.pressure[w] if windows.pressure is not None
                             else static, windows.pose[w], windows.pose_rate[w]])
        sim = simulate_outputs(model, x0, current[start:stop - 1], test.step)
        for j, name in enumerate(names):
            out[w, :, j] = ((getattr(sim, name) - test.signals[name][start:stop])
                            / windows.scales[name])
    return np.nan_to_num(out, nan=1e3)


@dataclass(frozen=True)
class OutputErrorFit:
    """The fit's outcome: estimates, the Jacobian and residuals at the optimum."""

    estimates: dict[str, float]
    jacobian: np.ndarray  # d residual / d parameter (in the parameter's unit)
    residuals: np.ndarray  # (windows, samples, signals, 8) at the optimum
    signals: tuple[str, ...]
    evaluations: int


def refine(test: RecordedTest, params: PlantParameters, names, max_evaluations: int = 60):
    """Fit the parameters ``names`` of ``params`` (their values: the start) by output
    error; the other parameters stay as ``params`` has them."""
    names = list(names)
    windows = window_data(test, params)
    scale = np.array([max(abs(getattr(params, n)), SCALE_FLOOR.get(n, 0.0)) or 1.0
                      for n in names])

    def at(z):
        return replace(params, **{n: float(v) for n, v in zip(names, z * scale, strict=True)})

    def fun(z):
        try:
            return window_residuals(at(z), test, windows).ravel()
        except ParameterError:  # a trial set the plant cannot hold: far from the data
            return np.full(windows.starts.size * windows.length * len(windows.scales) * 8,
                           1e3)

    z0 = np.array([getattr(params, n) for n in names]) / scale
    low, high = RELATIVE_BOUNDS
    bounds = (np.where(z0 > 0, z0 * low, 0.0), np.where(z0 > 0, z0 * high, high))
    result = least_squares(fun, np.clip(z0, bounds[0], bounds[1]), bounds=bounds,
                           diff_step=1e-3, x_scale="jac", max_nfev=max_evaluations)
    estimates = {n: float(v) for n, v in zip(names, result.x * scale, strict=True)}
    residuals = result.fun.reshape(windows.starts.size, windows.length, len(windows.scales), 8)
    return OutputErrorFit(estimates, result.jac / scale, residuals, tuple(windows.scales),
                          int(result.nfev))
