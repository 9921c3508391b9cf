"""Loading any scenario ehst runs: a TOML file (:mod:`ehst.cosim.loader`) or an SSP archive /
system description (:mod:`ehst.ssp.importer`); both give the same
:class:`~ehst.cosim.model.Scenario`."""

from __future__ import annotations

from .cosim.loader import load_scenario
from .cosim.model import Scenario
from .ssp.importer import is_ssp_path, load_system

__all__ = ["load_any"]


def load_any(path, overrides=(), swaps=()) -> Scenario:
    """The scenario of ``path``: :func:`~ehst.ssp.importer.load_system` for an ``.ssp`` or
    ``.ssd`` file, else :func:`~ehst.cosim.loader.load_scenario` (TOML); ``overrides`` and
    ``swaps`` as ``--set`` and ``--swap``. Raises ScenarioError with every problem found."""
    if is_ssp_path(path):
        return load_system(path, overrides, swaps)
    return load_scenario(path, overrides, swaps)
