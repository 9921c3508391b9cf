"""Fixtures for the master tests: the test FMUs of tests/cosim/fmus, built once per session."""

from __future__ import annotations

import pytest
from cosim_testkit import build_test_fmus, write_scenario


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
