"""Fixtures for FMU tests: every FMU built once per session, and an fmpy harness."""

from __future__ import annotations

import pytest
from fmu_harness import FmuHarness

from ehst.fmi.build import build_all


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory):
    """Model name -> path of every FMU of fmus/, built once into a temporary folder."""
    out = tmp_path_factory.mktemp("fmus")
    return {path.stem: path for path in build_all(out)}


@pytest.fixture
def harness(built_fmus):
    """Factory: harness("DofMapping") -> a fresh instance, freed after the test."""
    made = []

    def make(model, instance_name="instance"):
        h = FmuHarness(built_fmus[model], instance_name)
        made.append(h)
        return h

    yield make
    for h in made:
        h.close()
