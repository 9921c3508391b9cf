"""``ehst report DIR [-o FILE]``: the lab report of an output folder, one self-contained HTML
page (:mod:`ehst.lab_report`); ``--report`` on ``run`` and ``compare`` writes it at the end."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import EXIT_OK


def register(subparsers) -> None:
    """Add ``report`` to an argparse subparsers object."""
    report = subparsers.add_parser(
        "report", help="write the lab report (one self-contained HTML page) of an output "
        "folder", description="Reads the output folder of ehst run, compare, sweep, iterate or "
        "identify "
        "and writes one HTML file holding everything it shows (verdict, scenario, tables, "
        "response spectra, figures, events, provenance): no external resource.")
    report.add_argument("folder", type=Path, metavar="DIR", help="an ehst output folder")
    report.add_argument("-o", "--output", type=Path, default=None, metavar="FILE",
                        help="the HTML file to write (default DIR/report.html)")
    report.set_defaults(handler=report_command)


def add_report_option(parser: argparse.ArgumentParser) -> None:
    """``--report`` (of ``run`` and ``compare``)."""
    parser.add_argument("--report", action="store_true",
                        help="write OUT/report.html, the lab report, at the end")


def report_command(args) -> int:
    """``ehst report DIR``: 0, or 2 (one line, nothing written) if DIR is no ehst output."""
    print(write_folder_report(args.folder, args.output))
    return EXIT_OK


def write_folder_report(folder: Path, output: Path | None = None) -> Path:
    """Write the report of ``folder``; its path (NotAnOutputFolder if there is none)."""
    from ..lab_report import write_report

    return write_report(folder, output)


def report_after_run(folder: Path) -> None:
    """``--report``: write the report of ``folder`` and print its path on stderr."""
    print(write_folder_report(folder), file=sys.stderr)
