"""Sliding-mode family: hand-computed laws, nominal-loop behaviour, state, validation."""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.linalg import expm

from ehst.control.nominal import nominal_model
from ehst.control.sliding_mode import (
    CONTROLLERS,
    Aismc,
    Asmc,
    Ismc,
    SlidingModeController,
    SlidingModeGains,
    Smc,
)
from ehst.control.validation import ControlParameterError
from ehst.physics.parameters import PlantParameters

H = 5e-4  # s, control step
PLAIN = dict(valve_compensation=False, dead_zone_compensation=False,
             friction_compensation=False)  # the bare law
DECOUPLED = PlantParameters(payload_cg_z=0.0)  # payload on the reference point: diagonal M
Z6 = np.zeros(6)


def _g0_xx(p: PlantParameters) -> float:
    """g0 of X by hand: 4 beta A K_q / V_t * (J^T J)_XX / m = ... * 2 / 3000 (m/s^3/A)."""
    k_q = 400e-3 / 60 / 0.01 * math.sqrt(25 / 7)
    return 4 * 700e6 * 0.0019 * k_q / 3.8e-4 * 2 / 3000


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_smc_current_by_hand_outside_the_boundary_layer(sign):
    g = SlidingModeGains(**PLAIN)
    ctl = Smc(DECOUPLED, g)
    pose_ref = np.array([sign * 1e-4, 0, 0, 0, 0, 0])  # 0.1 mm error on X, the rest at rest
    u = ctl.update(H, pose_ref, Z6, Z6, Z6, Z6, Z6, Z6)
    s = sign * g.c2 * 1e-4  # = +-9.72 m/s^2, |s| > eps: sat = +-1
    expected = (g.gamma * s + g.k0 * sign) / _g0_xx(DECOUPLED)
    assert_allclose(ctl.s, [s, 0, 0, 0, 0, 0], rtol=1e-12)
    assert_allclose(u[0], expected, rtol=1e-9)
    assert_allclose(u[1:], 0.0, atol=1e-15)


def test_smc_current_by_hand_inside_the_layer_with_all_terms():
    g = SlidingModeGains(**PLAIN)
    ctl = Smc(DECOUPLED, g)
    m = nominal_model(DECOUPLED)
    e, e_d, e_dd, jerk = 1e-7, -2e-5, 0.03, 3.0  # m, m/s, m/s^2, m/s^3
    vel, acc = 0.01, -0.2  # measured X velocity and acceleration
    u = ctl.update(H, [e, 0, 0, 0, 0, 0], [vel + e_d, 0, 0, 0, 0, 0],
                   [acc + e_dd, 0, 0, 0, 0, 0], [jerk, 0, 0, 0, 0, 0],
                   Z6, [vel, 0, 0, 0, 0, 0], [acc, 0, 0, 0, 0, 0])
    s = e_dd + g.c1 * e_d + g.c2 * e  # 0.03 - 0.0108 + 0.00972 = 0.02892, |s| < eps
    assert abs(s) < g.eps
    v = (jerk + m.a2[0, 0] * vel + m.a3[0, 0] * acc + g.c1 * e_dd + g.c2 * e_d
         + g.gamma * s + g.k0 * s / g.eps)
    assert_allclose(u[0], v / _g0_xx(DECOUPLED), rtol=1e-9)


def test_rotation_dofs_use_paper_units():
    g = SlidingModeGains(**PLAIN)
    ctl = Smc(DECOUPLED, g)
    ctl.update(H, [0, 0, 0, 1e-4, 0, 0], Z6, Z6, Z6, Z6, Z6, Z6)
    # 1e-4 rad on Rx is 0.32e-4 m of equivalent stroke
    assert_allclose(ctl.s[3], g.c2 * 0.32e-4, rtol=1e-12)


