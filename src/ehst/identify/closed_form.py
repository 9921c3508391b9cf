"""The start in closed form: linear least squares on each actuator's flow equation and on
the table's equations of motion (docs/identification.md gives the derivation).

Flow (per actuator, shared parameters): A v = K_f xv g(P_s - sgn(xv) P_L) - C_l P_L
- (V/4 beta) dP_L/dt, linear in the flow coefficient K_f = Q_r/sqrt(dp_r), the leakage C_l
and V/(4 beta) given the spool (from the current, through the valve's data-sheet dynamics and
a dead band found by a 1-D search), the velocity and the load pressure.

Motion (pose space, small-angle J0): J0^T (A P_L) - M_0 q'' + Q_g0 = m_p (M_u q'' - G_u)
+ J0^T (B v + (F_c + F_s exp(-v^2/v_s^2)) tanh(v/v_f)), linear in the payload mass and the
three friction coefficients given the pressures and accelerations; with load cells
(f_act) the friction is A P_L - f_act per actuator and the mass comes from J0^T f_act.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize_scalar

from ..physics.kinematics import decomposition_matrix
from ..physics.orifice import signed_sqrt_laminar
from ..physics.parameters import PlantParameters
from ..physics.rigid_body import mass_matrix, static_gravity_force
from .signals import smoothed, spool_response
from .uncertainty import uncertainty

#: samples dropped at each end (the derivative filters' edges, the valve filter's start)
EDGE = 40
#: samples per cluster of the load-cell mass fit's interval (0.1 s at 0.5 ms, as the windows)
CLUSTER_SAMPLES = 200
#: dead bands tried by the flow fit, fraction of rated current (Brent refines the best)
DEAD_ZONE_GRID = np.linspace(0.0, 0.04, 17)


def flow_regressors(current, stroke_rate, pressure, pressure_rate, params: PlantParameters,
                    step: float):
    """(regressors (m, 3), target (m,)) of the flow equation stacked over actuators."""
    spool, _ = spool_response(current, params, step)
    opening = np.clip(spool, -1.0, 1.0)
    drop = params.supply_pressure - np.sign(opening) * pressure
    flow_shape = opening * signed_sqrt_laminar(drop, params.laminar_pressure)
    cut = slice(EDGE, -EDGE)
    # the same smoothing on every term: the derivatives are Savitzky-Golay ones, so the
    # spool and pressure terms pass the same filter (else its gain at the 30 Hz hydraulic
    # mode biases the flow gain: measured -5 %)
    columns = [smoothed(flow_shape)[cut], -smoothed(pressure)[cut], -pressure_rate[cut]]
    return (np.stack([c.ravel() for c in columns], axis=1),
            params.area * stroke_rate[cut].ravel())


def flow_fit(current, stroke_rate, pressure, pressure_rate, params: PlantParameters,
             step: float) -> dict[str, float]:
    """rated_flow, leakage_coefficient, bulk_modulus (for the scenario's total_volume) and
    dead_zone from the flow equation; the dead band by a grid search and a parabola."""
    def solve(dead_zone):
        reg, target = flow_regressors(current, stroke_rate, pressure, pressure_rate,
                                      replace(params, dead_zone=dead_zone), step)
        theta, *_ = np.linalg.lstsq(reg, target, rcond=None)
        return theta, float(np.sum((target - reg @ theta) ** 2))

    costs = [solve(dz)[1] for dz in DEAD_ZONE_GRID]
    best = int(np.argmin(costs))
    low = DEAD_ZONE_GRID[max(best - 1, 0)]
    high = DEAD_ZONE_GRID[min(best + 1, len(costs) - 1)]
    # the cost is sharp at the true band (the flow gain follows it): Brent between the
    # grid neighbours of the best point, to 1e-6 of rated current
    found = minimize_scalar(lambda dz: solve(dz)[1], bounds=(low, high), method="bounded",
                            options={"xatol": 1e-6})
    dead_zone = float(found.x) if found.fun <= costs[best] else float(DEAD_ZONE_GRID[best])
    theta, _ = solve(dead_zone)
    flow_coefficient, leakage, compliance = (float(t) for t in theta)
    return {"rated_flow": flow_coefficient * math.sqrt(params.rated_pressure_drop),
            "leakage_coefficient": leakage,
            "bulk_modulus": params.total_volume / (4.0 * compliance) if compliance > 0
            else math.nan,
            "dead_zone": dead_zone}


def _friction_columns(velocity, params: PlantParameters):
    """(v, tanh(v/v_f), exp(-v^2/v_s^2) tanh(v/v_f)) of the friction law, each like v."""
    smooth = np.tanh(velocity / params.friction_velocity)
    decay = np.exp(np.maximum(-(velocity / params.stribeck_velocity) ** 2, -50.0))
    return velocity, smooth, decay * smooth


def _mass_terms(params: PlantParameters):
    """(M_0, M_u, Q_g0, G_u): the mass matrix and static gravity force without the payload's
    mass, and their parts per kg of payload."""
    bare = replace(params, payload_mass=0.0)
    unit = replace(params, payload_mass=1.0, payload_inertia=0.0)
    none = replace(params, payload_mass=0.0, payload_inertia=0.0)
    return (mass_matrix(bare), mass_matrix(unit) - mass_matrix(none),
            static_gravity_force(bare), static_gravity_force(unit) - static_gravity_force(none))


def motion_fit(pose_acc, velocity, pressure, force, params: PlantParameters) -> dict:
    """payload_mass, viscous_damping, coulomb_friction, stribeck_friction from the equations
    of motion; pose_acc (n, 6), velocity, pressure (n, 8) (None: absent), force (n, 8) the
    load cells' f_act (None: absent). Needs pressure or force."""
    jac = decomposition_matrix(params.rotation_scale)
    m0, mu, qg0, gu = _mass_terms(params)
    cut = slice(EDGE, -EDGE)
    acc, vel = pose_acc[cut], velocity[cut]
    friction = _friction_columns(vel, params)
    if force is not None:
        estimates = {"payload_mass": load_cell_mass(pose_acc, force, params)[0]}
        if pressure is not None:
            reg = np.stack([c.ravel() for c in friction], axis=1)
            target = (params.area * pressure[cut] - force[cut]).ravel()
            estimates.update(_friction_dict(np.linalg.lstsq(reg, target, rcond=None)[0]))
        return estimates
    driving = (params.area * pressure[cut]) @ jac
    target = (driving - acc @ m0.T + qg0).ravel()
    reg = np.stack([(acc @ mu.T - gu).ravel()] + [(c @ jac).ravel() for c in friction], axis=1)
    theta = np.linalg.lstsq(reg, target, rcond=None)[0]
    return {"payload_mass": float(theta[0]), **_friction_dict(theta[1:])}


def load_cell_mass(pose_acc, force, params: PlantParameters) -> tuple[float, float, float]:
    """(payload mass, low, high) kg, the 95 % interval from the cluster-robust covariance
    with blocks of CLUSTER_SAMPLES samples as clusters: J0^T f_act = M q'' - Q_g with the
    load cells' forces (friction excluded), pose_acc (n, 6), force (n, 8)."""
    jac = decomposition_matrix(params.rotation_scale)
    m0, mu, qg0, gu = _mass_terms(params)
    cut = slice(EDGE, -EDGE)
    acc = pose_acc[cut]
    blocks = acc.shape[0] // CLUSTER_SAMPLES
    keep = slice(0, blocks * CLUSTER_SAMPLES)
    target = (force[cut] @ jac - acc @ m0.T + qg0)[keep].ravel()
    reg = (acc @ mu.T - gu)[keep].ravel()[:, None]
    mass = float(np.linalg.lstsq(reg, target, rcond=None)[0][0])
    residuals = (reg[:, 0] * mass - target).reshape(max(blocks, 1), -1)
    spread = uncertainty(["payload_mass"], reg, residuals)
    low, high = spread.interval95("payload_mass", mass)
    return mass, low, high


def _friction_dict(theta) -> dict[str, float]:
    return dict(zip(("viscous_damping", "coulomb_friction", "stribeck_friction"),
                    (float(t) for t in theta), strict=True))
