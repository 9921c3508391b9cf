"""Parameter sweeps and Monte Carlo studies of a scenario on Dask (``ehst sweep``).

Typical use::

    from ehst.sweep import sweep
    table = sweep("scenarios/robustness.toml", "out/mass",
                  params=["plant.payload_mass=500,1000,1500"], workers=2)
    table.column("pose_error.X.rms")

Modules: ``spec`` (options, distributions, the run table), ``runner`` (one run in a worker),
``engine`` (Dask, skipping finished runs), ``table`` (sweep.csv / sweep.json),
``robustness`` (the robustness study's plot and table).
"""

import sys as _sys
import types as _types

from .engine import check_runs, sweep
from .spec import Distribution, RunSpec, SweepError, parse_distribution, run_table
from .table import SweepTable, read_csv

__all__ = ["Distribution", "RunSpec", "SweepError", "SweepTable", "check_runs",
           "parse_distribution", "read_csv", "run_table", "sweep"]


class _CallableModule(_types.ModuleType):
    """Lets ``ehst.sweep(...)`` (after ``import ehst.sweep``) call :func:`sweep` while
    ``ehst.sweep`` stays this package."""

    def __call__(self, *args, **kwargs):
        return sweep(*args, **kwargs)


_sys.modules[__name__].__class__ = _CallableModule