def test_integral_accumulates_and_enters_the_surface():
    g = SlidingModeGains(**PLAIN)
    ctl = Ismc(DECOUPLED, g)
    for _ in range(10):
        ctl.update(H, [1e-6, 0, 0, 0, 0, 0], Z6, Z6, Z6, Z6, Z6, Z6)
    integral = 10 * H * 1e-6  # backward Euler: the current error is included
    assert_allclose(ctl.integral_of_error[0], integral, rtol=1e-12)
    assert_allclose(ctl.s[0], g.c2 * 1e-6 + g.c3 * integral, rtol=1e-12)
    plain = Smc(DECOUPLED, g)
    plain.update(H, [1e-6, 0, 0, 0, 0, 0], Z6, Z6, Z6, Z6, Z6, Z6)
    assert plain.integral_of_error[0] == 0.0


def test_adaptive_gain_rises_outside_and_decays_inside_to_the_floor():
    g = SlidingModeGains(**PLAIN, adapt_rate=1000.0, leakage=2.0, k_floor=1.0)
    ctl = Asmc(DECOUPLED, g)
    big = [1e-4, 0, 0, 0, 0, 0]  # s = 9.72 > eps
    ctl.update(H, big, Z6, Z6, Z6, Z6, Z6, Z6)
    s = g.c2 * 1e-4
    k1 = g.k0 + H * (1000.0 * math.sqrt(s) - 2.0 * (g.k0 - 1.0))
    assert_allclose(ctl.k_hat[0], k1, rtol=1e-12)
    # other DOFs have s = 0 < eps: sign(-eps) = -1, |s|^gamma = 0 -> leakage only
    assert_allclose(ctl.k_hat[1], g.k0 - H * 2.0 * (g.k0 - 1.0), rtol=1e-12)
    small = [1e-7, 0, 0, 0, 0, 0]  # |s| = 0.00972 < eps: k falls by >= 1000 sqrt(|s|) = 98/s
    for _ in range(2000):  # 1 s: enough to fall from ~50 to the floor
        ctl.update(H, small, Z6, Z6, Z6, Z6, Z6, Z6)
    assert np.all(ctl.k_hat >= 1.0)
    assert ctl.k_hat[0] == 1.0  # clamped at the floor beta
    # DOFs with s = 0 only leak: k_n = beta + (k0 - beta)(1 - sigma h)^n, n = 2001 steps
    assert_allclose(ctl.k_hat[1:], 1.0 + (g.k0 - 1.0) * (1 - 2.0 * H) ** 2001, rtol=1e-9)


def test_fixed_gain_variants_keep_k0():
    g = SlidingModeGains(**PLAIN)
    for cls in (Smc, Ismc):
        ctl = cls(DECOUPLED, g)
        ctl.update(H, [1e-4, 0, 0, 0, 0, 0], Z6, Z6, Z6, Z6, Z6, Z6)
        assert_array_equal(ctl.k_hat, g.k0)


def test_four_named_configurations():
    assert [(c().adaptive, c().integral) for c in (Smc, Asmc, Ismc, Aismc)] == [
        (False, False), (True, False), (False, True), (True, True)]
    assert set(CONTROLLERS) == {"smc", "asmc", "ismc", "aismc"}


def test_anti_windup_freezes_the_integral_while_saturated():
    g = SlidingModeGains(**PLAIN)
    ctl = Aismc(DECOUPLED, g)
    huge = [0.01, 0, 0, 0, 0, 0]  # 10 mm error: far beyond the 10 mA current limit
    ctl.update(H, huge, Z6, Z6, Z6, Z6, Z6, Z6)
    first = ctl.integral_of_error[0]
    k_first = ctl.k_hat[0]
    for _ in range(20):
        u = ctl.update(H, huge, Z6, Z6, Z6, Z6, Z6, Z6)
    assert abs(u[0]) > 0.01  # still saturated
    assert ctl.integral_of_error[0] == first  # integrated once, then frozen
    assert ctl.k_hat[0] <= k_first  # no rise while saturated (leakage may act)


