"""The specimen's wrench for a whole table motion (frequency domain) against closed forms and
against the time-step propagation the Specimen FMU runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ehst.physics.specimen import SpecimenModel, SpecimenParameters, modes
from ehst.physics.specimen_spectrum import wrench_history


def sine_on_x(amplitude: float, frequency: float, dt: float, duration: float):
    """Table pose and acceleration (samples, 6) of X'' = A sin(w t) (m/s^2)."""
    t = np.arange(0.0, duration, dt)
    w = 2 * math.pi * frequency
    pose, acc = np.zeros((t.size, 6)), np.zeros((t.size, 6))
    pose[:, 0] = -amplitude / w**2 * np.sin(w * t)
    acc[:, 0] = amplitude * np.sin(w * t)
    return t, pose, acc


def steady_amplitude(signal, t, after: float) -> float:
    return float(np.abs(signal[t >= after]).max())


def transmissibility(w_j, ratio, w):
    """Absolute-acceleration transmissibility of mode j at w (complex)."""
    return (w_j**2 + 2j * ratio * w_j * w) / (w_j**2 - w**2 + 2j * ratio * w_j * w)


def test_one_storey_base_shear_is_m_times_the_transmissibility_times_a():
    # 300 kg at 5 Hz, 10 % damping, driven at 4 Hz: transients die in 1 / (zeta w) = 0.3 s,
    # so 6 s in they are e^-17 of the response; the sampled sine is exact at the samples
    m, f_s, ratio, f, a = 300.0, 5.0, 0.1, 4.0, 2.0
    k = m * (2 * math.pi * f_s) ** 2
    p = SpecimenParameters(masses=(m,), heights=(0.75,), stiffness_x=(k,), stiffness_y=(k,),
                           damping_ratio=ratio, base_height=0.0, gravity=0.0)
    t, pose, acc = sine_on_x(a, f, 1e-3, 8.0)
    wrench = wrench_history(p, pose, acc, 1e-3)
    h = abs(transmissibility(2 * math.pi * f_s, ratio, 2 * math.pi * f))
    assert h > 2.0  # near resonance: well away from the rigid m A
    # 1e-3: the peak of the sampled sine misses the true peak by at most 1 - cos(w dt / 2)
    assert steady_amplitude(wrench[:, 0], t, 6.0) == pytest.approx(m * h * a, rel=1e-3)
    assert steady_amplitude(wrench[:, 4], t, 6.0) == pytest.approx(0.75 * m * h * a, rel=1e-3)
    assert np.abs(wrench[:, [1, 3, 5]]).max() == 0.0


def test_two_storey_base_shear_and_moment_are_the_modal_sums():
    # the default specimen (3 and 9 Hz, 2 %) driven at 6 Hz: F = A |sum_j G_j^2 H_j|,
    # M_y = A |sum_j (h^T M phi_j) G_j H_j| with the participation G_j = phi_j^T M 1
    p = SpecimenParameters(damping_ratio=0.1, gravity=0.0)
    f, a = 6.0, 1.0
    t, pose, acc = sine_on_x(a, f, 1e-3, 8.0)
    wrench = wrench_history(p, pose, acc, 1e-3)
    w_j, shapes = modes(p.masses, p.stiffness_x)
    m = np.asarray(p.masses)
    levels = p.base_height + np.asarray(p.heights)
    gamma = shapes.T @ m
    h_j = transmissibility(w_j, p.damping_ratio, 2 * math.pi * f)
    shear = a * abs(np.sum(gamma**2 * h_j))
    moment = a * abs(np.sum((levels * m) @ shapes * gamma * h_j))
    assert steady_amplitude(wrench[:, 0], t, 6.0) == pytest.approx(shear, rel=1e-3)
    assert steady_amplitude(wrench[:, 4], t, 6.0) == pytest.approx(moment, rel=1e-3)


def test_the_wrench_is_the_one_the_fmu_propagation_gives():
    # a tapered motion on every DOF the specimen feels; the FMU's step holds the velocity
    # over h = 0.5 ms, which lags the wrench by about h/2: at the 36-Hz content and the
    # 25-Hz vertical mode that is w h / 2 < 6e-2 rad of phase, within 1 % of the peaks
    dt, duration = 5e-4, 6.0
    t = np.arange(0.0, duration, dt)
    w = 2 * math.pi * 4.0
    envelope = np.sin(math.pi * t / duration) ** 2
    pose = np.zeros((t.size, 6))
    pose[:, 0] = 1e-3 * envelope * np.sin(w * t)
    pose[:, 1] = 5e-4 * envelope * np.cos(2 * w * t)
    pose[:, 2] = 3e-4 * envelope * np.sin(3 * w * t)
    pose[:, 3] = 1e-4 * envelope * np.sin(0.7 * w * t)
    pose[:, 4] = 2e-4 * envelope * np.sin(1.3 * w * t)
    vel = np.gradient(pose, dt, axis=0)
    acc = np.gradient(vel, dt, axis=0)
    fast = wrench_history(SpecimenParameters(), pose, acc, dt)
    model = SpecimenModel(SpecimenParameters())
    state, stepped = model.initial_state(pose[0], vel[0]), []
    for k in range(t.size):
        stepped.append(model.response(state, pose[k], vel[k]).wrench)
        state = model.step(state, pose[k], vel[k], dt)
    stepped = np.array(stepped)
    for j in range(5):
        peak = np.abs(stepped[:, j]).max()
        assert np.abs(fast[:, j] - stepped[:, j]).max() < 1e-2 * peak, j
