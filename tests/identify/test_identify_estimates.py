"""Estimates from recorded tests of plants with known, non-default parameters.

Tolerances (relative). The closed-form start: bulk modulus (as V/beta) and flow gain 5 %,
payload mass 3 %, friction 15 % (Stribeck 30 %), leakage and dead band 10 %: the issue's
aims (measured on these records: 0.2 % on V/beta and mass, 1.8 % on the flow gain, 2.4 %
on the dead band, friction 0.1-12 %, Stribeck 3-22 %). The refined estimates: 1 % on the hydraulic
parameters and the mass, 10 % on friction, against worst errors measured on the three
plants of 0.09 % and 2.7 % (benchmarks/identify_accuracy.py), the friction's margin for the
seeds' scatter: tight enough that a record whose current is one sample out of step with the
readings fails (measured: V/beta -1.7 %, Coulomb +5 %). A wrong sign,
a dropped term or a unit slip in the fit moves an estimate by far more (the mutations in
docs/identification.md).
"""

from __future__ import annotations

import numpy as np
import pytest
from identify_kit import recorded_test

from ehst.identify.closed_form import flow_fit, motion_fit
from ehst.identify.data import RecordedTest
from ehst.identify.identification import identify
from ehst.identify.parameters import DEFAULT_PARAMETERS
from ehst.identify.signals import derivative, pose_from_strokes
from ehst.physics.parameters import LITRE_PER_MIN, PlantParameters

NOMINAL_FLOW = 400.0 * LITRE_PER_MIN
#: three plants: lab_random.toml's (plus a weaker valve, more leakage, a wider dead band),
#: a stiff light one and a soft heavy one
PLANTS = {
    "lab": dict(bulk_modulus=6.3e8, payload_mass=1100.0, viscous_damping=2600.0,
                coulomb_friction=195.0, stribeck_friction=130.0, rated_flow=0.9 * NOMINAL_FLOW,
                leakage_coefficient=3e-12, dead_zone=0.008),
    "stiff": dict(bulk_modulus=8.5e8, payload_mass=700.0, viscous_damping=1500.0,
                  coulomb_friction=110.0, stribeck_friction=60.0,
                  rated_flow=1.1 * NOMINAL_FLOW, leakage_coefficient=1.2e-12, dead_zone=0.003),
    "soft": dict(bulk_modulus=5.2e8, payload_mass=1600.0, viscous_damping=3200.0,
                 coulomb_friction=260.0, stribeck_friction=160.0,
                 rated_flow=0.95 * NOMINAL_FLOW, leakage_coefficient=4e-12, dead_zone=0.012),
}
#: the stroke loop's gain (A/m) of each plant's test: the stiff plant's oil column rings at 0.02
GAINS = {"lab": 0.02, "stiff": 0.01, "soft": 0.02}
TOLERANCE = {"bulk_modulus": 0.05, "rated_flow": 0.05, "payload_mass": 0.03,
             "viscous_damping": 0.15, "coulomb_friction": 0.15, "stribeck_friction": 0.15,
             "leakage_coefficient": 0.10, "dead_zone": 0.10}
#: the refined estimates' tolerances (the module docstring gives the reasons)
REFINED = {name: (0.10 if "friction" in name or name == "viscous_damping" else 0.01)
           for name in TOLERANCE}
STEP = 5e-4


@pytest.fixture(scope="module", params=list(PLANTS), ids=list(PLANTS))
def plant_record(request):
    truth = PlantParameters(**PLANTS[request.param])
    return truth, recorded_test(truth, duration=4.0, seed=len(request.param),
                                gain=GAINS[request.param])


def _closed_form(record):
    start = PlantParameters()  # the paper's table: the scenario a lab starts from
    velocity = derivative(record["x_act"], STEP)
    flow = flow_fit(record["i_valve"], velocity, record["p_load"],
                    derivative(record["p_load"], STEP), start, STEP)
    motion = motion_fit(pose_from_strokes(record["a_act"], start.rotation_scale), velocity,
                        record["p_load"], None, start)
    return {**flow, **motion}


def _relative_errors(estimates, truth):
    return {n: estimates[n] / getattr(truth, n) - 1.0 for n in TOLERANCE}


def test_closed_form_start_finds_each_plant(plant_record):
    truth, record = plant_record
    errors = _relative_errors(_closed_form(record), truth)
    # the start's Stribeck excess has only the slow passages of the velocity (|v| < v_s)
    # to show in and is the refinement's to find: 30 % for the start (measured: 3-22 %)
    tolerance = {**TOLERANCE, "stribeck_friction": 0.30}
    assert {n: e for n, e in errors.items() if not abs(e) <= tolerance[n]} == {}


