"""Rendering a :class:`~.model.LabReport` into one self-contained HTML page with the jinja2
templates shipped in ``ehst/lab_report/templates`` (styles inline, figures as data URIs)."""

from __future__ import annotations

from datetime import datetime, timezone

import jinja2

from .model import LabReport

TEMPLATE = "report.html.j2"


def _environment() -> jinja2.Environment:
    environment = jinja2.Environment(
        loader=jinja2.PackageLoader("ehst.lab_report", "templates"),
        autoescape=True, undefined=jinja2.StrictUndefined, trim_blocks=True,
        lstrip_blocks=True, keep_trailing_newline=True)
    environment.globals["verdict_class"] = _verdict_class
    return environment


def render_html(report: LabReport, made_at: str | None = None) -> str:
    """The page of ``report``; ``made_at`` (default now, UTC) is printed in its header."""
    from .. import __version__

    if made_at is None:
        made_at = datetime.now(timezone.utc).replace(microsecond=0).isoformat()
    return _environment().get_template(TEMPLATE).render(
        report=report, version=__version__, made_at=made_at)


def _verdict_class(cell: str) -> str:
    """`` pass`` / `` fail`` for a table cell that is a verdict, else ''."""
    return " pass" if cell == "pass" else " fail" if cell == "FAIL" else ""
