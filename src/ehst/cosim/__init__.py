"""Fixed-step FMI 2.0 co-simulation master (on fmpy) and TOML scenarios.

Typical use::

    from ehst.cosim import load_scenario, resolve_system, simulate
    system = resolve_system(load_scenario("scenarios/paper_random.toml"))
    result = simulate(system, csv_path=Path("out/results.csv"))
    result.raise_for_failure()

Modules: ``model`` (frozen scenario objects), ``loader`` (TOML -> model), ``overrides``
(``--set``/``--swap``), ``scenario_limits`` (size limits of a scenario), ``interface`` (model
description -> ports), ``system`` (checks against the FMUs), ``graph`` and ``plan``
(evaluation order, algebraic loops, the value buffer), ``instance`` (one loaded FMU),
``master`` (a run: :func:`simulate`), ``stepping`` (initialization and the step loops),
``result`` (:class:`RunResult`, :class:`RunFailure`), ``interlocks`` (trips), ``stopping``
(signals), ``checkpoint`` and ``checkpoint_taker`` (checkpoint/resume), ``recorder`` (CSV and
row spool), ``spool`` (recorded rows on disk, read lazily), ``metrics``, ``report``, ``plots``,
``errors``.
"""

from .errors import AlgebraicLoopError, CosimError, Problem, ScenarioError, SimulationError
from .interface import FmuInterface, FmuLoadError
from .loader import load_scenario, parse_override, parse_swap
from .master import LogMessage, RunFailure, RunResult, plan_order, simulate
from .model import Scenario
from .system import System, resolve_system

__all__ = [
    "AlgebraicLoopError", "CosimError", "FmuInterface", "FmuLoadError", "LogMessage",
    "Problem", "RunFailure", "RunResult", "Scenario", "ScenarioError", "SimulationError",
    "System", "load_scenario", "parse_override", "parse_swap", "plan_order", "resolve_system",
    "simulate",
]
