"""Session-wide test settings."""

from __future__ import annotations

import os

import pytest

from ehst.process import exit_without_teardown

_EXIT_STATUS = {"status": 0}


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS["status"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Leave without interpreter teardown, keeping pytest's exit status.

    A test session loads and frees hundreds of PythonFMU shared libraries in one process;
    pythonfmu 0.7's native teardown at interpreter exit then sometimes aborts after every
    test has passed (see ehst.process). Every result is final here, so skip that teardown.
    Set EHST_TEST_NORMAL_EXIT=1 to exit normally (to investigate the native bug).
    """
    if os.environ.get("EHST_TEST_NORMAL_EXIT") == "1":
        return
    exit_without_teardown(_EXIT_STATUS["status"])
