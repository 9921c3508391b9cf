"""Fixed-step FMI 2.0 co-simulation master (on fmpy).

Typical use::

    from ehst.cosim import resolve_system, simulate
    from ehst.scenario import load_scenario
    system = resolve_system(load_scenario("scenarios/paper_random.toml"))
    result = simulate(system, csv_path=Path("out/results.csv"))
    result.raise_for_failure()

Modules: ``interface`` (model description -> ports), ``system`` (a scenario checked against
its FMUs), ``loop_delay`` (the loop delay a controller compensates), ``graph`` and ``plan``
(evaluation order, algebraic loops, the value buffer), ``unpacked`` (the unpacked-FMU cache),
``instance`` (one loaded FMU), ``master`` (a run: :func:`simulate`), ``stepping``
(initialization and the step loops), ``result`` (:class:`RunResult`, :class:`RunFailure`),
``interlocks`` and ``trip_hold`` (trips), ``stopping`` (signals), ``checkpoint`` and
``checkpoint_taker`` (checkpoint/resume), ``recorder`` (CSV and row spool), ``spool``
(recorded rows on disk, read lazily), ``errors``.
"""

from .errors import AlgebraicLoopError, CosimError, SimulationError
from .interface import FmuInterface, FmuLoadError
from .master import LogMessage, RunFailure, RunResult, plan_order, simulate
from .system import System, resolve_system

__all__ = [
    "AlgebraicLoopError", "CosimError", "FmuInterface", "FmuLoadError", "LogMessage",
    "RunFailure", "RunResult", "SimulationError", "System", "plan_order", "resolve_system",
    "simulate",
]
