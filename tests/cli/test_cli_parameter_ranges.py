"""Parameters with a range the FMU enforces carry it as min/max in the model description,
and the master refuses a value out of it at resolution: one line, exit 2, nothing written,
no FMU instantiated (before, the FMU refused it at initialization: exit 1)."""

from __future__ import annotations

from pathlib import Path

from fmpy import read_model_description

from ehst.fmi.build import builtin_fmu

ROOT = Path(__file__).resolve().parents[2]


def test_the_controller_declares_its_delay_and_sample_time_ranges():
    variables = {v.name: v for v in read_model_description(str(builtin_fmu("Aismc")),
                                                           validate=False).modelVariables}
    # Integer: the state predictor's horizon, 0..8 steps; Real: the sample time, s
    assert (variables["loop_delay_steps"].min, variables["loop_delay_steps"].max) == ("0", "8")
    assert (variables["sample_time"].min, variables["sample_time"].max) == ("1e-06", "1.0")


def test_a_loop_delay_above_the_range_is_refused_at_resolution(tmp_path, ehst_cli):
    out = tmp_path / "out"
    done = ehst_cli("run", ROOT / "scenarios" / "paper_random.toml", "--set",
                    "controller.loop_delay_steps=9", "--out", out)
    assert done.code == 2
    assert done.lines == [
        "ehst: error: --set controller.loop_delay_steps: components.controller.parameters."
        "loop_delay_steps: 'loop_delay_steps' = 9 is out of range: expected an integer in "
        "[0, 8] (the FMU's min/max)"]
    assert not out.exists()


def test_a_real_parameter_below_its_minimum_is_refused(tmp_path, ehst_cli):
    done = ehst_cli("run", ROOT / "scenarios" / "paper_random.toml", "--set",
                    "mapping.hinge_spacing=0.0", "--out", tmp_path / "out")
    assert done.code == 2
    assert len(done.lines) == 1
    assert "'hinge_spacing' = 0.0 is out of range: expected a finite value in [1e-06, 100]" in (
        done.lines[0])