def test_closed_form_with_load_cells_finds_the_mass(plant_record):
    truth, record = plant_record
    start = PlantParameters()
    motion = motion_fit(pose_from_strokes(record["a_act"], start.rotation_scale),
                        derivative(record["x_act"], STEP), None, record["f_act"], start)
    assert motion["payload_mass"] == pytest.approx(truth.payload_mass, rel=0.03)


def test_identification_refines_the_start_within_tolerance(plant_record):
    truth, record = plant_record
    test = RecordedTest("lab", record["time"], {k: record[k] for k in
                                                ("i_valve", "x_act", "a_act", "p_load")})
    result = identify(test, PlantParameters(), DEFAULT_PARAMETERS)
    estimates = {n: e["estimate"] for n, e in result["parameters"].items()}
    errors = _relative_errors(estimates, truth)
    assert {n: e for n, e in errors.items() if not abs(e) <= REFINED[n]} == {}
    assert all(e["identified"] for e in result["parameters"].values())
    # the fit reproduces the vertical strokes to a few per cent of their motion (the soft
    # plant's horizontal actuators move only a few um, mostly inside its 1.2 % dead band,
    # and their normalised error is 0.3-0.9 whatever the parameters)
    assert max(result["fit_error"]["x_act"][4:]) < 0.05
    # every interval is finite and narrower than +-25 % (measured: at most +-14 %, the stiff
    # plant's Stribeck excess); they do not always cover the truth (the stiff plant's
    # viscous damping: -2.7 % against +-2.0 %): docs/identification.md
    for entry in result["parameters"].values():
        low, high = entry["interval95"]
        assert 0.0 < high - low < 0.5 * entry["estimate"]


def test_strokes_and_currents_only_leave_the_force_parameters_unidentified():
    truth = PlantParameters(**PLANTS["lab"])
    record = recorded_test(truth, duration=2.0, seed=7)
    test = RecordedTest("strokes", record["time"], {k: record[k] for k in
                                                    ("i_valve", "x_act")})
    result = identify(test, PlantParameters(), DEFAULT_PARAMETERS)
    unidentified = {n for n, e in result["parameters"].items() if not e["identified"]}
    assert unidentified == {"bulk_modulus", "leakage_coefficient", "viscous_damping",
                            "coulomb_friction", "stribeck_friction", "payload_mass"}
    for name in unidentified:
        entry = result["parameters"][name]
        assert entry["estimate"] is None and "p_load" in entry["note"]
    # the flow gain shows in the strokes alone, the windows started from the pressures the
    # motion needs with the initial (unidentified) mass: 5 %, the aim (measured: -4.1 % here,
    # 0.4-4.3 % on four records without pressure: close to what strokes alone give)
    assert result["parameters"]["rated_flow"]["estimate"] == pytest.approx(
        truth.rated_flow, rel=0.05)


def test_load_cells_without_pressure_give_the_mass_from_the_force_balance():
    truth = PlantParameters(**PLANTS["soft"])
    record = recorded_test(truth, duration=2.0, seed=5)
    test = RecordedTest("cells", record["time"], {k: record[k] for k in
                                                  ("i_valve", "x_act", "a_act", "f_act")})
    result = identify(test, PlantParameters(), DEFAULT_PARAMETERS)
    mass = result["parameters"]["payload_mass"]
    # 3 %, the aim (measured: 0.01 %); its interval is the closed form's own; the flow gain
    # from the strokes to the aim's 5 % (measured: -4.3 %)
    assert mass["identified"] and mass["estimate"] == pytest.approx(truth.payload_mass,
                                                                    rel=0.03)
    low, high = mass["interval95"]
    assert 0.0 < high - low < 0.02 * mass["estimate"]
    assert "load cells" in mass["note"]
    assert not result["parameters"]["bulk_modulus"]["identified"]
    assert result["parameters"]["rated_flow"]["estimate"] == pytest.approx(
        truth.rated_flow, rel=0.05)


def test_velocity_derivative_is_exact_on_a_cubic():
    t = np.arange(400) * STEP
    x = (2.0 * t**3 - t)[:, None] * np.ones(8)
    assert np.allclose(derivative(x, STEP), (6.0 * t**2 - 1.0)[:, None], rtol=0, atol=1e-9)
