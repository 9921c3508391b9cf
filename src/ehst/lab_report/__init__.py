"""The lab test report: one self-contained HTML page of an output folder of ``ehst run``,
``compare``, ``sweep`` or ``iterate`` (``ehst report DIR``).

Top first: the verdict banner (every acceptance check), the scenario, the paper's tables,
the response spectra with their band, the figures, warnings and interlock events, and the
provenance of each run. Nothing is fetched when the page is shown: the styles are inline
and every figure is a ``data:`` URI.
"""

from __future__ import annotations

from pathlib import Path

from .build import build_report
from .model import LabReport, NotAnOutputFolder
from .render import render_html

__all__ = ["LabReport", "NotAnOutputFolder", "build_report", "render_html", "write_report"]

REPORT_NAME = "report.html"


def write_report(folder: Path, output: Path | None = None) -> Path:
    """Write the report of ``folder`` to ``output`` (default ``folder/report.html``),
    atomically; return its path. NotAnOutputFolder (nothing written) if ``folder`` holds no
    ehst output."""
    page = render_html(build_report(Path(folder)))
    output = Path(output) if output is not None else Path(folder) / REPORT_NAME
    partial = output.with_name(output.name + ".part")
    partial.write_text(page, encoding="utf-8")
    partial.replace(output)
    return output
