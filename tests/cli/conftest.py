"""Fixtures for the CLI tests: the master's test FMUs (tests/cosim/fmus), built once."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cosim"))

from cosim_testkit import build_test_fmus, write_scenario  # noqa: E402


@pytest.fixture(scope="session")
def cli_fmus(tmp_path_factory):
    """Model name -> path of each test FMU (shared with tests/cosim within one session)."""
    return build_test_fmus(tmp_path_factory.getbasetemp())


@pytest.fixture
def cli_scenario(tmp_path, cli_fmus):
    """Factory: cli_scenario(toml_text, name) -> path of the written scenario."""
    def make(text, name="scenario.toml"):
        return write_scenario(tmp_path, text, cli_fmus, name)

    return make
