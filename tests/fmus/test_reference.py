"""Reference standalone under fmpy: exact derivatives, RMS, state, refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_harness import InitializationRefused
from numpy.testing import assert_allclose

H = 5e-4  # s, the scenario's communication step
DATA = Path(__file__).parents[1] / "data" / "elcentro-1940"


def _run(path, stop, **parameters):
    return simulate_fmu(str(path), stop_time=stop, step_size=H, output_interval=H,
                        start_values=parameters)


def test_outputs_are_mutual_derivatives(built_fmus):
    r = _run(built_fmus["Reference"], 2.0, fade=0.2)
    for lower, upper in (("pose_ref[1]", "vel_ref[1]"), ("vel_ref[1]", "acc_ref[1]"),
                         ("acc_ref[1]", "jerk_ref[1]")):
        # trapezoidal integral of the derivative reproduces the signal; the trapezoid error
        # h^2/12 * max|f''| stays below 1e-4 of the signal's range at this step and band
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (r[upper][1:] + r[upper][:-1]) * H)])
        scale = np.ptp(r[lower])
        assert_allclose(r[lower] - r[lower][0], integral, atol=1e-4 * scale)


def test_random_rms_over_the_run_matches_the_parameter(built_fmus):
    # with duration = the run length the signal is scaled so that the RMS measured over the
    # run, fades included, is `rms`: the paper's 0.881 mm reference row, to 1e-3 (the
    # normalisation samples every 2 ms, the run every 0.5 ms: they agree to ~1e-4)
    r = _run(built_fmus["Reference"], 10.0, fade=0.5, duration=10.0, rms=0.881e-3)
    for axis in (1, 2, 3):
        assert np.sqrt(np.mean(r[f"pose_ref[{axis}]"] ** 2)) == pytest.approx(0.881e-3, rel=1e-3)
    for axis in (4, 5, 6):
        assert np.all(r[f"pose_ref[{axis}]"] == 0.0)


def test_sine_by_hand(built_fmus):
    r = _run(built_fmus["Reference"], 1.0, signal="sine", fade=0.0, amplitude=2e-3,
             frequency=3.0, dofs="Z")
    w = 2 * np.pi * 3.0
    assert_allclose(r["pose_ref[3]"], 2e-3 * np.sin(w * r["time"]), atol=1e-12)
    assert_allclose(r["acc_ref[3]"], -2e-3 * w**2 * np.sin(w * r["time"]), atol=1e-9)
    assert np.all(r["pose_ref[1]"] == 0.0)


def test_el_centro_record_plays_with_bounded_stroke(built_fmus):
    record = DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2"
    r = _run(built_fmus["Reference"], 5.0, signal="record", record_x=str(record), duration=0.0,
             scale=0.1)
    peak = np.abs(r["pose_ref[1]"]).max()
    assert 0.0 < peak <= r["peak_stroke[1]"][-1] * (1 + 1e-9)
    assert r["peak_stroke[1]"][-1] < 0.05  # inside the +-50 mm stroke at 10 % scale


def test_state_save_step_restore_step_is_identical(harness):
    fmu = harness("Reference")
    fmu.initialize()
    for k in range(10):
        fmu.step(k * H, H)
    state = fmu.fmu.getFMUstate()
    fmu.step(10 * H, H)
    first = fmu.get("jerk_ref")
    fmu.fmu.setFMUstate(state)
    fmu.step(10 * H, H)
    assert_allclose(fmu.get("jerk_ref"), first, rtol=0, atol=0)
    fmu.fmu.freeFMUstate(state)


def test_a_fresh_instance_restored_from_a_serialized_state_continues_bit_for_bit(harness):
    # the random signal is a table look-up on the step's grid after the first step: an
    # instance that gets the state in another process (a resumed checkpoint) must publish
    # the same values at once and after every later step as the instance that saved it
    first, fresh = harness("Reference", "first"), harness("Reference", "fresh")
    first.initialize(duration=10.0)
    fresh.initialize(duration=10.0)
    for k in range(2000):  # past the 0.5-s fade-in
        first.step(k * H, H)
    state = first.fmu.getFMUstate()
    blob = first.fmu.serializeFMUstate(state)
    first.fmu.freeFMUstate(state)
    restored = fresh.fmu.deSerializeFMUstate(blob)
    fresh.fmu.setFMUstate(restored)
    fresh.fmu.freeFMUstate(restored)
    for k in range(2000, 2010):
        for port in ("pose_ref", "vel_ref", "acc_ref", "jerk_ref"):
            assert np.array_equal(fresh.get(port), first.get(port)), (k, port)
        first.step(k * H, H)
        fresh.step(k * H, H)


@pytest.mark.parametrize(
    "parameters, words",
    [({"f_min": 12.0}, "f_max"), ({"signal": "noise"}, "signal"),
     ({"signal": "record", "record_x": "/nonexistent/x.AT2"}, "x.AT2"),
     ({"scale": -1.0, "signal": "record", "record_x": str(DATA / "RSN6_IMPVALL.I_I-ELC-UP.AT2")},
      "scale")],
    ids=["f_min-above-f_max", "unknown-signal", "missing-record", "negative-scale"])
def test_bad_parameters_are_refused_naming_them(harness, parameters, words):
    fmu = harness("Reference")
    with pytest.raises(InitializationRefused):
        fmu.initialize(**parameters)
    assert any(words in m for m in fmu.errors()), fmu.errors()
