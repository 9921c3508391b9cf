"""What a shaped record asks of the table, against the table's limits, and the largest scale.

A lab checks before it plays a record that the table can: the peak actuator stroke,
velocity and force the drive signal needs, and the valve flow. From the reference (sampled
at the record's step over the whole signal) and the plant parameters, per
actuator i (x1 x2 y1 y2 z1..z4), with J the paper decomposition and S the rotation scaling:

* stroke ``x_i = (J S q)_i`` against the end stops at ``+-stroke``;
* force ``f_i = f_static,i + ((J S)^T)^+ M q''`` (the weight's minimum-norm share plus the
  rigid-body inertia, M the table + payload mass matrix) against the stall force ``A P_s``;
* valve flow ``Q_i = A |v_i|`` against what the fully open valve passes at the load the
  actuator carries then, ``Q_r sqrt((P_s - sign(v_i) f_i/A) / dp_r)`` (the orifice law);
* velocity ``|v_i|`` against the no-load limit ``Q_r sqrt(P_s/dp_r) / A``;
* acceleration: the peak DOF acceleration (reported; its limit is the force).

Stroke, velocity, inertia force and flow grow in proportion to the record's ``scale``; the
weight does not, so the largest scale that fits is found by bisection on the exact checks.
SI units throughout (m, m/s, m/s^2, N, m^3/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.kinematics import PAPER_DECOMPOSITION
from ..physics.parameters import PlantParameters
from ..physics.plant import PlantModel
from ..physics.rigid_body import mass_matrix
from .nominal import paper_scaling

ACTUATORS = ("x1", "x2", "y1", "y2", "z1", "z2", "z3", "z4")


@dataclass(frozen=True)
class Demand:
    """One checked quantity: the peak the record needs and the limit (SI), where it peaks."""

    name: str  # "stroke", "velocity", "force", "valve flow"
    peak: float
    limit: float
    actuator: str
    source: str = ""  # what sets the limit: "" the plant, else e.g. an interlock's key

    @property
    def fits(self) -> bool:
        return self.peak <= self.limit


@dataclass(frozen=True)
class RecordDemand:
    """The demands of a record at its scale, the peak DOF acceleration, the largest scale."""

    scale: float
    demands: tuple[Demand, ...]
    peak_acceleration: np.ndarray  # (6,) m/s^2 (rad/s^2 for rotations)
    largest_scale: float
    limiting: str  # name of the demand that sets largest_scale

    @property
    def fits(self) -> bool:
        return all(d.fits for d in self.demands)

    def first_exceeded(self) -> Demand | None:
        """The demand furthest beyond its limit, or None."""
        over = [d for d in self.demands if not d.fits]
        return max(over, key=lambda d: d.peak / max(d.limit, 1e-300)) if over else None


class _Motion:
    """Actuator stroke, velocity and inertia force of the unscaled motion, and the weight."""

    def __init__(self, reference, params: PlantParameters, dt: float, wrench=None) -> None:
        times = np.arange(0.0, reference.duration + 0.5 * dt, dt)
        samples = np.array([reference.at(t)[:3] for t in times])  # (n, 3, 6)
        jac = PAPER_DECOMPOSITION @ np.diag(paper_scaling(params.rotation_scale))  # (8, 6)
        self.stroke = samples[:, 0] @ jac.T
        self.velocity = samples[:, 1] @ jac.T
        # minimum-norm actuator forces whose generalised force J^T f is M q'' - f_ext
        load = samples[:, 2] @ mass_matrix(params).T
        if wrench is not None:
            load = load - wrench(samples[:, 0], samples[:, 2], dt)
        self.inertia = load @ np.linalg.pinv(jac.T).T
        self.acc_peak = np.max(np.abs(samples[:, 2]), axis=0)
        self.static = PlantModel(params).static_forces  # (8,) N, holding the weight


def record_demand(reference, params: PlantParameters | None = None,
                  sample_dt: float | None = None, tighter: dict | None = None,
                  wrench=None) -> RecordDemand:
    """The :class:`RecordDemand` of ``reference`` (a record ReferenceSignal) on ``params``.

    ``sample_dt``: the step (s) the motion is sampled at; default the record's own step
    (``reference.record_step``), on which the shaped displacement is smooth. ``tighter``:
    demand name ("stroke", "velocity", "force") -> (limit in SI, its source), limits that
    replace the plant's where they are lower (a scenario's interlocks). ``wrench(pose, acc,
    dt)``: what rides on the table besides the payload (a specimen) exerts on it, (n, 6) N
    and N m for the table's pose and acceleration (n, 6) sampled every dt s (linear in the
    motion, so it scales with the record as the inertia does); the actuators supply the
    rest of M q'' (the plant's f_ext).
    """
    p = params if params is not None else PlantParameters()
    motion = _Motion(reference, p, sample_dt if sample_dt is not None else
                     reference.record_step, wrench)
    scale = float(reference.params.scale)

    def demands_at(factor: float) -> tuple[Demand, ...]:
        return _tightened(_demands(motion, p, factor), tighter or {})

    current = demands_at(1.0)
    # every demand grows monotonically with the factor: bisect the largest that fits
    if scale == 0.0:
        return RecordDemand(scale, current, motion.acc_peak, math.inf, "")
    low, high = 0.0, 1.0
    while all(d.fits for d in demands_at(high)) and high < 1e6:
        low, high = high, 2.0 * high
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if all(d.fits for d in demands_at(mid)) else (low, mid)
    limiting = next((d.name + (f", {d.source}" if d.source else "") for d in demands_at(high)
                     if not d.fits), "")
    return RecordDemand(scale, current, motion.acc_peak, scale * low, limiting)


def _tightened(demands: tuple[Demand, ...], tighter: dict) -> tuple[Demand, ...]:
    """``demands`` with each limit of ``tighter`` (name -> (limit, source)) where lower."""
    out = []
    for d in demands:
        limit, source = tighter.get(d.name, (math.inf, ""))
        out.append(Demand(d.name, d.peak, limit, d.actuator, source) if limit < d.limit else d)
    return tuple(out)


def _demands(motion: _Motion, p: PlantParameters, factor: float) -> tuple[Demand, ...]:
    stroke = factor * np.abs(motion.stroke)
    velocity = factor * motion.velocity
    force = motion.static + factor * motion.inertia
    stall = p.area * p.supply_pressure
    flow = p.area * np.abs(velocity)
    # drop across the metering edge the flow passes: P_s - sign(v) P_L
    drop = np.maximum(p.supply_pressure - np.sign(velocity) * force / p.area, 0.0)
    available = p.rated_flow * np.sqrt(drop / p.rated_pressure_drop)
    usage = np.where(flow > 0.0, flow / np.maximum(available, 1e-300), 0.0)
    worst_flow = np.unravel_index(np.argmax(usage), usage.shape)
    free_velocity = p.rated_flow * math.sqrt(p.supply_pressure / p.rated_pressure_drop) / p.area

    def peak(values):
        k, i = np.unravel_index(np.argmax(values), values.shape)
        return float(values[k, i]), ACTUATORS[i]

    s, s_at = peak(stroke)
    v, v_at = peak(np.abs(velocity))
    f, f_at = peak(np.abs(force))
    q = float(flow[worst_flow])
    return (Demand("stroke", s, p.stroke, s_at),
            Demand("velocity", v, free_velocity, v_at),
            Demand("force", f, stall, f_at),
            Demand("valve flow", q, float(available[worst_flow]), ACTUATORS[worst_flow[1]]))
