"""The workflow end to end through the CLI: ``ehst run`` of a lab's random test on an
off-nominal table (scenarios/lab_identify.toml: the Sensor's noise and quantisation, AISMC
with latency), ``ehst identify`` from the paper's table (scenarios/elcentro.toml's plant),
``--validate`` on a held-out El Centro run of the same table, ``ehst iterate`` of El Centro
on the identified scenario."""

from __future__ import annotations

import json

import pytest

#: the "real" table of scenarios/lab_identify.toml
REAL = {"bulk_modulus": 6.3e8, "payload_mass": 1100.0, "viscous_damping": 2600.0,
        "coulomb_friction": 195.0, "stribeck_friction": 130.0, "rated_flow": 0.006,
        "leakage_coefficient": 3e-12, "dead_zone": 0.008}
#: the same as tests of the in-process records (test_identify_estimates.REFINED): this
#: record's pressures are noise-free, its strokes and accelerations the Sensor's
TOLERANCE = {name: (0.10 if "friction" in name or name == "viscous_damping" else 0.01)
             for name in REAL}


@pytest.mark.slow
@pytest.mark.subprocess
def test_record_identify_validate(tmp_path, ehst_cli):
    lab, held_out, out = tmp_path / "lab", tmp_path / "elcentro", tmp_path / "identified"
    done = ehst_cli("run", "scenarios/lab_identify.toml", "--out", lab,
                    "--set", "simulation.stop_time=2.0", subprocess=True, timeout=600)
    assert done.code == 0, done.err
    real = [f"plant.{name}={value!r}" for name, value in REAL.items()]
    recorded = '["plant.i_valve","plant.i_offset","plant.x_act","plant.a_act","plant.p_load"]'
    done = ehst_cli("run", "scenarios/elcentro.toml", "--out", held_out,
                    "--set", "simulation.stop_time=4.0", "--set", f"record.variables={recorded}",
                    *[arg for item in real for arg in ("--set", item)],
                    subprocess=True, timeout=600)
    assert done.code == 0, done.err
    done = ehst_cli("identify", lab / "results.csv", "--scenario",
                    "scenarios/elcentro.toml", "--columns",
                    "x_act=sensor.x_meas,a_act=sensor.a_meas", "--validate",
                    held_out / "results.csv", "--out", out)
    assert done.code == 0, done.err
    result = json.loads((out / "identification.json").read_text())
    errors = {n: e["estimate"] / REAL[n] - 1.0 for n, e in result["parameters"].items()}
    assert {n: e for n, e in errors.items() if not abs(e) <= TOLERANCE[n]} == {}
    # the acceptance: the identified table predicts the held-out test's strokes, pressures
    # and accelerations with at most a third of the initial (paper's) table's error
    validation = result["validation"]
    for signal in ("x_act", "p_load", "a_act"):
        assert validation["identified"][signal] <= validation["initial"][signal] / 3.0
    # the identified scenario is El Centro's on the identified table: iterate rehearses it
    done = ehst_cli("iterate", out / "scenario.toml", "--iterations", "1", "--out",
                    tmp_path / "rehearsal", "--set", "simulation.stop_time=2.0",
                    "--set", "reference.duration=2.0", subprocess=True, timeout=600)
    assert done.code == 0, done.err
    assert json.loads((tmp_path / "rehearsal" / "iteration.json").read_text())["iterations"]
