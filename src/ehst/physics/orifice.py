"""Valve orifice flow and the load-pressure (oil compressibility) equation.

The critical-centre 4-way valve feeding a symmetric cylinder delivers the load flow

    Q = Cd w x_max * xv * sqrt(2/rho) * g(Ps - sgn(xv) P_L),

with g(dp) = sign(dp) sqrt(|dp|) (turbulent orifice, reverse flow when P_L exceeds Ps) and
Cd w x_max = Q_r sqrt(rho / (2 dp_r)), so that Q = Q_r at xv = 1 and Ps - P_L = dp_r.
Below ``laminar_pressure`` p_l the square root is replaced by the odd cubic that matches it in
value and slope at |dp| = p_l, so g is C1 and dg/ddp <= 1.25/sqrt(p_l) everywhere.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import EhstError

#: max over dp of the slope of g times sqrt(p_l) (reached at dp = 0)
LAMINAR_SLOPE_FACTOR = 1.25


class OrificeError(ValueError, EhstError):
    """A flow that the valve cannot deliver at the given load pressure."""


def orifice_area_coefficient(rated_flow: float, rated_pressure_drop: float,
                             oil_density: float) -> float:
    """Cd * w * x_max (m^2) from the rated flow (m^3/s) at the rated drop (Pa) and density."""
    return rated_flow * math.sqrt(oil_density / (2.0 * rated_pressure_drop))


def signed_sqrt_laminar(dp, laminar_pressure: float):
    """g(dp) (Pa^0.5): sign(dp) sqrt(|dp|) for |dp| >= p_l, else the matching odd cubic.

    Inside the band g = dp/sqrt(p_l) * (1.25 - 0.25 (dp/p_l)^2): equal value and slope at
    |dp| = p_l, slope 1.25/sqrt(p_l) at dp = 0.
    """
    dp = np.asarray(dp, dtype=float)
    g = dp / np.sqrt(np.maximum(np.abs(dp), laminar_pressure))
    band = np.maximum(1.0 - dp * dp * (1.0 / (laminar_pressure * laminar_pressure)), 0.0)
    return g * (1.0 + 0.25 * band)


def orifice_flow(spool, p_load, area_coefficient: float, oil_density: float,
                 supply_pressure: float, laminar_pressure: float):
    """Load flow Q (m^3/s) for spool opening xv (-, |xv| <= 1) and load pressure P_L (Pa)."""
    dp = supply_pressure - np.sign(spool) * p_load
    return (area_coefficient * math.sqrt(2.0 / oil_density)) * spool * signed_sqrt_laminar(
        dp, laminar_pressure)


def spool_for_flow(flow, p_load, area_coefficient: float, oil_density: float,
                   supply_pressure: float, laminar_pressure: float):
    """The spool opening (-) that delivers ``flow`` (m^3/s) at load pressure P_L (Pa).

    The inverse of orifice_flow; raises OrificeError where it would need |xv| > 1 or the
    pressure drop across the metering edge is not positive.
    """
    flow = np.asarray(flow, dtype=float)
    dp = supply_pressure - np.sign(flow) * np.asarray(p_load, dtype=float)
    g = signed_sqrt_laminar(dp, laminar_pressure)
    gain = area_coefficient * math.sqrt(2.0 / oil_density) * g
    if np.any((flow != 0.0) & (gain <= 0.0)):
        raise OrificeError("the load pressure reaches the supply pressure: no flow possible")
    spool = np.divide(flow, gain, out=np.zeros_like(flow), where=flow != 0.0)
    if np.any(np.abs(spool) > 1.0):
        raise OrificeError(f"the flow needs a spool opening beyond the stops: {spool!r}")
    return spool


def load_pressure_rate(flow, velocity, p_load, area: float, leakage: float,
                       pressure_gain: float):
    """dP_L/dt (Pa/s) = (4 beta / V_t) (Q - A v - C_tl P_L); pressure_gain = 4 beta / V_t."""
    return pressure_gain * (flow - area * velocity - leakage * p_load)
