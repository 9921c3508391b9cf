"""The plant model: equilibrium, modes, coupling, outputs, parameter checks."""

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.geometry import forward_kinematics, stroke_jacobian
from ehst.physics.kinematics import synthesis_matrix
from ehst.physics.parameters import ParameterError, PlantParameters
from ehst.physics.plant import (
    DEFAULT_SUBSTEPS,
    POSE,
    POSE_RATE,
    PRESSURE,
    SPOOL,
    SPOOL_RATE,
    STATE_SIZE,
    IntegrationError,
    PlantModel,
)
from ehst.physics.rigid_body import gravity_force_at, mass_matrix
from ehst.physics.valve import valve_command

P = PlantParameters()
H = 5e-4  # the 2 kHz communication step
SCALE = np.array([1, 1, 1, P.rotation_scale, P.rotation_scale, P.rotation_scale])


@pytest.fixture(scope="module")
def model():
    return PlantModel(P)


def test_state_layout():
    slices = [SPOOL, SPOOL_RATE, PRESSURE, POSE, POSE_RATE]
    covered = np.concatenate([np.arange(STATE_SIZE)[s] for s in slices])
    assert STATE_SIZE == 36 and covered.tolist() == list(range(36))
    assert PlantModel.STATE_SIZE == 36 and PlantModel.POSE == POSE


def test_static_pressures_hold_the_weight(model):
    x = model.initial_state()
    weight_share = P.total_mass * P.gravity / 4  # centred payload: m g / 4 per vertical
    assert_allclose(x[PRESSURE][4:], weight_share / P.area, rtol=1e-12)
    assert_allclose(x[PRESSURE][:4], 0.0, atol=1e-6)
    assert_allclose(x[POSE], 0.0, atol=0.0)
    assert_allclose(x[POSE_RATE], 0.0, atol=0.0)
    # the spool supplies the leakage: Q_r xv sqrt((Ps - P)/dp_r) = C P, by hand
    p_v = weight_share / P.area
    xv = P.leakage_coefficient * p_v / (P.rated_flow * math.sqrt(
        (P.supply_pressure - p_v) / P.rated_pressure_drop))
    assert_allclose(x[SPOOL][4:], xv, rtol=1e-12)


def test_holding_current_keeps_the_table_still(model):
    x0 = model.initial_state()
    current = model.holding_current()
    # inside the dead band plus the leakage command: i = d + xv i_r, by hand
    assert_allclose(current[4:], P.dead_zone * P.rated_current + x0[SPOOL][4:] * P.rated_current,
                    rtol=1e-12)
    rates = model.derivatives(x0, current)
    # rounding of the force balance (3e4 N) and of the flow balance (1e-5 m^3/s)
    assert_allclose(rates[POSE_RATE], 0.0, atol=1e-10)
    assert_allclose(rates[PRESSURE], 0.0, atol=1e-6)  # Pa/s
    assert_allclose(rates[:16], 0.0, atol=1e-12)
    x = x0
    for _ in range(400):  # 0.2 s
        x = model.step(x, current, H)
    assert_allclose(x[POSE] * SCALE, 0.0, atol=1e-12)  # m


def test_offset_payload_equilibrium():
    params = P.with_values(payload_cg_x=0.1, payload_cg_y=-0.05)
    model = PlantModel(params)
    x0 = model.initial_state()
    force = P.area * x0[PRESSURE]
    # moment balance by hand about the reference point for the vertical actuators at
    # (+-r, +-r): sum f = m g; sum y f = m_p g c_y; sum x f = m_p g c_x
    r = P.rotation_scale
    xs = np.array([r, r, -r, -r])
    ys = np.array([r, -r, -r, r])
    fz = force[4:]
    w_p = params.payload_mass * params.gravity
    assert_allclose(fz.sum(), params.total_mass * params.gravity, rtol=1e-12)
    assert_allclose((ys * fz).sum(), w_p * -0.05, rtol=1e-12)
    assert_allclose((xs * fz).sum(), w_p * 0.1, rtol=1e-12)
    assert fz[0] > fz[2]  # z1 (+r, +r) carries more than z3 (-r, -r) for c_x > 0
    rates = model.derivatives(x0, model.holding_current())
    assert_allclose(rates, 0.0, atol=1e-6)


