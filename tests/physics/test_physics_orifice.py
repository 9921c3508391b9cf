"""Orifice flow: rated point, sign behaviour, laminar band, inverse."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.orifice import (
    OrificeError,
    load_pressure_rate,
    orifice_area_coefficient,
    orifice_flow,
    signed_sqrt_laminar,
    spool_for_flow,
)
from ehst.physics.parameters import PlantParameters

P = PlantParameters()
Q_RATED = 400.0 / 60000.0  # 400 L/min in m^3/s (Table 1)
AREA_COEFF = orifice_area_coefficient(P.rated_flow, P.rated_pressure_drop, P.oil_density)
PL = P.laminar_pressure


def flow(spool, p_load):
    return orifice_flow(spool, p_load, AREA_COEFF, P.oil_density, P.supply_pressure, PL)


def test_rated_point_is_400_litres_per_minute():
    # xv = 1 and Ps - P_L = dp_r (7 MPa): the valve's rating
    assert_allclose(flow(1.0, P.supply_pressure - P.rated_pressure_drop), Q_RATED, rtol=1e-12)


def test_orifice_equation_with_density():
    # Cd w x_max sqrt(2 dp_r / rho) = Q_r, by the definition of the area coefficient
    assert_allclose(AREA_COEFF * math.sqrt(2 * P.rated_pressure_drop / P.oil_density), Q_RATED,
                    rtol=1e-12)


@pytest.mark.parametrize(
    ("spool", "p_load"),
    [(0.3, 5e6), (1.0, -12e6), (0.01, 0.0), (0.7, 24e6), (0.5, 30e6)],
    ids=["mid", "negative-load", "null", "near-stall", "reverse"],
)
def test_flow_is_odd_in_spool_and_load(spool, p_load):
    assert_allclose(flow(-spool, -p_load), -flow(spool, p_load), rtol=1e-14)


@pytest.mark.parametrize(
    ("spool", "p_load"),
    [(0.4, 3.87e6), (-0.4, 3.87e6), (1.0, -10e6), (0.2, 32e6), (-0.2, -32e6)],
    ids=["extend", "retract", "aiding-load", "reverse-flow", "reverse-flow-neg"],
)
def test_turbulent_law_outside_the_band(spool, p_load):
    # Q = Q_r xv sqrt(|dp|/dp_r) sign(dp), dp = Ps - sgn(xv) P_L: written independently
    dp = P.supply_pressure - math.copysign(1.0, spool) * p_load
    expected = Q_RATED * spool * math.copysign(math.sqrt(abs(dp) / P.rated_pressure_drop), dp)
    assert_allclose(flow(spool, p_load), expected, rtol=1e-12)


def test_reverse_flow_when_load_pressure_exceeds_supply():
    assert flow(0.5, P.supply_pressure + 3e6) < 0.0
    assert flow(-0.5, -(P.supply_pressure + 3e6)) > 0.0


def test_laminar_band_is_continuous_and_c1():
    eps = PL * 1e-7
    for edge in (PL, -PL):
        below, above = signed_sqrt_laminar(np.array([edge - eps, edge + eps]), PL)
        # continuity: the jump over 2 eps is bounded by the slope 1/(2 sqrt(p_l)) times 2 eps
        assert abs(above - below) <= 2 * eps / (2 * math.sqrt(PL)) * 1.001
        # slopes on both sides from one-sided differences equal d sqrt(p)/dp = 1/(2 sqrt p_l)
        h = PL * 1e-6
        inner = (signed_sqrt_laminar(edge, PL) - signed_sqrt_laminar(edge - h, PL)) / h
        outer = (signed_sqrt_laminar(edge + h, PL) - signed_sqrt_laminar(edge, PL)) / h
        # first-order one-sided differences: error ~ h |g''| / 2 ~ 1e-6 relative
        assert_allclose([inner, outer], 1 / (2 * math.sqrt(PL)), rtol=1e-5)


def test_laminar_band_slope_is_bounded():
    dp = np.linspace(-3 * PL, 3 * PL, 60001)
    slope = np.gradient(signed_sqrt_laminar(dp, PL), dp)
    # the cubic's slope at 0 is 1.25/sqrt(p_l) and it is the maximum (grid error ~1e-8)
    assert_allclose(slope.max(), 1.25 / math.sqrt(PL), rtol=1e-6)
    assert np.all(slope > 0.0)  # monotone: more pressure drop, more flow


def test_turbulent_outside_the_band_exactly():
    dp = np.array([PL, 2 * PL, 10 * PL, -PL, -4 * PL])
    assert_allclose(signed_sqrt_laminar(dp, PL), np.sign(dp) * np.sqrt(np.abs(dp)), rtol=1e-15)


def test_spool_for_flow_inverts_orifice_flow():
    p_load = np.array([3.87e6, -2e6, 0.0, 20e6])
    q = np.array([7.7e-6, -1e-3, 0.0, 2e-3])
    spool = spool_for_flow(q, p_load, AREA_COEFF, P.oil_density, P.supply_pressure, PL)
    assert_allclose(flow(spool, p_load), q, rtol=1e-12, atol=1e-20)


def test_spool_for_flow_rejects_impossible_flow():
    with pytest.raises(OrificeError, match="beyond the stops"):
        spool_for_flow(np.array([1.0]), np.array([0.0]), AREA_COEFF, P.oil_density,
                       P.supply_pressure, PL)


def test_load_pressure_rate_formula():
    c_h = 4 * P.bulk_modulus / P.total_volume
    # by hand: c_h (Q - A v - C P) with Q = 1e-4, v = 0.01, P = 4e6
    expected = c_h * (1e-4 - P.area * 0.01 - P.leakage_coefficient * 4e6)
    assert_allclose(load_pressure_rate(1e-4, 0.01, 4e6, P.area, P.leakage_coefficient, c_h),
                    expected, rtol=1e-14)
