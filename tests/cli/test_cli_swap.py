"""``--swap`` as a user meets it: a controller built with plain pythonfmu (no units, no
acc_ref/jerk_ref/acc inputs, none of the ehst controllers' parameters) swaps into the paper
scenario with warnings only; a controller lacking the scenario's controller parameters runs
without them; lists of names in errors are cut to the closest few."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PD_SCRIPT = Path(__file__).resolve().parent / "plain_fmus" / "cli_plain_pd.py"


@pytest.fixture(scope="module")
def pd_controller(tmp_path_factory) -> Path:
    """PdController.fmu, built by plain pythonfmu (not by ehst)."""
    from plain_fmu import build_plain_fmu

    return build_plain_fmu(PD_SCRIPT, tmp_path_factory.mktemp("plain_pd"))


def test_a_plain_pythonfmu_controller_swaps_into_the_paper_scenario(tmp_path, pd_controller,
                                                                   ehst_cli):
    out = tmp_path / "pd"
    done = ehst_cli("run", ROOT / "scenarios" / "paper_random.toml", "--swap",
                    f"controller={pd_controller}", "--set", "simulation.stop_time=0.25",
                    "--out", out)
    assert done.code == 0, done.err
    assert done.lines == [
        "ehst: warning: controller: the swapped-in FMU has no input(s) acc_ref, jerk_ref, "
        "acc: their connections are dropped",
        "ehst: warning: controller: PdController ('PdController.fmu') declares no unit on 5 "
        "connected port(s) (pose_ref, vel_ref, pose, vel, u_dof): taken as the connected "
        "ends' units"]
    assert json.loads((out / "run.json").read_text())["status"] == "completed"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["pose"]["X"]["rms"] > 0.0  # the controller drives the table


def test_a_declared_different_unit_stays_an_error(tmp_path, ehst_cli):
    text = (ROOT / "scenarios" / "paper_random.toml").read_text()
    text = text.replace('from = "mapping.vel"\nto = "controller.vel"',
                        'from = "mapping.acc"\nto = "controller.vel"')
    text = text.replace('from = "mapping.acc"\nto = "controller.acc"',
                        'from = "mapping.vel"\nto = "controller.acc"')
    path = tmp_path / "crossed.toml"
    path.write_text(text)
    done = ehst_cli("run", path, "--out", tmp_path / "out")
    assert done.code == 2
    assert any("unit mismatch element 1: 'mapping.acc' is in m/s2, 'controller.vel' expects "
               "m/s" in line for line in done.lines), done.err
    assert not (tmp_path / "out").exists()


def test_a_controller_without_the_scenarios_parameters_runs_without_them(tmp_path, ehst_cli):
    # AISMC's record set-up plus two sliding-mode gains: ThreeState has the set-up's three
    # compensation settings (they apply), not the gains (dropped, with one warning)
    text = (ROOT / "scenarios" / "elcentro.toml").read_text().replace(
        "friction_compensation = true }", "friction_compensation = true, k0 = 80.0, c1 = 90.0 }")
    path = tmp_path / "elcentro_gains.toml"
    path.write_text(text)
    (tmp_path / "records").symlink_to(ROOT / "scenarios" / "records")  # its paths' base
    out = tmp_path / "three_state"
    done = ehst_cli("run", path, "--swap", "controller=ThreeState", "--set",
                    "simulation.stop_time=0.01", "--out", out)
    assert done.code == 0, done.err
    warnings = [line for line in done.lines if "warning" in line]
    assert warnings == ["ehst: warning: controller: the swapped-in FMU declares no "
                        "parameter(s) c1, k0: not applied"]
    # the carried dead-zone inverse acts: at t = 0 (reference and table at rest) ThreeState's
    # command is the plant's holding current (its static opening past the dead band), which
    # the paper's law, commanding nothing at rest, would not give (to 1e-12 A: the CSV's
    # 15 digits on currents of 5.7e-5 A)
    import numpy as np

    from ehst.physics.kinematics import PAPER_SYNTHESIS
    from ehst.physics.parameters import PlantParameters
    from ehst.physics.plant import PlantModel

    rows = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    first = np.array([rows[f"controlleru_dof{i}"][0] for i in range(1, 7)])
    held = PAPER_SYNTHESIS @ PlantModel(PlantParameters()).holding_current()
    assert abs(held[2]) > 1e-5
    np.testing.assert_allclose(first, held, rtol=0, atol=1e-12)


def test_sweep_swaps_as_run_does(tmp_path, ehst_cli):
    # the same swap under ehst sweep: the same warning, once, and the runs go without the
    # gains ThreeState lacks (before the run service the sweep loaded them as they were and
    # every run failed on the unknown parameters)
    text = (ROOT / "scenarios" / "elcentro.toml").read_text().replace(
        "friction_compensation = true }", "friction_compensation = true, k0 = 80.0, c1 = 90.0 }")
    path = tmp_path / "elcentro_gains.toml"
    path.write_text(text)
    (tmp_path / "records").symlink_to(ROOT / "scenarios" / "records")
    done = ehst_cli("sweep", path, "--swap", "controller=ThreeState", "--param",
                    "plant.payload_mass=900,1000", "--set", "simulation.stop_time=0.01",
                    "--workers", "0", "--out", tmp_path / "sweep")
    assert done.code == 0, done.err
    warnings = [line for line in done.lines if "warning" in line]
    assert warnings == ["ehst: warning: controller: the swapped-in FMU declares no "
                        "parameter(s) c1, k0: not applied"]
    rows = json.loads((tmp_path / "sweep" / "sweep.json").read_text())["runs"]
    assert [row["status"] for row in rows] == ["completed", "completed"]
