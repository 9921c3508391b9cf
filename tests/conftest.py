"""Session-wide test settings."""

from __future__ import annotations

import os
import sys

import pytest

_EXIT_STATUS = {"status": 0}


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS["status"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Leave without interpreter teardown, keeping pytest's exit status.

    A test session loads and frees hundreds of PythonFMU shared libraries in one process.
    Rarely (about 1 session in 10, measured), pythonfmu 0.7's native teardown at interpreter
    exit then aborts with "corrupted double-linked list" after every test has passed and the
    summary is printed, turning a green run red. Every result is final here, so skip that
    teardown. Set EHST_TEST_NORMAL_EXIT=1 to exit normally (to investigate the native bug).
    """
    if os.environ.get("EHST_TEST_NORMAL_EXIT") == "1":
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS["status"])
