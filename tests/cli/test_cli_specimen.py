"""A built-in Specimen's bad parameter is refused the same way by every command that loads a
scenario (``runs.loading.load_any`` checks it): one error line, exit 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPECIMEN = ROOT / "scenarios" / "elcentro_specimen.toml"
MESSAGE = ("components.specimen: parameter 'mass_1' = -1.0 kg: expected a finite value > 0")


@pytest.mark.parametrize("command", [
    ["run", "--set", "specimen.mass_1=-1"],
    ["compare", "--controllers", "smc,aismc", "--set", "specimen.mass_1=-1"],
    ["iterate", "--iterations", "2", "--set", "specimen.mass_1=-1"],
    ["sweep", "--workers", "0", "--param", "specimen.mass_1=-1,100"],
], ids=["run", "compare", "iterate", "sweep"])
def test_every_command_refuses_a_bad_specimen_parameter(tmp_path, ehst_cli, command):
    out = tmp_path / "out"
    name, *options = command
    printed = ehst_cli(name, SPECIMEN, *options, "--out", out)
    assert printed.code == 2
    errors = [line for line in printed.err.splitlines() if line.startswith("ehst: error:")]
    assert len(errors) == 1 and MESSAGE in errors[0], printed.err
    assert "Traceback" not in printed.err
    assert printed.out == ""
    # sweep makes (and locks) its --out folder before it checks; it writes nothing there
    assert not out.exists() or not any(out.iterdir())
