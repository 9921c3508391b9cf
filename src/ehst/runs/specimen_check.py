"""Before a run: the parameters of every built-in Specimen checked as its FMU will check them,
so that a bad one is an input error (one line, nothing written) instead of a failed run."""

from __future__ import annotations

from ..errors import EhstError
from ..physics.parameters import ParameterError
from ..physics.specimen import parameters_from_settings


class SpecimenParameterError(ValueError, EhstError):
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
            raise SpecimenParameterError(f"{scenario.source}: components.{spec.name}: "
                                         f"{error}") from None
