"""Controller FMUs with latency and delay compensation, standalone under fmpy."""

from __future__ import annotations

import numpy as np
import pytest
from fmu_harness import InitializationRefused

H = 5e-4  # s
ALL = ["Smc", "Asmc", "Ismc", "Aismc", "ThreeState"]


def _inputs(k):
    """A pose reference and measurement that differ at every step (m)."""
    return ([2e-5 * np.sin(0.3 * k), 1e-5 * np.cos(0.2 * k), 0, 0, 0, 0],
            [1e-5 * np.sin(0.25 * k + 1.0), 0, 3e-6 * k * 1e-2, 0, 0, 0])


def _run(fmu, first, steps, change_after_read=False):
    """Set the inputs of each step, read u_dof, step; the u_dof read at each step."""
    out = []
    for k in range(first, first + steps):
        ref, pose = _inputs(k)
        fmu.set("pose_ref", ref)
        fmu.set("pose", pose)
        out.append(fmu.get("u_dof"))
        if change_after_read:  # with no feedthrough this must not change what was read
            fmu.set("pose", [1e-3, 0, 0, 0, 0, 0])
            assert np.array_equal(fmu.get("u_dof"), out[-1])
            fmu.set("pose", pose)
        fmu.step(k * H, H)
    return np.array(out)


@pytest.mark.parametrize("model", ["Aismc", "ThreeState"])
def test_latency_presents_each_output_exactly_so_many_steps_later(harness, model):
    direct, late = harness(model, "direct"), harness(model, "late")
    direct.initialize()
    late.initialize(latency_steps=2)
    u0 = _run(direct, 0, 12)
    u2 = _run(late, 0, 12, change_after_read=True)
    assert np.array_equal(u2[:2], np.zeros((2, 6)))  # nothing computed yet
    assert np.array_equal(u2[2:], u0[:-2])  # bit for bit, two steps later
    assert np.abs(u0).max() > 0


@pytest.mark.parametrize("model", ALL)
def test_rollback_with_a_full_delay_buffer_is_exact(harness, model):
    fmu = harness(model)
    fmu.initialize(latency_steps=3, loop_delay_steps=3)
    _run(fmu, 0, 20)  # buffer and predictor history full
    state = fmu.fmu.getFMUstate()
    first = _run(fmu, 20, 10)
    fmu.fmu.setFMUstate(state)
    again = _run(fmu, 20, 10)
    assert np.array_equal(first, again)
    assert np.abs(first).max() > 0
    # the buffer is part of the state: restoring it must not restart from empty queues
    fresh = harness(model, "fresh")
    fresh.initialize(latency_steps=3, loop_delay_steps=3)
    assert not np.array_equal(_run(fresh, 20, 10), first)
    fmu.fmu.freeFMUstate(state)


def test_loop_delay_estimate_is_an_integer_output_starting_at_loop_delay_steps(harness):
    fmu = harness("Aismc")
    assert fmu.variables["loop_delay_estimate"].type == "Integer"
    assert fmu.variables["loop_delay_estimate"].causality == "output"
    outputs = {u.variable.name for u in fmu.description.outputs}
    assert "loop_delay_estimate" in outputs  # listed in ModelStructure
    fmu.initialize(loop_delay_steps=2)
    assert fmu.fmu.getInteger([fmu.vr["loop_delay_estimate"]]) == [2]


@pytest.mark.parametrize("name, value", [("latency_steps", -1), ("loop_delay_steps", 9),
                                         ("measurement_delay_steps", -2)])
def test_out_of_range_delay_parameters_are_refused_by_name(harness, name, value):
    fmu = harness("Smc")
    # the integer as given, and no unit for a count: "= 9 is out of range: expected an
    # integer in [0, 8]" (not "= 9.0 ... [0, 8] 1")
    with pytest.raises(InitializationRefused,
                       match=rf"'{name}' = {value} is out of range: expected an integer in "
                             rf"\[-?\d+, (\d+|inf)\](;|$)"):
        fmu.initialize(**{name: value})


def test_an_unknown_switching_law_is_refused(harness):
    fmu = harness("Asmc")
    with pytest.raises(InitializationRefused, match="switching.*boundary, sign"):
        fmu.initialize(switching="bang")


@pytest.mark.parametrize("model", ["Aismc", "ThreeState"])
def test_a_read_after_the_step_before_new_inputs_gets_the_steps_command(harness, model):
    # the Jacobi order (step, read, write): the read returns the command computed from the
    # inputs of the step (held, as a sampled-data controller holds it), not the law
    # evaluated again on the state after the step; new inputs then re-evaluate it
    gs, jacobi = harness(model, "gs"), harness(model, "jacobi")
    for fmu in (gs, jacobi):
        fmu.initialize(loop_delay_steps=2)
    read_first = _run(gs, 0, 6)  # set, read, step
    held = []
    for k in range(6):  # set, step, read
        ref, pose = _inputs(k)
        jacobi.set("pose_ref", ref)
        jacobi.set("pose", pose)
        jacobi.step(k * H, H)
        held.append(jacobi.get("u_dof"))
    assert np.array_equal(np.array(held), read_first)
    ref, pose = _inputs(6)
    jacobi.set("pose_ref", ref)
    jacobi.set("pose", pose)
    assert np.array_equal(jacobi.get("u_dof"), _run(gs, 6, 1)[0])
