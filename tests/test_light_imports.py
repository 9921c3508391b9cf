"""``import ehst`` and ``import ehst.errors`` load none of the heavy libraries (numba, fmpy,
scipy, dask, matplotlib): a script that only catches ``EhstError`` pays nothing for them. Each
import runs in a fresh interpreter (this one has loaded them all)."""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = ("numba", "fmpy", "scipy", "dask", "matplotlib")


@pytest.mark.subprocess
@pytest.mark.parametrize("module", ["ehst", "ehst.errors"])
def test_the_root_package_loads_no_heavy_library(module):
    code = (f"import sys, {module}; "
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