def test_hydraulic_natural_frequency_from_a_pulse(model):
    """A 2 ms current pulse on the four vertical valves, then the Z ringing."""
    x = model.initial_state()
    hold = model.holding_current()
    pulse = hold.copy()
    pulse[4:] += 6e-4  # 6 % of rated current for 2 ms: far from saturation
    rate = []
    for k in range(400):  # 200 ms: the ringing stays above 3 % of its first peak
        x = model.step(x, pulse if k < 4 else hold, H)
        rate.append(x[POSE_RATE][2])
    v = np.array(rate[20:])  # from 10 ms on: the valve has closed again
    t = (np.arange(v.size) + 21) * H
    cross = np.where(np.sign(v[:-1]) != np.sign(v[1:]))[0]
    times = t[cross] - v[cross] * H / (v[cross + 1] - v[cross])  # linear interpolation
    period = 2 * np.mean(np.diff(times[:8]))  # 3.5 periods
    m_eff = P.total_mass / 4
    expected = math.sqrt(4 * P.bulk_modulus * P.area**2 / (P.total_volume * m_eff)) / (2 * math.pi)
    # rtol 1 %: damping (zeta ~ 0.06 from the decay of successive peaks, < 0.1) lowers the
    # ringing frequency by sqrt(1 - zeta^2), < 0.5 %; the zeros of a decaying sine are not
    # moved by its envelope, and linear interpolation over one 0.5 ms step (0.09 rad of phase)
    # errs by ~1e-4. A 5 % error in the bulk modulus moves the frequency by 2.5 %.
    assert_allclose(1 / period, expected, rtol=0.01)
    # one zero crossing per half period, no more, no fewer: 2 f * (window) of them, 11 here,
    # 3 more than the 8 used above
    span = t[-1] - t[0]
    assert abs(len(times) - 2 * expected * span) < 1, (len(times), 2 * expected * span)


def test_equal_current_on_x1_x2_moves_along_x_only():
    # payload CoG in the actuator plane: the layout alone must not couple X into other DOFs
    # (with the raised payload the pitch coupling is physical: see the next test)
    model = PlantModel(P.with_values(payload_cg_z=0.0))
    x = model.initial_state()
    current = model.holding_current()
    current[0:2] += 2e-4
    for _ in range(100):  # 50 ms
        x = model.step(x, current, H)
    pose = x[POSE] * SCALE  # rotations as stroke at r (m)
    assert pose[0] > 1e-3  # moved +X by more than 1 mm
    # what remains is the exact geometry's X^2/(2 L0) swing of the locked y and z actuators
    assert np.all(np.abs(pose[1:]) < pose[0] / 100)
    assert_allclose(pose[[1, 2]], -pose[0] ** 2 / (2 * P.actuator_length), rtol=0.05)


def test_raised_payload_pitches_back_when_pushed_along_x(model):
    x = model.initial_state()
    current = model.holding_current()
    current[0:2] += 2e-4
    for _ in range(6):  # 3 ms: the table accelerates along +X
        x = model.step(x, current, H)
    assert x[POSE][0] > 0.0
    assert x[POSE][4] < 0.0  # Ry: the payload above the actuator plane lags behind


def test_outputs_are_consistent_with_the_state(model):
    x = model.initial_state()
    current = model.holding_current()
    current[[0, 3, 4, 6]] += np.array([2e-4, -1.5e-4, 3e-4, -1e-4])
    states = [x]
    for _ in range(60):
        x = model.step(x, current, H)
        states.append(x)
    out = [model.outputs(s) for s in states]
    x_act = np.array([o.x_act for o in out])
    v_act = np.array([o.v_act for o in out])
    a_act = np.array([o.a_act for o in out])
    # derivatives by central differences over 2 h: error ~ h^2/6 * third derivative
    fd_v = (x_act[2:] - x_act[:-2]) / (2 * H)
    fd_a = (v_act[2:] - v_act[:-2]) / (2 * H)
    assert_allclose(v_act[1:-1], fd_v, atol=2e-3 * np.abs(v_act).max())
    assert_allclose(a_act[1:-1], fd_a, atol=2e-2 * np.abs(a_act).max())
    # the pose output is the state; the strokes are its exact inverse kinematics (checked
    # by the independent Gauss-Newton forward kinematics) and synthesise to it to 2nd order
    last = out[-1]
    assert_allclose(last.pose_true, x[POSE], atol=0.0)
    assert_allclose(forward_kinematics(last.x_act, model.geometry), x[POSE], atol=1e-12)
    assert np.abs(x[POSE] * SCALE).max() > 1e-3  # mm-size pose: the check is not vacuous
    assert_allclose(synthesis_matrix(P.rotation_scale) @ last.x_act, x[POSE], atol=1e-4)
    assert_allclose(last.p_load, x[PRESSURE], atol=0.0)


