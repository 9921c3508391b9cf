"""Precomputed constant arrays of the plant's right-hand side (private to plant.py)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .parameters import PlantParameters

STATE_SIZE = 36
SPOOL = slice(0, 8)
SPOOL_RATE = slice(8, 16)
PRESSURE = slice(16, 24)
POSE = slice(24, 30)
POSE_RATE = slice(30, 36)


class Constants(NamedTuple):
    """Per-actuator constants as (8,) arrays (array-array ufuncs are faster than scalars)."""

    minus_one: np.ndarray
    one: np.ndarray
    supply: np.ndarray
    laminar2: np.ndarray
    gain_full: np.ndarray
    gain_slope: np.ndarray
    gain_cap: np.ndarray
    ch_area: np.ndarray
    coulomb: np.ndarray
    stribeck: np.ndarray
    inv_vs2: np.ndarray
    exp_floor: np.ndarray
    inv_vf: np.ndarray
    viscous: np.ndarray
    area: np.ndarray
    dead_band: np.ndarray
    command_cap: np.ndarray
    omega2_per_amp: np.ndarray


def constants(p: PlantParameters, pressure_gain: float, flow_coeff: float) -> Constants:
    """The (8,) constant arrays; flow_coeff = Cd w x_max sqrt(2/rho) (m^3/s/Pa^0.5)."""
    ch_kq = pressure_gain * flow_coeff
    dead_band = p.dead_zone * p.rated_current
    values = dict(
        minus_one=-1.0, one=1.0, supply=p.supply_pressure, laminar2=p.laminar_pressure**2,
        # c_h k_q (1.25 - 0.25 min(dp^2/p_l^2, 1)): the laminar band's cubic factor
        gain_full=1.25 * ch_kq, gain_slope=0.25 * ch_kq / p.laminar_pressure**2,
        gain_cap=0.25 * ch_kq, ch_area=pressure_gain * p.area,
        coulomb=p.coulomb_friction, stribeck=p.stribeck_friction,
        inv_vs2=-1.0 / p.stribeck_velocity**2, exp_floor=-50.0,
        inv_vf=1.0 / p.friction_velocity,
        viscous=p.viscous_damping, area=p.area, dead_band=dead_band,
        # |i| <= current_limit, then the dead band, then |u| <= 1 (in A before scaling)
        command_cap=max(min(p.current_limit - dead_band, p.rated_current), 0.0),
        omega2_per_amp=p.valve_omega**2 / p.rated_current,
    )
    return Constants(**{k: np.full(8, float(v)) for k, v in values.items()})


def linear_part(p: PlantParameters, pressure_gain: float) -> np.ndarray:
    """36x36 matrix of the state-linear terms: dxv/dt = xv', the valve, leakage, dq/dt = q'."""
    omega = p.valve_omega
    mat = np.zeros((STATE_SIZE, STATE_SIZE))
    eye8 = np.eye(8)
    mat[SPOOL, SPOOL_RATE] = eye8
    mat[SPOOL_RATE, SPOOL] = -omega**2 * eye8
    mat[SPOOL_RATE, SPOOL_RATE] = -2.0 * p.valve_damping * omega * eye8
    mat[PRESSURE, PRESSURE] = -pressure_gain * p.leakage_coefficient * eye8
    mat[POSE, POSE_RATE] = np.eye(6)
    return mat
