"""The specimen (ehst.physics.specimen) against closed-form solutions."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.parameters import ParameterError
from ehst.physics.specimen import (
    SpecimenModel,
    SpecimenParameters,
    modes,
    two_storey_stiffnesses,
)

H = 5e-4  # s, the scenarios' communication step


def two_dof_frequencies(m1, m2, k1, k2):
    """Hz: roots of m1 m2 l^2 - (m1 k2 + m2 (k1 + k2)) l + k1 k2 = 0, l = w^2."""
    roots = np.roots([m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2])
    return np.sort(np.sqrt(roots.real)) / (2 * math.pi)


@pytest.mark.parametrize("m1, m2, k1, k2", [(150, 150, 4e5, 6e4), (200, 50, 1e5, 3e5),
                                            (10, 300, 2e6, 2e6)],
                         ids=["default-like", "light-roof", "heavy-roof"])
def test_two_storey_modes_are_the_roots_of_the_characteristic_polynomial(m1, m2, k1, k2):
    omega, _ = modes([m1, m2], [k1, k2])
    assert_allclose(omega / (2 * math.pi), two_dof_frequencies(m1, m2, k1, k2), rtol=1e-12)


@pytest.mark.parametrize("n", [1, 3, 4])
def test_uniform_shear_building_frequencies(n):
    # uniform m, k: w_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1))), j = 1..n
    m, k = 120.0, 3e5
    j = np.arange(1, n + 1)
    expected = 2 * math.sqrt(k / m) * np.sin((2 * j - 1) * math.pi / (2 * (2 * n + 1)))
    assert_allclose(modes([m] * n, [k] * n)[0], expected, rtol=1e-12)


def test_default_specimen_has_its_modes_at_3_and_9_hz():
    p = SpecimenParameters()
    assert sum(p.masses) == pytest.approx(300.0)  # 30 % of the plant's 1000-kg payload
    for stiffness in (p.stiffness_x, p.stiffness_y):
        assert_allclose(modes(p.masses, stiffness)[0] / (2 * math.pi), [3.0, 9.0], rtol=1e-12)
    k1, k2 = two_storey_stiffnesses((150.0, 150.0), (3.0, 9.0))
    assert k1 >= k2


def test_modal_damping_gives_each_mode_its_ratio():
    model = SpecimenModel(SpecimenParameters(damping_ratio=0.05))
    eigen = np.linalg.eigvals(model.x_axis.system)
    zeta = -eigen.real / np.abs(eigen)
    assert_allclose(zeta, 0.05, rtol=1e-9)


def test_static_drift_under_a_constant_table_acceleration():
    # uniform table acceleration a along X: storey i carries the inertia of the floors above,
    # drift_i = -a sum_{j >= i} m_j / k_i (quasi-static, after the damped transient)
    p = SpecimenParameters(damping_ratio=0.3)
    model, a, h = SpecimenModel(p), 0.5, 5e-5
    state = model.initial_state()
    steps = 40000  # 2 s: the 3-Hz mode at 30 % damping decays by exp(-0.3 * 2 pi 3 * 2)
    for k in range(steps):
        t = k * h
        state = model.step(state, [0.5 * a * t * t, 0, 0, 0, 0, 0], [a * t, 0, 0, 0, 0, 0], h)
    t = steps * h
    response = model.response(state, [0.5 * a * t * t, 0, 0, 0, 0, 0], [a * t, 0, 0, 0, 0, 0])
    above = np.cumsum(np.asarray(p.masses)[::-1])[::-1]
    # the velocity held over each step lags the ramp by a h / 2 on average, which the dampers
    # see: a relative error of about 2 zeta w_1 h = 5.7e-4 (measured 5e-3 at h = 5e-4)
    assert_allclose(response.drift_x, -a * above / np.asarray(p.stiffness_x), rtol=1e-3)
    assert_allclose(response.wrench[0], -a * sum(p.masses), rtol=1e-3)


def test_free_undamped_response_keeps_its_energy():
    model = SpecimenModel(SpecimenParameters(damping_ratio=0.0, vertical_damping_ratio=0.0))
    state = model.initial_state()
    state[0:2] = [2e-3, -1e-3]  # drifts on X
    state[6:8] = [0.05, 0.02]  # rates on Y
    state[9] = 0.01  # vertical rate
    rest = np.zeros(6)
    energy0 = model.energy(state, rest, rest)
    energies = []
    for _ in range(4000):
        state = model.step(state, rest, rest, H)
        energies.append(model.energy(state, rest, rest))
    assert_allclose(energies, energy0, rtol=1e-9)  # exact transition matrix: rounding only


def test_damped_free_response_loses_its_energy_to_the_dampers():
    model = SpecimenModel()
    axis = model.x_axis
    state = model.initial_state()
    state[0:2] = [2e-3, 4e-3]
    rest = np.zeros(6)
    h, dissipated, energy0 = 1e-5, 0.0, model.energy(state, rest, rest)
    rate = state[2:4].copy()
    for _ in range(20000):  # 0.2 s; trapezoidal integral of u'^T C u'
        new = model.step(state, rest, rest, h)
        new_rate = new[2:4]
        dissipated += 0.5 * h * (rate @ axis.damping @ rate + new_rate @ axis.damping @ new_rate)
        state, rate = new, new_rate.copy()
    assert dissipated > 0.01 * energy0
    assert model.energy(state, rest, rest) + dissipated == pytest.approx(energy0, rel=1e-7)


def moving_table(t):
    """A smooth 6-DOF table motion (pose, velocity) at t (s)."""
    amp = np.array([3e-3, -2e-3, 1e-3, 2e-3, -3e-3, 1e-3])
    freq = 2 * math.pi * np.array([2.0, 5.0, 11.0, 3.0, 7.0, 4.0])
    return amp * np.sin(freq * t), amp * freq * np.cos(freq * t)


def advance(model, seconds):
    state, k = model.initial_state(), 0
    while k * H < seconds - 1e-12:
        pose, vel = moving_table(k * H)
        state = model.step(state, pose, vel, H)
        k += 1
    return state, k * H


def test_reaction_is_minus_the_sum_of_mass_times_acceleration():
    model = SpecimenModel()
    state, t = advance(model, 0.73)
    pose, vel = moving_table(t)
    response = model.response(state, pose, vel)
    # absolute floor accelerations by a central difference of the absolute velocities over
    # +-d with the table at constant velocity (the model's motion within a step): O(d^2)
    d, n = 1e-6, model.n
    ahead, behind = model.step(state, pose, vel, d), model.step(state, pose, vel, -d)
    acc = (ahead - behind) / (2 * d)
    m, h = np.asarray(model.params.masses), model.levels
    acc_x, acc_y, acc_z = acc[n:2 * n], acc[3 * n:4 * n], acc[4 * n + 1]
    g = model.params.gravity
    x_off = state[0:n] - pose[0]
    y_off = state[2 * n:3 * n] - pose[1]
    expected = [-m @ acc_x, -m @ acc_y, -m.sum() * acc_z,
                h @ (m * acc_y) - g * m @ y_off, -h @ (m * acc_x) + g * m @ x_off, 0.0]
    scale = np.abs(expected).max()
    assert scale > 1.0  # N: the test motion loads the table
    assert_allclose(response.wrench, expected, rtol=1e-6, atol=1e-6 * scale)
    assert_allclose(response.acc_x, acc_x, rtol=1e-6, atol=1e-6 * np.abs(acc_x).max())


def test_a_stiff_specimen_reacts_as_a_rigid_mass():
    # floors at 400 and 1100 Hz on a table accelerating at a along X and Y: the reaction of
    # a rigid body, -m a and the moments -sum h m a (x) and +sum h m a (y)
    k1, k2 = two_storey_stiffnesses((150.0, 150.0), (400.0, 1100.0))
    # light damping: the velocity held over a step lags the ramp by a h / 2, which costs
    # about 2 zeta w h = 1e-3 of the reaction (0.02 at zeta = 0.5)
    p = SpecimenParameters(stiffness_x=(k1, k2), stiffness_y=(k1, k2), damping_ratio=0.02,
                           vertical_frequency=500.0, vertical_damping_ratio=0.02, gravity=0.0)
    model, a, h = SpecimenModel(p), 2.0, 1e-5
    state, k = model.initial_state(), 0
    for k in range(20000):
        t = k * h
        pose = [0.5 * a * t * t, 0.5 * a * t * t, 0.5 * a * t * t, 0, 0, 0]
        state = model.step(state, pose, [a * t] * 3 + [0] * 3, h)
    t = (k + 1) * h
    pose = [0.5 * a * t * t] * 3 + [0] * 3
    response = model.response(state, pose, [a * t] * 3 + [0] * 3)
    m = np.asarray(p.masses)
    moment = model.levels @ m * a
    assert_allclose(response.wrench, [-300 * a, -300 * a, -300 * a, moment, -moment, 0],
                    rtol=2e-3)


def test_table_rotation_moves_the_floors_rigidly():
    # a slow tilt about Y: the floors follow X = h Ry, no drift (to the quasi-static order)
    model = SpecimenModel()
    response = model.response(model.initial_state([0, 0, 0, 0, 1e-3, 0]),
                              [0, 0, 0, 0, 1e-3, 0], np.zeros(6))
    assert_allclose(response.drift_x, 0.0, atol=1e-15)
    # the P-delta moment of the tilted weight: g sum m h Ry
    m = np.asarray(model.params.masses)
    assert response.wrench[4] == pytest.approx(9.81 * (m @ model.levels) * 1e-3, rel=1e-12)


@pytest.mark.parametrize("change, name", [
    (dict(masses=(150.0, -1.0)), "mass_2"),
    (dict(stiffness_y=(1e5, 0.0)), "stiffness_y_2"),
    (dict(damping_ratio=1.5), "damping_ratio"),
    (dict(heights=(0.6, 0.3)), "height"),
    (dict(vertical_frequency=float("nan")), "vertical_frequency"),
    (dict(masses=(1.0,) * 5, heights=(1.0,) * 5, stiffness_x=(1.0,) * 5,
          stiffness_y=(1.0,) * 5), "storeys"),
], ids=["negative-mass", "zero-stiffness", "over-damped", "falling-heights", "nan-frequency",
        "five-storeys"])
def test_bad_parameters_are_refused_by_name(change, name):
    fields = dict(SpecimenParameters().__dict__)
    fields.update(change)
    with pytest.raises(ParameterError, match=name):
        SpecimenModel(SpecimenParameters(**fields))
