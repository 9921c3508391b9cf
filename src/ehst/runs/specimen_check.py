"""Before a run: the parameters of every built-in Specimen checked as its FMU will check them,
so that a bad one is an input error (one line, nothing written) instead of a failed run.

:func:`~ehst.runs.loading.load_any` runs the check on every scenario it loads, so every
command that loads a scenario (``run``, ``compare``, ``iterate``, ``sweep``, the exports)
refuses a bad Specimen parameter the same way."""

from __future__ import annotations

from ..physics.parameters import ParameterError
from ..physics.specimen import parameters_from_settings
from ..scenario.errors import Problem, ScenarioError


class SpecimenParameterError(ScenarioError):
    """A built-in Specimen's parameter the FMU would refuse (the message names it)."""


def check_specimens(scenario) -> None:
    """SpecimenParameterError naming the component and the parameter, for the first built-in
    ``Specimen`` component of ``scenario`` whose parameters its FMU would refuse."""
    for spec in scenario.components:
        if (spec.builtin or "").lower() != "specimen":
            continue
        try:
            parameters_from_settings(dict(spec.parameters))
        except ParameterError as error:
            raise SpecimenParameterError([Problem(str(scenario.source),
                                                  f"components.{spec.name}",
                                                  str(error))]) from None