@pytest.mark.parametrize("adapt_rate", [1000.0, 0.01])
def test_while_saturated_the_adaptive_gain_only_leaks(adapt_rate):
    # |s| = c2 * 0.01 = 972 m/s^2: a rise of kbar sqrt(|s|) = 31000 (capped at k_max) or 0.31
    # (m/s^3)/s; once the first step has saturated, k follows the leakage alone:
    # k_n = beta + (k_1 - beta) (1 - sigma h)^(n - 1)
    g = SlidingModeGains(**PLAIN, adapt_rate=adapt_rate)
    ctl = Asmc(DECOUPLED, g)
    huge = [0.01, 0, 0, 0, 0, 0]
    ctl.update(H, huge, Z6, Z6, Z6, Z6, Z6, Z6)
    k_first = ctl.k_hat[0]  # the first step rises (nothing saturated before it)
    rise = adapt_rate * (g.c2 * 0.01) ** g.adapt_exponent
    assert_allclose(k_first, min(g.k_max, g.k0 + H * (rise - g.leakage * (g.k0 - g.k_floor))),
                    rtol=1e-12)
    for _ in range(20):
        ctl.update(H, huge, Z6, Z6, Z6, Z6, Z6, Z6)
    expected = g.k_floor + (k_first - g.k_floor) * (1.0 - g.leakage * H) ** 20
    assert_allclose(ctl.k_hat[0], expected, rtol=1e-12)


class _NominalPlant:
    """Exact zero-order-hold discretisation of Eq. 13 with a constant disturbance rho."""

    def __init__(self, params, rho):
        m = nominal_model(params)
        a = np.zeros((18, 18))
        a[0:6, 6:12] = np.eye(6)
        a[6:12, 12:18] = np.eye(6)
        a[12:18, 6:12] = -m.a2
        a[12:18, 12:18] = -m.a3
        b = np.zeros((18, 7))
        b[12:18, :6] = m.g0
        b[12:18, 6] = -rho  # constant input 1 times -rho
        big = np.zeros((25, 25))
        big[:18, :18], big[:18, 18:] = a * H, b * H
        phi = expm(big)
        self.ad, self.bd = phi[:18, :18], phi[:18, 18:]
        self.scale = m.scaling
        self.x = np.zeros(18)

    def step(self, u):
        self.x = self.ad @ self.x + self.bd @ np.append(u, 1.0)

    def measured(self):  # SI pose, vel, acc
        return (self.x[0:6] / self.scale, self.x[6:12] / self.scale,
                self.x[12:18] / self.scale)


def _run(ctl, params, rho, seconds):
    plant = _NominalPlant(params, rho)
    errors, gains = [], []
    for _ in range(int(round(seconds / H))):
        pose, vel, acc = plant.measured()
        plant.step(ctl.update(H, Z6, Z6, Z6, Z6, pose, vel, acc))
        errors.append(-plant.x[0:6].copy())  # e = ref - pose with ref = 0 (paper units)
        gains.append(ctl.k_hat.copy())
    return np.array(errors), np.array(gains)


def test_ismc_removes_the_steady_error_that_smc_leaves():
    g = SlidingModeGains(**PLAIN)
    rho = np.array([20.0, 0, -15.0, 0, 0, 0])  # m/s^3, constant, small enough for the layer
    e_smc, _ = _run(Smc(DECOUPLED, g), DECOUPLED, rho, 1.0)
    e_ismc, _ = _run(Ismc(DECOUPLED, g), DECOUPLED, rho, 1.0)
    # SMC: s' = rho - (Gamma + K/eps) s in the layer -> s* = rho / (Gamma + K/eps) and
    # e'' + C1 e' + C2 e = s* -> e* = s* / C2
    s_star = rho / (g.gamma + g.k0 / g.eps)
    assert np.all(np.abs(s_star) < g.eps)  # the linear-layer formula applies
    e_star = s_star / g.c2
    assert_allclose(e_smc[-1], e_star, rtol=1e-6, atol=1e-15)
    # ISMC: the integral term absorbs s*, the error goes to zero (1e-6 of SMC's)
    assert np.all(np.abs(e_ismc[-1]) <= 1e-6 * np.abs(e_star).max())


