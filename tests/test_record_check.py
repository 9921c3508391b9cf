"""The pre-run record check: what the scenario's record needs, and the refusal line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ehst.runs.record_check import demand_lines, record_check, refusal
from ehst.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_el_centro_at_its_scale_fits_and_says_the_largest_scale():
    demand = record_check(load_scenario(SCENARIOS / "elcentro.toml"))
    assert demand is not None and demand.fits and refusal(demand) is None
    lines = demand_lines(demand)
    assert lines[0].startswith("record at scale 0.3 needs")
    assert [line.split()[0] for line in lines[1:5]] == ["stroke", "velocity", "force", "valve"]
    # 44.8 mm of the 50 mm end stops on y1 at 0.3: stroke sets the largest scale, 0.3 * 50/44.8
    assert "on y1" in lines[1] and "(stroke)" in lines[-1]
    assert demand.largest_scale == pytest.approx(0.3 * 0.05 / demand.demands[0].peak)


def test_too_strong_a_scale_is_refused_naming_the_limit_and_the_scale_that_fits():
    demand = record_check(load_scenario(SCENARIOS / "elcentro.toml", [("reference.scale", 1.0)]))
    line = refusal(demand)
    assert line is not None and "\n" not in line
    assert "of stroke on y1" in line and "50 mm" in line and f"{demand.largest_scale:.4g}" in line


def test_plant_parameters_of_the_scenario_set_the_limits():
    # a longer stroke on the plant lets the same record through
    demand = record_check(load_scenario(SCENARIOS / "elcentro.toml", [
        ("reference.scale", 1.0), ("plant.stroke", 0.2)]))
    assert demand.fits and demand.demands[0].limit == 0.2


def test_no_record_no_check():
    assert record_check(load_scenario(SCENARIOS / "paper_random.toml")) is None


def with_stroke_interlock(tmp_path, max_abs: float, scale: float) -> Path:
    """elcentro.toml at ``scale`` with a stroke interlock on every actuator (m), as
    lab_random.toml has, written into ``tmp_path`` (the record paths made absolute)."""
    text = (SCENARIOS / "elcentro.toml").read_text()
    text = text.replace('"records/', f'"{SCENARIOS.as_posix()}/records/')
    text = text.replace("scale = 0.3,", f"scale = {scale},")
    text += (f'\n[interlocks]\n[[interlocks.limit]]\nvariable = "plant.x_act"\n'
             f"max_abs = {max_abs}\n")
    path = tmp_path / "interlocked.toml"
    path.write_text(text)
    return path


def test_a_stroke_interlock_tighter_than_the_end_stops_sets_the_limit(tmp_path):
    # 0.31 of El Centro needs 46.3 mm on y1: inside the 50 mm end stops, beyond a 45 mm
    # interlock (90 % of the stroke) that would stop the run
    demand = record_check(load_scenario(with_stroke_interlock(tmp_path, 0.045, 0.31)))
    stroke = demand.demands[0]
    assert (stroke.limit, stroke.source) == (0.045, "interlocks.limit[0]")
    assert demand.largest_scale == pytest.approx(0.31 * 0.045 / stroke.peak)
    assert "(stroke, interlocks.limit[0])" in demand_lines(demand)[-1]
    assert "interlock interlocks.limit[0] at +-45 mm" in demand_lines(demand)[1]
    # one looser than the end stops changes nothing
    loose = record_check(load_scenario(with_stroke_interlock(tmp_path, 0.06, 0.31)))
    assert (loose.demands[0].limit, loose.demands[0].source) == (0.05, "")


@pytest.mark.parametrize("command", ["run", "compare"])
def test_run_and_compare_refuse_a_record_the_interlock_would_stop(tmp_path, ehst_cli, command):
    path = with_stroke_interlock(tmp_path, 0.045, 0.31)
    out = tmp_path / "out"
    extra = ["--controllers", "aismc"] if command == "compare" else []
    done = ehst_cli(command, path, "--out", out, *extra)
    assert done.code == 2
    assert done.lines[-1].startswith(
        "ehst: error: the record at scale 0.31 needs 46.3 mm of stroke on y1, beyond the "
        "interlock interlocks.limit[0]'s 45 mm: the largest scale that fits is 0.301"), (
        done.err)
    assert not out.exists()


def test_the_specimen_on_the_table_adds_its_reaction_to_the_force_demand_only():
    scenario = load_scenario(SCENARIOS / "elcentro_specimen.toml")
    loaded, bare = record_check(scenario), record_check(scenario, specimen=False)
    by_name = {d.name: d for d in loaded.demands}
    bare_by_name = {d.name: d for d in bare.demands}
    for name in ("stroke", "velocity"):  # the table's motion is the record's either way
        assert by_name[name] == bare_by_name[name]
    assert np.array_equal(loaded.peak_acceleration, bare.peak_acceleration)
    # 1000 kg at 0.3 of El Centro (0.5-0.8 m/s2 peaks, modes at 3 and 9 Hz amplified ~10x on
    # 2 % damping): hundreds of N on an actuator, well above the solver's rounding
    assert by_name["force"].peak - bare_by_name["force"].peak > 300.0
    assert by_name["valve flow"].limit != bare_by_name["valve flow"].limit  # flow at the load
    line = next(x for x in demand_lines(loaded, bare) if x.split()[0] == "force")
    change = 1e-3 * (by_name["force"].peak - bare_by_name["force"].peak)
    assert line.endswith(f"(specimen included: {change:+.1f} kN)")



@pytest.mark.parametrize("name, included", [("elcentro_specimen", True), ("elcentro", False)],
                         ids=["with-specimen", "without"])
def test_ehst_run_says_when_the_specimen_is_in_the_force_line(tmp_path, ehst_cli, name,
                                                               included):
    done = ehst_cli("run", SCENARIOS / f"{name}.toml", "--set", "simulation.stop_time=0.002",
                    "--out", tmp_path / "out")
    assert done.code == 0, done.err
    force = next(x for x in done.lines if x.split()[1:2] == ["force"])
    assert ("(specimen included: +" in force) is included, force
    assert ("specimen" in done.err) is included


def test_the_specimen_force_is_the_plants_equation_solved_for_the_actuators():
    # J^T f = M q'' - f_ext - Q_g: the peak |f| over the record, computed here from the
    # reference's samples and the specimen's wrench, is the force demand (1e-9: the same sums)
    from ehst.control.nominal import paper_scaling
    from ehst.control.reference import ReferenceSignal
    from ehst.physics.kinematics import PAPER_DECOMPOSITION
    from ehst.physics.parameters import PlantParameters
    from ehst.physics.plant import PlantModel
    from ehst.physics.rigid_body import mass_matrix
    from ehst.physics.specimen import parameters_from_settings
    from ehst.physics.specimen_spectrum import wrench_history
    from ehst.runs.record_check import reference_parameters

    scenario = load_scenario(SCENARIOS / "elcentro_specimen.toml")
    signal = ReferenceSignal(reference_parameters(scenario.component("reference").parameters))
    dt, p = signal.record_step, PlantParameters()
    samples = np.array([signal.at(t)[:3] for t in np.arange(0.0, signal.duration + dt / 2, dt)])
    specimen = parameters_from_settings(scenario.component("specimen").parameters)
    assert sum(specimen.masses) == 1000.0  # kg: the scenario's, not the FMU's default
    wrench = wrench_history(specimen, samples[:, 0], samples[:, 2], dt)
    jac = PAPER_DECOMPOSITION @ np.diag(paper_scaling(p.rotation_scale))
    force = ((samples[:, 2] @ mass_matrix(p).T - wrench) @ np.linalg.pinv(jac.T).T
             + PlantModel(p).static_forces)
    assert record_check(scenario).demands[2].peak == pytest.approx(np.abs(force).max(),
                                                                   rel=1e-9)
