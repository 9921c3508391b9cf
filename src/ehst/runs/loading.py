"""Loading any scenario ehst runs: a TOML file (:mod:`ehst.scenario.loader`) or an SSP archive /
system description (:mod:`ehst.ssp.importer`); both give the same
:class:`~ehst.scenario.model.Scenario`."""

from __future__ import annotations

from ..scenario.loader import load_scenario
from ..scenario.model import Scenario
from ..ssp.importer import is_ssp_path, load_ssp_scenario

__all__ = ["load_any"]


def load_any(path, overrides=(), swaps=()) -> Scenario:
    """The scenario of ``path``: :func:`~ehst.ssp.importer.load_ssp_scenario` for an ``.ssp``
    or ``.ssd`` file, else :func:`~ehst.scenario.loader.load_scenario` (TOML); ``overrides``
    and ``swaps`` as ``--set`` and ``--swap``. Raises ScenarioError with every problem found."""
    if is_ssp_path(path):
        return load_ssp_scenario(path, overrides, swaps)
    return load_scenario(path, overrides, swaps)
