"""Before a run: the parameters of every built-in Specimen checked as its FMU will check them
(:func:`ehst.physics.specimen.parameters_from_settings`), so that a bad one is an input error
(one line, nothing written) instead of a failed run.

:func:`~ehst.cosim.system.resolve_system` asks it of every component, so every command that
resolves a scenario (``run``, ``compare``, ``iterate``, ``sweep``, the exports) refuses a bad
Specimen parameter the same way."""

from __future__ import annotations

from ..physics.parameters import ParameterError
from ..physics.specimen import parameters_from_settings
from ..scenario.errors import Problem

__all__ = ["specimen_problem"]


def specimen_problem(spec, source: str) -> Problem | None:
    """The problem of component ``spec`` if it is a built-in ``Specimen`` whose parameters
    its FMU would refuse (naming the parameter), else None."""
    if (spec.builtin or "").lower() != "specimen":
        return None
    try:
        parameters_from_settings(dict(spec.parameters))
    except ParameterError as error:
        return Problem(source, f"components.{spec.name}", str(error))
    return None
