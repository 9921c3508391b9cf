"""Fixtures for the hostile-input tests: the master's small test FMUs, scenario files."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cosim"))

from cosim_testkit import build_test_fmus, write_scenario  # noqa: E402


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory):
    """Model name -> path of each test FMU (CosimCounter, CosimGain, ...)."""
    return build_test_fmus(tmp_path_factory.getbasetemp())


@pytest.fixture
def scenario_file(tmp_path, test_fmus):
    """Factory: scenario_file(toml_text) -> path of the written scenario."""
    def make(text, name="scenario.toml"):
        return write_scenario(tmp_path, text, test_fmus, name)

    return make


@pytest.fixture
def run_cli(capsys):
    """run_cli(*args) -> (exit code, stderr lines) of the in-process ``ehst`` command."""
    from ehst.cli import main

    def run(*args):
        code = main([str(a) for a in args])
        return code, capsys.readouterr().err.splitlines()

    return run