def test_asmc_gain_stays_bounded_under_a_persistent_disturbance():
    # a wide layer keeps the in-layer loop gain Gamma + k/eps (~1000 1/s) well inside the
    # discrete stability limit 2/h = 4000 1/s of the 0.5 ms step
    g = SlidingModeGains(**PLAIN, gamma=100.0, eps=0.5, k0=50.0, k_floor=1.0, k_max=1e9,
                         adapt_rate=2000.0, leakage=0.1)
    rho = np.array([500.0, 0, 0, 0, 0, 0])  # m/s^3: K0 = 50 cannot hold s inside eps
    _, k = _run(Asmc(DECOUPLED, g), DECOUPLED, rho, 1.5)
    # the gain rises until the layer holds: rho / (Gamma + k / eps) = eps -> k = rho -
    # Gamma eps = 450 m/s^3. There sign(|s| - eps) flips, so k saws around that value
    # (+-h kbar sqrt(eps) per step): check the mean, the band and the absence of drift
    last, before = k[-500:, 0], k[-1000:-500, 0]
    assert_allclose(last.mean(), 500.0 - g.gamma * g.eps, rtol=0.01)
    assert np.ptp(last) < 0.02 * last.mean()
    assert abs(last.mean() - before.mean()) < 0.002 * last.mean()  # no drift
    assert np.all(k <= 500.0)  # never above rho: bounded well below k_max
    # undisturbed DOFs (s = 0): only the leakage acts, k_n = beta + (k0 - beta)(1 - sigma h)^n
    n = k.shape[0]
    expected = g.k_floor + (g.k0 - g.k_floor) * (1 - g.leakage * H) ** n
    assert_allclose(k[-1, 1:], expected, rtol=1e-9)


def test_state_round_trip_reproduces_the_next_outputs_exactly():
    ctl = Aismc()  # with both compensations on
    rng = np.random.default_rng(7)
    inputs = [tuple(rng.normal(scale=sc, size=6) for sc in (1e-4, 1e-3, 1e-2, 1.0, 1e-4,
                                                               1e-3, 1e-2)) for _ in range(60)]

    def step(args):
        ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc = args
        return ctl.update(H, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc)

    for args in inputs[:40]:
        step(args)
    saved = ctl.get_state()
    first = [(step(a), ctl.s, ctl.k_hat) for a in inputs[40:]]
    ctl.set_state(saved)
    again = [(step(a), ctl.s, ctl.k_hat) for a in inputs[40:]]
    for (u1, s1, k1), (u2, s2, k2) in zip(first, again, strict=True):
        assert_array_equal(u1, u2)
        assert_array_equal(s1, s2)
        assert_array_equal(k1, k2)
    fresh = Aismc()
    fresh.set_state(saved)  # a new instance continues identically too
    assert_array_equal(fresh.update(H, *inputs[40]), first[0][0])
    ctl.reset()
    assert_array_equal(ctl.get_state(), Aismc().get_state())


def test_set_state_rejects_a_wrong_size():
    ctl = Smc()
    assert ctl.STATE_SIZE == ctl.LAW_SIZE + ctl.delay.get_state().size
    with pytest.raises(ControlParameterError, match=f"expected {ctl.STATE_SIZE} finite values"):
        ctl.set_state(np.zeros(5))


def test_sign_switching_replaces_the_boundary_layer_by_k_sign_s():
    # inside the layer (s = 0.3 eps) the boundary law asks K s/eps, the sign law K sign(s):
    # the currents differ by g0^-1 K (1 - 0.3) on that DOF, and nowhere else
    k, eps = 40.0, 0.05
    s = np.array([0.3 * eps, 0, 0, 0, 0, 0])
    args = (Z6, Z6, Z6, Z6, Z6, Z6, s, np.full(6, k))
    layer = Smc(DECOUPLED, SlidingModeGains(eps=eps, k0=k, k_max=k, **PLAIN))
    sign = Smc(DECOUPLED, SlidingModeGains(eps=eps, k0=k, k_max=k, switching="sign", **PLAIN))
    diff = sign.equivalent_current(*args) - layer.equivalent_current(*args)
    expected = np.linalg.inv(layer.model.g0) @ (k * (np.sign(s) - s / eps))
    assert_allclose(diff, expected, rtol=1e-12, atol=1e-18)
    assert abs(diff[0]) > 0


def test_k_initial_starts_only_the_adaptive_gains_there():
    g = SlidingModeGains(k0=250.0, k_max=250.0, k_initial=0.5)
    assert_array_equal(Asmc(gains=g).k_hat, np.full(6, 0.5))
    assert_array_equal(Aismc(gains=g).k_hat, np.full(6, 0.5))
    assert_array_equal(Smc(gains=g).k_hat, np.full(6, 250.0))
    with pytest.raises(ControlParameterError, match="k_initial"):
        SlidingModeGains(k0=5.0, k_max=20.0, k_initial=30.0)
    with pytest.raises(ControlParameterError, match="'switching'.*boundary, sign"):
        SlidingModeGains(switching="bang")


