"""The analysis code the report shares with ``ehst run`` and ``ehst compare``: the paper's
tables and the response-spectrum figures (the only module of the report importing it)."""

from __future__ import annotations

from ..analysis.paper_tables import paper_tables
from ..analysis.plots import spectrum_figures

__all__ = ["paper_tables", "spectrum_figures"]
