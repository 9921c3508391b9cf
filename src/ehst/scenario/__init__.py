"""Scenarios: TOML files loaded into frozen typed objects, every problem reported.

Modules: ``model`` (the frozen scenario objects), ``loader`` (TOML -> model), ``sections``
(the checks of ``[simulation]``, ``[metrics]``, ``[interlocks]``, ``[limits]``),
``spectrum_keys`` (the response-spectrum keys of ``[metrics]``), ``overrides``
(``--set``/``--swap``), ``size_limits`` (size bounds on a scenario from an untrusted source),
``errors`` (:class:`Problem`, :class:`ScenarioError`). Nothing here loads an FMU.
"""

from .errors import Problem, ScenarioError
from .loader import load_scenario, parse_override, parse_swap
from .model import Scenario

__all__ = ["Problem", "Scenario", "ScenarioError", "load_scenario", "parse_override",
           "parse_swap"]