@pytest.mark.parametrize("kwargs,match", [
    (dict(c1=0.0), "'c1'"), (dict(c2=-1.0), "'c2'"), (dict(c3=0.0), "'c3'"),
    (dict(c3=1e12), r"'c3'.*below c1\*c2"), (dict(eps=0.0), "'eps'"),
    (dict(gamma=-1.0), "'gamma'"), (dict(adapt_exponent=1.0), r"'adapt_exponent'.*\(0, 1\)"),
    (dict(adapt_exponent=0.0), "'adapt_exponent'"), (dict(leakage=-0.1), "'leakage'"),
    (dict(k0=0.5, k_floor=1.0), "'k0'"), (dict(k_max=4.0), "'k_max'"),
    (dict(lead_frequency=0.0), "'lead_frequency'"), (dict(dead_zone=-1e-5), "'dead_zone'"),
    (dict(current_limit=0.0), "'current_limit'"),
], ids=["c1", "c2", "c3", "c3-hurwitz", "eps", "gamma", "exp1", "exp0", "leak", "k0",
        "kmax", "lead", "dz", "limit"])
def test_gain_validation_names_parameter_and_range(kwargs, match):
    with pytest.raises(ControlParameterError, match=match):
        SlidingModeGains(**kwargs)


def test_a_zero_dead_zone_is_allowed_and_the_gains_are_frozen():
    g = SlidingModeGains(dead_zone=0.0, adapt_rate=0.0, leakage=0.0)  # the closed bounds
    assert (g.dead_zone, g.adapt_rate, g.leakage) == (0.0, 0.0, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.c1 = 1.0  # shared by the controllers built from them


def test_the_default_gains_are_the_documented_design():
    # docs/control.md: C1 540 1/s, C2 97 200 1/s^2 (surface poles at 312 rad/s, zeta 0.87),
    # C3 3e6 1/s^3, Gamma 500 1/s, eps 0.05 m/s^2, K0 5 m/s^3 (K0/eps = 100), kbar 1000,
    # gamma 0.5, sigma 1 1/s, beta 0.5 m/s^3, K_max 20 m/s^3 (Gamma + K_max/eps = 900 1/s),
    # valve inverse 1000 Hz / 0.5, dead-zone inverse on with w = 0.1 d, friction feedforward
    # off, boundary-layer switching
    g = SlidingModeGains()
    assert (g.c1, g.c2, g.c3, g.gamma, g.eps, g.k0) == (540.0, 97200.0, 3.0e6, 500.0, 0.05, 5.0)
    assert (g.adapt_rate, g.adapt_exponent, g.leakage, g.k_floor, g.k_max) == (
        1000.0, 0.5, 1.0, 0.5, 20.0)
    assert (g.valve_compensation, g.lead_frequency, g.lead_damping) == (True, 1000.0, 0.5)
    assert (g.dead_zone_compensation, g.dead_zone, g.dead_zone_smoothing) == (True, None, 0.1)
    assert (g.friction_compensation, g.current_limit, g.switching, g.k_initial) == (
        False, None, "boundary", 0.0)
    omega = math.sqrt(g.c2)
    assert omega == pytest.approx(312.0, abs=0.5) and g.c1 / (2 * omega) == pytest.approx(
        0.87, abs=0.005)
    assert g.k0 / g.eps == pytest.approx(100.0) and g.gamma + g.k_max / g.eps == 900.0


def test_bias_current_shape_is_checked():
    with pytest.raises(ControlParameterError, match="'bias_current'"):
        SlidingModeController(bias_current=np.zeros(6))


def test_friction_feedforward_adds_the_leakage_current_of_coulomb_friction_by_hand():
    # X moving at 0.1 m/s steadily (no acc, no jerk): v >> v_f = 1 mm/s and >> v_s = 10 mm/s,
    # so x1 and x2 carry F_n = F_c (tanh(100) = 1, exp(-100) = 0 to 1e-40) and the only
    # feedforward is the leakage flow C_tl F_c / A on each, i.e. C_tl F_c / (A K_q) of
    # current; J's pseudo-inverse averages x1 and x2 back into the same X current.
    p = DECOUPLED
    vel = np.array([0.1, 0, 0, 0, 0, 0])
    on = Smc(p, SlidingModeGains(**(PLAIN | {"friction_compensation": True})))
    off = Smc(p, SlidingModeGains(**PLAIN))
    args = (H, Z6, vel, Z6, Z6, Z6, vel, Z6)
    delta = on.update(*args) - off.update(*args)
    expected = p.leakage_coefficient * p.coulomb_friction / (p.area * p.no_load_flow_gain)
    assert_allclose(delta, [expected, 0, 0, 0, 0, 0], rtol=1e-12, atol=1e-18)


def test_friction_feedforward_builds_a_changing_friction_through_the_chamber_compliance():
    # X accelerating out of rest at a = 0.25 m/s^2 with a jerk j = 100 m/s^3: over the step,
    # x1 and x2 move at v(t) = a tau + j tau^2 / 2, tau = lead + t: 0.52-0.74 mm/s
    # (lead 1.6 ms), where their friction
    # F_n = (F_c + F_s e^(-v^2/v_s^2)) tanh(v/v_f) rises steeply (v_f = 1 mm/s); building it
    # takes the flow V_t/(4 beta) dF/dt into the chambers plus the leakage C_tl F: a current
    # (V_t/(4 beta) (F(end) - F(start))/h + C_tl F(mid)) / (A K_q), which J's pseudo-inverse
    # averages back into X
    p = DECOUPLED
    acc, jerk = np.array([0.25, 0, 0, 0, 0, 0]), np.array([100.0, 0, 0, 0, 0, 0])
    on = Smc(p, SlidingModeGains(**(PLAIN | {"friction_compensation": True})))
    off = Smc(p, SlidingModeGains(**PLAIN))
    args = (H, Z6, Z6, acc, jerk, Z6, Z6, acc)
    delta = on.update(*args) - off.update(*args)
    lead = on.friction_lead()

    def friction(t):
        tau = lead + t
        v = 0.25 * tau + 0.5 * 100.0 * tau**2
        return (p.coulomb_friction + p.stribeck_friction * math.exp(
            -(v / p.stribeck_velocity) ** 2)) * math.tanh(v / p.friction_velocity)

    compliance = p.total_volume / (4.0 * p.bulk_modulus)  # m^3/Pa
    current = (compliance * (friction(H) - friction(0.0)) / H
               + p.leakage_coefficient * friction(H / 2)) / (p.area * p.no_load_flow_gain)
    assert_allclose(delta, [current, 0, 0, 0, 0, 0], rtol=1e-9, atol=1e-18)
    assert compliance * (friction(H) - friction(0.0)) / H > 10 * (
        p.leakage_coefficient * friction(H / 2))  # the compliance term dominates here


def test_friction_lead_is_the_residual_spool_lag():
    g = SlidingModeGains()
    ctl = Smc(DECOUPLED, g)
    assert_allclose(ctl.friction_lead(), 2 * 0.5 / (2 * math.pi * 1000.0), rtol=1e-12)
    bare = Smc(DECOUPLED, SlidingModeGains(valve_compensation=False))
    p = DECOUPLED
    assert_allclose(bare.friction_lead(), 2 * p.valve_damping / p.valve_omega, rtol=1e-12)


@pytest.mark.parametrize("bias_in_d", [None, [0.0, 0.5, 1.5, -3.0, 2.0, -0.5, 0.8, -1.2]])
def test_j_u_plus_internal_current_is_the_per_valve_dead_zone_inverse(bias_in_d):
    # the same controller with and without its dead-zone inverse: J u_dof + internal_current
    # of the first must equal the per-valve inverse of the second's valve currents, including
    # steps where the vertical valves want currents of mixed sign (here Rx and Ry dominate Z).
    # With a bias current b (in units of the dead band d, some inside it) the band acts on
    # b + J u: the inverse is taken about the part of b it lets through,
    # b_e = sign(b) max(|b| - d, 0), and b is then taken off again.
    from ehst.control.compensation import dead_zone_inverse
    from ehst.physics.kinematics import PAPER_DECOMPOSITION as J

    params = PlantParameters()
    d = params.dead_zone * params.rated_current
    bias = np.zeros(8) if bias_in_d is None else d * np.array(bias_in_d)
    passed = np.sign(bias) * np.maximum(np.abs(bias) - d, 0.0)
    with_dz = Aismc(params, SlidingModeGains(dead_zone_smoothing=0.01), bias_current=bias)
    without = Aismc(params, SlidingModeGains(dead_zone_compensation=False,
                                             dead_zone_smoothing=0.01), bias_current=bias)
    rng = np.random.default_rng(5)
    mixed = 0
    for _ in range(50):
        ref = rng.normal(0.0, [1e-6, 1e-6, 2e-7, 2e-6, 2e-6, 1e-6])
        args = (H, ref, 100 * ref, Z6, Z6, Z6, Z6, Z6)
        u_on, u_off = with_dz.update(*args), without.update(*args)
        wanted = J @ u_off
        mixed += int(len(set(np.sign(wanted[4:]))) > 1)
        assert_allclose(J @ u_on + with_dz.internal_current,
                        dead_zone_inverse(passed + wanted, d, 0.01 * d) - bias, rtol=1e-9,
                        atol=1e-12)
    assert mixed > 5  # the case the internal current exists for was exercised
    assert np.abs(without.internal_current).max() == 0.0


def test_the_valve_lag_inverse_filters_the_law_over_the_steps():
    # with and without the valve-lag inverse (the bare law otherwise; Smc: no state that the
    # filtered current feeds back): the first's commands are the second's through the biquad
    # of valve_inverse_biquad, started at rest on the first command and carried from step to
    # step (prewarped at the valve frequency, below the Nyquist limit pi / (2 h) here)
    from ehst.control.compensation import biquad_rest_state, biquad_step, valve_inverse_biquad

    p = DECOUPLED
    g = SlidingModeGains(**(PLAIN | {"valve_compensation": True}))
    on, off = Smc(p, g), Smc(p, SlidingModeGains(**PLAIN))
    assert p.valve_omega < 0.5 * math.pi / H
    b, a = valve_inverse_biquad(p.valve_omega, p.valve_damping, 2 * math.pi * g.lead_frequency,
                                g.lead_damping, H, p.valve_omega)
    rng = np.random.default_rng(7)
    z1 = z2 = None
    for _ in range(40):
        ref = rng.normal(0.0, 1e-7, 6)  # |s| within the layer: the law is linear here
        args = (H, ref, 100 * ref, Z6, Z6, Z6, Z6, Z6)
        u_on, u_off = on.update(*args), off.update(*args)
        if z1 is None:
            z1, z2 = biquad_rest_state(b, a, u_off)
        expected, z1, z2 = biquad_step(b, a, u_off, z1, z2)
        assert_allclose(u_on, expected, rtol=1e-10, atol=1e-15)
    assert np.abs(expected - u_off).max() > 1e-3 * np.abs(u_off).max()  # it does filter


def test_diagnostics_into_writes_exactly_the_diagnostic_properties():
    # what the controller FMUs publish after each update, without the properties' copies
    params = PlantParameters()
    ctl = Aismc(params, SlidingModeGains(dead_zone_smoothing=0.01))
    rng = np.random.default_rng(11)
    s, k_hat, internal = np.full(6, np.nan), np.full(6, np.nan), np.full(8, np.nan)
    for _ in range(5):
        ref = rng.normal(0.0, [1e-6, 1e-6, 2e-7, 2e-6, 2e-6, 1e-6])
        ctl.update(H, ref, 100 * ref, Z6, Z6, Z6, Z6, Z6)
        ctl.diagnostics_into(s, k_hat, internal)
        assert_array_equal(s, ctl.s)
        assert_array_equal(k_hat, ctl.k_hat)
        assert_array_equal(internal, ctl.internal_current)
    assert np.abs(internal).max() > 0 and not np.array_equal(s, k_hat)  # distinct, non-zero
