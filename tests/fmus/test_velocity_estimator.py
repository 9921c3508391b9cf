"""VelocityEstimator standalone under fmpy: same numbers as the numpy filter, state, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmu_harness import FMICallException, InitializationRefused
from numpy.testing import assert_array_equal

from ehst.control.velocity_estimator import estimate, filter_gains

H = 5e-4  # s


def _readings(n):
    """(n, 8) stroke and acceleration readings: a distinct sine per channel plus noise."""
    t = np.arange(n)[:, None] * H
    w = 2 * np.pi * (2.0 + np.arange(8))[None, :]
    rng = np.random.default_rng(3)
    stroke = 1e-3 * np.sin(w * t) + 1e-6 * rng.standard_normal((n, 8))
    acc = -1e-3 * w**2 * np.sin(w * t) + 1e-2 * rng.standard_normal((n, 8))
    return stroke, acc


def _run(fmu, stroke, acc, start=0):
    """(x_est, v_est) read at each step from ``start``, stepping after each read."""
    xs, vs = [], []
    for k in range(start, len(stroke)):
        fmu.set("x_meas", stroke[k])
        fmu.set("a_meas", acc[k])
        xs.append(fmu.get("x_est"))
        vs.append(fmu.get("v_est"))
        fmu.step(k * H, H)
    return np.array(xs), np.array(vs)


def test_the_fmu_gives_the_numpy_filter_bit_for_bit(harness):
    fmu = harness("VelocityEstimator")
    fmu.initialize(crossover_frequency=12.0, damping=0.8)
    stroke, acc = _readings(400)
    x_est, v_est = _run(fmu, stroke, acc)
    x_ref, v_ref = estimate(filter_gains(12.0, 0.8, H), stroke, acc)
    assert_array_equal(x_est, x_ref)
    assert_array_equal(v_est, v_ref)


def test_each_estimate_depends_on_its_own_channel_only(built_fmus):
    md = read_model_description(str(built_fmus["VelocityEstimator"]))
    index = {v.name: k for k, v in enumerate(md.modelVariables)}
    for out in md.outputs:
        channel = out.variable.name.split("[")[1]  # e.g. '3]'
        assert sorted(index[d.name] for d in out.dependencies) == sorted(
            [index[f"x_meas[{channel}"], index[f"a_meas[{channel}"]]), out.variable.name


def test_save_step_restore_step_is_bit_identical(harness):
    stroke, acc = _readings(40)
    fmu = harness("VelocityEstimator")
    fmu.initialize()
    _run(fmu, stroke[:20], acc[:20])
    state = fmu.fmu.getFMUstate()
    blob = fmu.fmu.serializeFMUstate(state)
    first = _run(fmu, stroke, acc, start=20)
    fmu.fmu.setFMUstate(state)
    assert_array_equal(_run(fmu, stroke, acc, start=20), first)
    fmu.fmu.freeFMUstate(state)
    fresh = harness("VelocityEstimator", "fresh")
    fresh.initialize()
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
    assert_array_equal(_run(fresh, stroke, acc, start=20), first)


@pytest.mark.parametrize("name, value", [("crossover_frequency", 0.0), ("damping", -0.5),
                                         ("damping", float("nan"))],
                         ids=["zero-crossover", "negative-damping", "nan-damping"])
def test_a_bad_parameter_is_refused_naming_it(harness, name, value):
    fmu = harness("VelocityEstimator")
    with pytest.raises(InitializationRefused, match=rf"'{name}'.*out of range"):
        fmu.initialize(**{name: value})


def test_a_crossover_beyond_a_quarter_of_the_sample_rate_fails_the_first_step(harness):
    fmu = harness("VelocityEstimator")
    fmu.initialize(crossover_frequency=600.0)  # 2 kHz sampling: at most 500 Hz
    fmu.set("x_meas", np.zeros(8))
    with pytest.raises(FMICallException):
        fmu.step(0.0, H)
    assert any("quarter of the sample rate" in text for _, text in fmu.messages)