def test_force_output_is_hydraulic_minus_friction(model):
    x = model.initial_state()
    x[POSE_RATE] = [0.05, 0, 0, 0, 0, 0]  # X at 50 mm/s: x1, x2 move, others do not
    f = model.outputs(x).f_act
    v = 0.05
    fric = P.viscous_damping * v + (P.coulomb_friction + P.stribeck_friction * math.exp(
        -(v / P.stribeck_velocity) ** 2)) * math.tanh(v / P.friction_velocity)
    assert_allclose(f[:2], -fric, rtol=1e-9)
    assert_allclose(f[4:], P.area * x[PRESSURE][4:], rtol=1e-12)


def test_valve_input_matches_valve_command(model):
    x = np.zeros(STATE_SIZE)
    current = np.array([0.0, 3e-5, 1e-3, -2e-3, 0.02, -0.02, 6e-3, -6e-5])
    u = valve_command(current, P.rated_current, P.dead_zone * P.rated_current, P.current_limit)
    # spool at rest at zero: xv'' = w^2 u
    assert_allclose(model.derivatives(x, current)[SPOOL_RATE], P.valve_omega**2 * u, rtol=1e-12)


def test_no_direct_feedthrough(model):
    # a_act is the rate of v_act along the motion, whatever current drives the valves: the
    # current moves the spools (a state), never the outputs at the same instant
    x = model.initial_state()
    x[PRESSURE] += [1e5, -2e5, 3e5, 0.0, 1e6, -1e6, 2e5, 0.0]
    x[POSE_RATE] = [1e-2, -2e-2, 1e-2, 1e-2, 0.0, -1e-2]
    out = model.outputs(x)
    assert "current" not in PlantModel.outputs.__code__.co_varnames  # state only
    hold = model.holding_current()
    assert np.all(out.a_act != 0)
    for current in (hold, hold + 2e-4, -hold):
        rates = model.derivatives(x, current)
        eps = 1e-6  # s
        ahead, behind = model.outputs(x + eps * rates), model.outputs(x - eps * rates)
        # rtol 1e-8: the central difference (error ~ eps^2) and rounding (~1e-16 / eps) give
        # 2e-11 here (measured)
        assert_allclose((ahead.v_act - behind.v_act) / (2 * eps), out.a_act, rtol=1e-8)


def test_small_angle_geometry_agrees_at_small_poses():
    # without gravity no actuator is preloaded, so the difference is second-order geometry
    params = P.with_values(gravity=0.0)
    exact = PlantModel(params)
    small = PlantModel(params, exact_geometry=False)
    x = exact.initial_state()
    x[POSE] = [1e-5, -1e-5, 2e-5, 1e-5, -2e-5, 1e-5]
    x[POSE_RATE] = [1e-3, 0, -1e-3, 0, 1e-3, 0]
    x[PRESSURE] = [1e5, -2e5, 3e5, 0.0, 1e6, -1e6, 2e5, 0.0]
    i = exact.holding_current()
    a, b = small.derivatives(x, i), exact.derivatives(x, i)
    # 2e-5 m over 1 m: relative differences ~1e-5 of each group's scale
    for group in (SPOOL_RATE, PRESSURE, POSE_RATE):
        assert_allclose(a[group], b[group], atol=1e-4 * np.abs(b[group]).max())
    assert_allclose(a[POSE], b[POSE], atol=0.0)


def test_exact_rates_equal_the_reference_assembly(model):
    """q'' = M^-1 (J(q)^T f + Q_g(q)) with J and Q_g from the reference implementations."""
    x = model.initial_state()
    x[POSE] = [0.012, -0.008, 0.015, 0.01, -0.015, 0.012]
    x[POSE_RATE] = [0.1, -0.2, 0.05, 0.3, -0.1, 0.2]
    x[PRESSURE] += np.linspace(-2e6, 2e6, 8)
    force = model.outputs(x).f_act
    gen = (stroke_jacobian(x[POSE], model.geometry).T @ force
           + gravity_force_at(x[POSE], P))
    expected = np.linalg.solve(mass_matrix(P), gen)
    got = model.derivatives(x, model.holding_current())[POSE_RATE]
    assert_allclose(got, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())


