"""Actuator faults of the plant against closed forms: saturation, stuck and weak valves,
leaking cylinder, supply-pressure sag."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from ehst.physics.faults import ActuatorFaults, FaultSettings, sagged_supply_pressure
from ehst.physics.parameters import ParameterError, PlantParameters
from ehst.physics.plant import POSE_RATE, PRESSURE, SPOOL, SPOOL_RATE, PlantModel

P = PlantParameters()
C_H = 4.0 * P.bulk_modulus / P.total_volume  # Pa/m^3
OMEGA = P.valve_omega
NONE = ActuatorFaults()


def _flow(spool, p_load, supply=P.supply_pressure):
    """Q = Q_r xv sqrt((Ps - sgn(xv) P_L)/dp_r) (m^3/s), the turbulent orifice by hand."""
    return P.rated_flow * spool * math.sqrt((supply - math.copysign(1.0, spool) * p_load)
                                            / P.rated_pressure_drop)


def _still_state(model, spool=0.0, p_load=None):
    """The equilibrium with the given spool openings and load pressures, all rates zero."""
    x = model.initial_state()
    x[SPOOL] = spool
    if p_load is not None:
        x[PRESSURE] = p_load
    return x


def _faults(**per_actuator):
    """ActuatorFaults with single actuators changed: stuck={1: True}, flow_factor={3: 0.5}."""
    values = {"stuck": [False] * 8, "flow_factor": [1.0] * 8, "extra_leakage": [0.0] * 8}
    for name, changes in per_actuator.items():
        for actuator, value in changes.items():
            values[name][actuator - 1] = value
    return ActuatorFaults(**{k: tuple(v) for k, v in values.items()})


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["positive", "negative"])
def test_a_saturated_command_is_clipped_at_the_current_limit(sign):
    model = PlantModel(P)
    x = _still_state(model, spool=0.2)
    at_limit = model.derivatives(x, np.full(8, sign * P.current_limit))
    # ten times the limit commands exactly what the limit does (the servo amplifier clips)
    assert_array_equal(model.derivatives(x, np.full(8, 10 * sign * P.current_limit)), at_limit)
    # xv'' = w^2 (u_sat - xv) with u_sat = (i_lim - d)/i_r = 0.995 (xv' = 0 here)
    u_sat = sign * (P.current_limit - P.dead_zone * P.rated_current) / P.rated_current
    assert_allclose(at_limit[SPOOL_RATE], OMEGA**2 * (u_sat - 0.2), rtol=1e-12)


def test_a_stuck_spool_stays_put_and_passes_the_orifice_flow_of_its_opening():
    model = PlantModel(P)
    p_load = 5e6  # Pa, outside the laminar band: Ps - P_L = 20 MPa
    x = _still_state(model, spool=0.0, p_load=p_load)
    x[SPOOL.start] = 0.3
    x[SPOOL_RATE.start] = 40.0  # 1/s, moving when it sticks
    model.apply_faults(_faults(stuck={1: True}))
    x = model.arrest_spools(x)
    assert x[SPOOL_RATE.start] == 0.0 and x[SPOOL.start] == 0.3
    for current in (0.0, P.current_limit, -P.current_limit):
        dx = model.derivatives(x, np.full(8, current))
        assert dx[SPOOL.start] == 0.0 and dx[SPOOL_RATE.start] == 0.0
        # at zero velocity: dP/dt = c_h (Q(0.3, P_L) - C_tl P_L), the current plays no part
        expected = C_H * (_flow(0.3, p_load) - P.leakage_coefficient * p_load)
        assert_allclose(dx[PRESSURE.start], expected, rtol=1e-12)
        assert dx[SPOOL_RATE.start + 1] != 0.0 or current == 0.0  # x2's valve still works
    # 20 ms at full current: the spool has not moved by a single bit
    y = x
    for _ in range(40):
        y = model.step(y, np.full(8, P.current_limit), 5e-4)
    assert y[SPOOL.start] == 0.3 and y[SPOOL_RATE.start] == 0.0
    assert y[SPOOL.start + 1] > 0.9  # the healthy valve x2 opened


def test_clearing_the_faults_restores_the_nominal_plant_bit_for_bit():
    nominal, model = PlantModel(P), PlantModel(P)
    model.apply_faults(_faults(stuck={2: True}, flow_factor={3: 0.4},
                               extra_leakage={5: 1e-10}))
    model.apply_faults(NONE)
    x = _still_state(nominal, spool=0.1, p_load=2e6)
    current = np.linspace(-0.01, 0.01, 8)
    assert_array_equal(model.derivatives(x, current), nominal.derivatives(x, current))
    assert model.stiffest_rate() == nominal.stiffest_rate()


@pytest.mark.parametrize("p_load", [0.0, 4e6, 24.5e6], ids=["no-load", "loaded",
                                                             "in-laminar-band"])
def test_a_weak_valve_scales_the_flow_by_its_factor(p_load):
    nominal, model = PlantModel(P), PlantModel(P)
    model.apply_faults(_faults(flow_factor={3: 0.35}))
    x = _still_state(nominal, spool=0.5, p_load=p_load)
    leak = C_H * P.leakage_coefficient * p_load
    flow_nominal = nominal.derivatives(x, np.zeros(8))[PRESSURE] + leak  # c_h Q at v = 0
    flow_weak = model.derivatives(x, np.zeros(8))[PRESSURE] + leak
    ratio = np.ones(8)
    ratio[2] = 0.35
    # the same float operations on scaled gains: equal to rounding (a few ulp of c_h Q)
    assert_allclose(flow_weak, ratio * flow_nominal, rtol=1e-14)
    if p_load == 4e6:
        assert_allclose(flow_nominal, C_H * _flow(0.5, p_load), rtol=1e-12)


def test_a_leaking_cylinder_decays_its_pressure_at_c_h_times_its_leakage():
    model = PlantModel(P)
    extra = 5e-11  # m^3/(s Pa): 25 times the nominal seal leakage
    before = model.stiffest_rate()
    model.apply_faults(_faults(extra_leakage={6: extra}))
    p_load = np.linspace(1e6, 8e6, 8)
    x = _still_state(model, spool=0.0, p_load=p_load)  # closed spools: no orifice flow
    dp = model.derivatives(x, np.zeros(8))[PRESSURE]
    leakage = np.full(8, P.leakage_coefficient)
    leakage[5] += extra
    # zero flow, zero velocity: dP/dt = -c_h C_tl P_L exactly (rate c_h C_tl = 387 1/s here)
    assert_allclose(dp, -C_H * leakage * p_load, rtol=1e-12)
    # the stability bound grows by exactly the extra leak pole c_h * extra
    assert_allclose(model.stiffest_rate() - before, C_H * extra, rtol=1e-9)


def test_a_huge_leak_raises_the_substeps_and_stays_stable():
    model = PlantModel(P)
    extra = 2e-8  # m^3/(s Pa): leak pole c_h C = 1.5e5 1/s, beyond every other pole
    model.apply_faults(_faults(extra_leakage={1: extra}))
    assert model.stiffest_rate() >= C_H * extra
    h = 5e-4
    assert model.min_substeps(h) >= math.ceil(h * C_H * extra / 2.5)
    x = _still_state(model, p_load=np.r_[5e6, np.zeros(7)])
    x[PRESSURE.start + 4:PRESSURE.stop] = model.initial_state()[PRESSURE][4:]
    for _ in range(20):
        x = model.step(x, model.holding_current(), h)
    # the x1 pressure has leaked away without a numerical blow-up
    assert np.isfinite(x).all() and abs(x[PRESSURE.start]) < 1e5
    assert np.abs(x[POSE_RATE]).max() < 1.0


def test_supply_sag_is_a_first_order_response():
    ps, f, t0, tau = 25e6, 0.3, 1.0, 0.2
    assert sagged_supply_pressure(0.5, ps, f, t0, tau) == ps
    assert sagged_supply_pressure(t0, ps, f, t0, tau) == ps
    assert_allclose(sagged_supply_pressure(t0 + tau, ps, f, t0, tau),
                    ps * (1 - f * (1 - math.exp(-1))), rtol=1e-15)
    assert_allclose(sagged_supply_pressure(t0 + 40 * tau, ps, f, t0, tau), ps * (1 - f),
                    rtol=1e-15)
    # initial slope -f Ps / tau (central difference; O(dt^2) error ~1e-8 relative)
    dt = 1e-6
    slope = (sagged_supply_pressure(t0 + 2 * dt, ps, f, t0, tau)
             - sagged_supply_pressure(t0, ps, f, t0, tau)) / (2 * dt)
    assert_allclose(slope, -f * ps / tau * math.exp(-dt / tau), rtol=1e-6)
    settings = FaultSettings(supply_sag=f, sag_time=t0, sag_time_constant=tau)
    assert settings.supply_pressure(t0 + tau, ps) == sagged_supply_pressure(t0 + tau, ps, f,
                                                                            t0, tau)


def test_a_sagged_supply_feeds_the_orifice_with_the_lower_pressure():
    model = PlantModel(P)
    p_load = 3e6
    model.set_supply_pressure(17.5e6)
    assert_array_equal(model.supply_pressure(), np.full(8, 17.5e6))
    x = _still_state(model, spool=0.4, p_load=p_load)
    dp = model.derivatives(x, np.zeros(8))[PRESSURE] + C_H * P.leakage_coefficient * p_load
    assert_allclose(dp, C_H * _flow(0.4, p_load, supply=17.5e6), rtol=1e-12)
    with pytest.raises(ParameterError, match="supply pressure"):
        model.set_supply_pressure(float("nan"))


def test_fault_settings_switch_the_faults_on_at_their_times():
    settings = FaultSettings(stuck_valve=5, stuck_time=0.5, weak_valve=2, weak_flow_factor=0.6,
                             leaking_actuator=8, leak_coefficient=1e-11)
    early, late = settings.faults_at(0.4999), settings.faults_at(0.5)
    assert not any(early.stuck) and late.stuck == (False,) * 4 + (True,) + (False,) * 3
    for faults in (early, late):
        assert faults.flow_factor[1] == 0.6 and sum(faults.flow_factor) == 7.6
        assert faults.extra_leakage[7] == 1e-11 and sum(faults.extra_leakage) == 1e-11
    assert FaultSettings().faults_at(10.0) == NONE


@pytest.mark.parametrize("name, value, expected", [
    ("stuck_valve", 9, r"\[0, 8\]"), ("weak_flow_factor", 0.0, r"\(0, 1\]"),
    ("weak_flow_factor", 1.5, r"\(0, 1\]"), ("leak_coefficient", -1e-12, r"\[0, inf\)"),
    ("supply_sag", 0.95, r"\[0, 0.9\]"), ("sag_time_constant", 0.0, r"\(0, inf\)"),
    ("stuck_valve", 2.5, "actuator number")],
    ids=["stuck-9", "weak-0", "weak-1.5", "negative-leak", "sag-0.95", "tau-0", "stuck-2.5"])
def test_out_of_range_fault_settings_are_refused_naming_them(name, value, expected):
    with pytest.raises(ParameterError, match=rf"'{name}'.*{expected}"):
        FaultSettings(**{name: value})


def test_actuator_faults_check_their_values():
    with pytest.raises(ParameterError, match=r"flow_factor\[2\]"):
        _faults(flow_factor={2: -0.1})
    with pytest.raises(ParameterError, match="8 values"):
        ActuatorFaults(stuck=(True,))
