"""Fixtures for the interop tests: a fresh build cache, a plain pythonfmu FMU."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="package", autouse=True)
def fmu_cache(tmp_path_factory):
    """Built-in FMUs are built into a fresh cache for these tests (not the user's); child
    processes inherit it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("EHST_FMU_CACHE", str(tmp_path_factory.mktemp("interop_fmu_cache")))
        yield


@pytest.fixture(scope="session")
def plain_fmu(tmp_path_factory):
    """A plain pythonfmu FMU (no units, no dependencies): what ehst validate must flag."""
    from plain_fmu import build_plain_fmu

    script = Path(__file__).resolve().parent / "fmus" / "interop_plain_gain.py"
    return build_plain_fmu(script, tmp_path_factory.mktemp("interop_plain"))
