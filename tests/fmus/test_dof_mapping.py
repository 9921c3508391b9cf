"""DofMapping standalone under fmpy: Eq. 6 synthesis and Eq. 7 decomposition, feedthrough."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmu_harness import FMICallException, InitializationRefused
from numpy.testing import assert_allclose

R = 0.32  # m, lever arm: half the 0.64 m hinge spacing

# Eq. 5 written out by hand: DOF i (X Y Z Rx Ry Rz) from actuators x1 x2 y1 y2 z1 z2 z3 z4,
# rotations divided by the lever arm to get rad
SYNTHESIS = np.array([
    [0.5, 0.5, 0, 0, 0, 0, 0, 0],
    [0, 0, 0.5, 0.5, 0, 0, 0, 0],
    [0, 0, 0, 0, 0.25, 0.25, 0.25, 0.25],
    [0, 0, 0, 0, 0.25 / R, -0.25 / R, -0.25 / R, 0.25 / R],
    [0, 0, 0, 0, -0.25 / R, -0.25 / R, 0.25 / R, 0.25 / R],
    [0.25 / R, -0.25 / R, 0.25 / R, -0.25 / R, 0, 0, 0, 0],
])
# Eq. 7 written out by hand: x1 = X + Rz, x2 = X - Rz, y1 = Y + Rz, y2 = Y - Rz,
# z1 = Z + Rx - Ry, z2 = Z - Rx - Ry, z3 = Z - Rx + Ry, z4 = Z + Rx + Ry
DECOMPOSITION = np.array([
    [1, 0, 0, 0, 0, 1],
    [1, 0, 0, 0, 0, -1],
    [0, 1, 0, 0, 0, 1],
    [0, 1, 0, 0, 0, -1],
    [0, 0, 1, 1, -1, 0],
    [0, 0, 1, -1, -1, 0],
    [0, 0, 1, -1, 1, 0],
    [0, 0, 1, 1, 1, 0],
], dtype=float)
# the redundancy residual written out by hand: scissor x1 - x2 - y1 + y2, twist z1 - z2 + z3 - z4
RESIDUAL = np.array([[1, -1, -1, 1, 0, 0, 0, 0], [0, 0, 0, 0, 1, -1, 1, -1]], dtype=float)
RESIDUALS = (("stroke_residual", "x_act"), ("velocity_residual", "v_act"),
             ("acceleration_residual", "a_act"))


def test_synthesis_by_hand_without_a_step(harness):
    fmu = harness("DofMapping")
    fmu.initialize()
    x = np.array([1.0, 3.0, 2.0, -2.0, 1.0, 2.0, 3.0, 4.0]) * 1e-3
    fmu.set("x_act", x)
    # Eq. 5 written out by hand; rotations divided by the lever arm to get rad
    expected = [
        0.5 * (x[0] + x[1]),
        0.5 * (x[2] + x[3]),
        0.25 * (x[4] + x[5] + x[6] + x[7]),
        0.25 * (x[4] - x[5] - x[6] + x[7]) / R,
        0.25 * (-x[4] - x[5] + x[6] + x[7]) / R,
        0.25 * (x[0] - x[1] + x[2] - x[3]) / R,
    ]
    # read before any doStep: direct feedthrough, no communication-step delay
    assert_allclose(fmu.get("pose"), expected, rtol=1e-12, atol=1e-15)


def test_decomposition_by_hand(harness):
    fmu = harness("DofMapping")
    fmu.initialize()
    fmu.set("u_dof", [1.0, 2.0, 3.0, 0.5, 0.25, 0.125])
    fmu.step(0.0, 5e-4)
    # rows of Eq. 7: x1 = X + Rz, x2 = X - Rz, y1 = Y + Rz, y2 = Y - Rz, z1 = Z + Rx - Ry, ...
    expected = [1.125, 0.875, 2.125, 1.875, 3.25, 2.25, 2.75, 3.75]
    assert_allclose(fmu.get("u_act"), expected, rtol=1e-12)


def test_dependencies_are_exactly_the_nonzero_pattern(built_fmus):
    md = read_model_description(str(built_fmus["DofMapping"]))
    deps = {o.variable.name: sorted(d.name for d in o.dependencies) for o in md.outputs}
    expected = {}
    for output, source in (("pose", "x_act"), ("vel", "v_act"), ("acc", "a_act")):
        for i, row in enumerate(SYNTHESIS):
            expected[f"{output}[{i + 1}]"] = sorted(f"{source}[{j + 1}]"
                                                    for j in np.flatnonzero(row))
    for i, row in enumerate(DECOMPOSITION):
        expected[f"u_act[{i + 1}]"] = sorted([f"u_dof[{j + 1}]" for j in np.flatnonzero(row)]
                                             + [f"u_internal[{i + 1}]"])
    for output, source in RESIDUALS:
        for i, row in enumerate(RESIDUAL):
            expected[f"{output}[{i + 1}]"] = sorted(f"{source}[{j + 1}]"
                                                    for j in np.flatnonzero(row))
    assert len(expected) == 32 and deps == expected
    units = {v.name: v.unit for v in md.modelVariables}
    assert [units[f"{o}[2]"] for o, _ in RESIDUALS] == ["m", "m/s", "m/s2"]


def test_every_output_is_the_hand_written_matrix_product(harness):
    fmu = harness("DofMapping")
    fmu.initialize()
    rng = np.random.default_rng(5)
    inputs = {port: rng.uniform(-1e-2, 1e-2, 8) for port in ("x_act", "v_act", "a_act")}
    u_dof = rng.uniform(-1.0, 1.0, 6)
    for port, values in inputs.items():
        fmu.set(port, values)
    fmu.set("u_dof", u_dof)
    # before any doStep (direct feedthrough); rtol 1e-12: a few roundings per element
    for output, source in (("pose", "x_act"), ("vel", "v_act"), ("acc", "a_act")):
        assert_allclose(fmu.get(output), SYNTHESIS @ inputs[source], rtol=1e-12, atol=1e-15)
    assert_allclose(fmu.get("u_act"), DECOMPOSITION @ u_dof, rtol=1e-12, atol=1e-15)
    for output, source in RESIDUALS:
        assert_allclose(fmu.get(output), RESIDUAL @ inputs[source], rtol=1e-12, atol=1e-17)


def test_rigid_strokes_give_zero_residual_and_one_offset_channel_reads_its_offset(harness):
    fmu = harness("DofMapping")
    fmu.initialize()
    strokes = DECOMPOSITION @ np.array([1e-3, -2e-3, 5e-4, 1e-4, -2e-4, 3e-4])
    fmu.set("x_act", strokes)
    assert np.abs(fmu.get("stroke_residual")).max() <= 1e-18  # rounding of +-1 sums
    for channel in range(8):
        faulty = strokes.copy()
        faulty[channel] += 2.0 ** -12  # exact in binary: the residual is the offset
        fmu.set("x_act", faulty)
        assert_allclose(fmu.get("stroke_residual"), RESIDUAL[:, channel] * 2.0 ** -12,
                        rtol=0, atol=1e-18)


def test_nan_input_rejects_the_step_with_a_message(harness):
    fmu = harness("DofMapping")
    fmu.initialize()
    fmu.set("v_act", [0, 0, float("nan"), 0, 0, 0, 0, 0])
    with pytest.raises(FMICallException, match="discard"):
        fmu.step(0.0, 5e-4)
    assert any("v_act[3]" in m and "finite" in m for m in fmu.errors())


def test_huge_finite_inputs_are_accepted(harness):
    # the finite check's fast path (v . v) overflows to inf here; the exact test must accept
    fmu = harness("DofMapping")
    fmu.initialize()
    fmu.set("x_act", [1e200, 1e200, 0, 0, 0, 0, 0, 0])
    fmu.step(0.0, 5e-4)  # raises FMICallException on a rejected step
    assert fmu.errors() == []
    assert np.isfinite(fmu.get("pose")).all() and fmu.get("pose")[0] != 0.0


def test_out_of_range_parameter_is_refused_naming_it(harness):
    fmu = harness("DofMapping")
    with pytest.raises(InitializationRefused, match="hinge_spacing.*out of range"):
        fmu.initialize(hinge_spacing=-1.0)
    # a host that ignores the logged error still cannot run it: every step is rejected
    with pytest.raises(FMICallException, match="discard"):
        fmu.step(0.0, 5e-4)
    assert "hinge_spacing" in fmu.errors()[-1]


def test_state_save_step_restore_step_is_identical(harness):
    fmu = harness("DofMapping")
    fmu.initialize()
    fmu.set("x_act", np.linspace(-1e-3, 1e-3, 8))
    fmu.step(0.0, 5e-4)
    state = fmu.fmu.getFMUstate()
    first = fmu.get("pose")
    fmu.set("x_act", np.zeros(8))
    fmu.step(5e-4, 5e-4)
    assert np.all(fmu.get("pose") == 0)
    fmu.fmu.setFMUstate(state)
    assert_allclose(fmu.get("pose"), first, rtol=0, atol=0)  # the saved inputs are back
    fmu.step(5e-4, 5e-4)  # the step after the restore, on those inputs
    assert_allclose(fmu.get("pose"), first, rtol=0, atol=0)
    assert fmu.errors() == []
    fmu.fmu.freeFMUstate(state)


def test_internal_currents_are_added_to_the_decomposition(harness):
    fmu = harness("DofMapping")
    fmu.initialize()
    fmu.set("u_dof", [1.0, 2.0, 3.0, 0.5, 0.25, 0.125])
    twist = np.array([0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 1.0, -1.0]) * 1e-5
    fmu.set("u_internal", twist)
    expected = np.array([1.125, 0.875, 2.125, 1.875, 3.25, 2.25, 2.75, 3.75]) + twist
    assert_allclose(fmu.get("u_act"), expected, rtol=1e-12)  # feedthrough, before a step


def test_each_read_computes_its_own_product_from_the_inputs_written_last(harness):
    """The synthesis, the decomposition and the residuals are computed separately (each read
    computes only its group), so a write must make stale exactly the groups that read it:
    the writes and reads interleave as in a loop step, and every value read is the hand
    matrices' product of the inputs written last (a write that left its group fresh would
    give the previous step's value)."""
    fmu = harness("DofMapping")
    fmu.initialize()
    rng = np.random.default_rng(7)
    for _ in range(3):
        x, v, a = (rng.uniform(-1e-3, 1e-3, 8) for _ in range(3))
        for name, value in (("x_act", x), ("v_act", v), ("a_act", a)):
            fmu.set(name, value)
        for name, reading in (("pose", x), ("vel", v), ("acc", a)):
            assert_allclose(fmu.get(name), SYNTHESIS @ reading, rtol=1e-12, atol=1e-18)
        u = rng.uniform(-1.0, 1.0, 6)
        fmu.set("u_dof", u)
        assert_allclose(fmu.get("u_act"), DECOMPOSITION @ u, rtol=1e-12, atol=1e-15)
        for name, reading in RESIDUALS:  # read last: after the other groups' writes
            assert_allclose(fmu.get(name), RESIDUAL @ {"x_act": x, "v_act": v,
                                                       "a_act": a}[reading],
                            rtol=1e-12, atol=1e-18)
        fmu.step(0.0, 5e-4)
    assert fmu.errors() == []
