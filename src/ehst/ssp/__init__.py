"""SSP 1.0 (System Structure and Parameterization): export scenarios, run SSPs made elsewhere.

``export_ssp(scenario, "system.ssp")`` writes an archive any SSP tool opens (OMSimulator,
libcosim); ``load_ssp_scenario("system.ssp")`` reads one (ours or another tool's) into the same
:class:`~ehst.scenario.model.Scenario` the TOML loader returns; ``ehst.runs.loading.load_any``
reads either.
"""

from .export import SspExportError, export_ssp
from .importer import SSP_SUFFIXES, is_ssp_path, load_ssp_scenario

__all__ = ["SSP_SUFFIXES", "SspExportError", "export_ssp", "is_ssp_path", "load_ssp_scenario"]