def test_raised_payload_is_an_inverted_pendulum():
    # pure pitch theta: (R c)_z = c_z cos(theta), so Q_Ry = -dV/dtheta = m_p g c_z sin(theta)
    theta = 0.02
    q = gravity_force_at(np.array([0, 0, 0, 0, theta, 0.0]), P)
    assert_allclose(q[4], P.payload_mass * P.gravity * P.payload_cg_z * math.sin(theta),
                    rtol=1e-12)
    assert_allclose(q[2], -P.total_mass * P.gravity, rtol=1e-15)


def test_end_stop_hit_and_stall_stay_bounded(model):
    x = model.initial_state()
    current = model.holding_current()
    current[4:] = P.current_limit  # full current up: the table runs into the upper stops
    hit_at = None
    for k in range(1000):
        x = model.step(x, current, H)
        if hit_at is None and model.end_stop_hit(x).any():
            hit_at = k
    assert hit_at is not None
    assert model.end_stop_hit(x)[4:].all()
    assert np.all(np.isfinite(x))
    # stalled against the stops: the load pressure tends to the supply from below
    assert np.all(x[PRESSURE][4:] < P.supply_pressure)
    assert np.all(x[PRESSURE][4:] > P.supply_pressure - P.laminar_pressure)
    # pressed against the stops and (nearly) at rest: what remains is a creep below
    # 0.1 mm/s, driven by the leakage of the hydraulically locked x/y actuators
    assert_allclose(model.outputs(x).v_act[4:], 0.0, atol=1e-4)


def test_quiet_states_need_one_substep(model):
    assert model.stable_substeps(model.initial_state(), model.holding_current(), H) == 1


def test_full_opening_needs_the_worst_case_substeps(model):
    x = model.initial_state()
    x[SPOOL] = 1.0
    current = np.full(8, P.current_limit)
    # the orifice pressure pole bound, written independently: c_h k_q 1.25 / sqrt(p_l)
    # (plus the leakage pole c_h C_tl), with k_q = Q_r / sqrt(dp_r)
    c_h = 4 * P.bulk_modulus / P.total_volume
    pole = c_h * (P.rated_flow / math.sqrt(P.rated_pressure_drop) * 1.25
                  / math.sqrt(P.laminar_pressure) + P.leakage_coefficient)
    expected = math.ceil(H * pole / 2.5)
    assert expected == 5  # 1 MPa laminar band: 23,200 1/s
    assert model.stable_substeps(x, current, H) == expected
    assert model.min_substeps(H) == expected
    model.step(x, current, H, 1)  # asked for one, the bound adds four
    assert model.last_substeps == expected


def test_default_substeps_when_quiet(model):
    model.step(model.initial_state(), model.holding_current(), H)
    assert model.last_substeps == DEFAULT_SUBSTEPS == 2
    model.step(model.initial_state(), model.holding_current(), H, 3)
    assert model.last_substeps == 3


def test_step_rejects_bad_requests(model):
    with pytest.raises(IntegrationError, match="positive and finite"):
        model.step(model.initial_state(), model.holding_current(), 0.0)
    with pytest.raises(IntegrationError, match="substeps must be positive"):
        model.step(model.initial_state(), model.holding_current(), H, -1)


@pytest.mark.parametrize(
    ("name", "value"),
    [("area", -1.0), ("bulk_modulus", 0.0), ("dead_zone", 0.7), ("payload_cg_z", 20.0),
     ("laminar_pressure", float("nan")), ("total_volume", float("inf"))],
    ids=["area", "bulk", "dead-zone", "cg", "nan", "inf"],
)
def test_out_of_range_parameters_raise(name, value):
    with pytest.raises(ParameterError, match=f"'{name}'"):
        PlantModel(replace(P, **{name: value}))


def test_inconsistent_parameters_raise():
    with pytest.raises(ParameterError, match="'laminar_pressure'"):
        PlantModel(replace(P, laminar_pressure=30e6))
    with pytest.raises(ParameterError, match="'payload_mass'"):
        PlantModel(replace(P, payload_mass=1e5))  # 1e6 N on 4 x 0.0019 m^2: 130 MPa
