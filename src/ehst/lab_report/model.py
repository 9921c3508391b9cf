"""The lab report as typed data: what :mod:`.reading` finds in an output folder and what the
templates render, top first (verdict, scenario, tables, spectra, figures, events,
provenance)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import EhstError


class NotAnOutputFolder(ValueError, EhstError):
    """The folder holds no ehst output (or an unreadable one): the message says which."""


@dataclass(frozen=True)
class Check:
    """One acceptance check of the verdict banner: ``run`` (label), ``name``, ``passed``
    and one line of ``detail``."""

    run: str
    name: str
    passed: bool
    detail: str


@dataclass(frozen=True)
class HtmlTable:
    """A titled table of text cells; ``align`` per column ("left", "right", "center")."""

    title: str
    header: list[str]
    rows: list[list[str]]
    align: list[str]


@dataclass(frozen=True)
class EmbeddedFigure:
    """A figure as a ``data:`` URI (PNG or SVG) with its caption."""

    caption: str
    data_uri: str


@dataclass(frozen=True)
class Event:
    """A warning or an interlock trip of a run, at ``time`` (s) where known."""

    run: str
    kind: str
    time: float | None
    text: str


@dataclass(frozen=True)
class ScenarioText:
    """The scenario of a run: its file, its text (None when neither run.json nor the file
    has it), where the text came from, and the values given on the command line."""

    path: str
    text: str | None
    text_source: str
    overrides: list[tuple[str, str]]
    loop_delays: list[str]


@dataclass(frozen=True)
class Provenance:
    """What one run was made with, as (name, value) rows, and its FMUs as
    (component, model, SHA-256) rows."""

    run: str
    rows: list[tuple[str, str]]
    fmus: list[tuple[str, str, str]]


@dataclass(frozen=True)
class LabReport:
    """Everything the page shows. ``kind``: "run", "comparison", "sweep" or "iteration"."""

    kind: str
    title: str
    folder: str
    checks: list[Check]
    scenarios: list[ScenarioText] = field(default_factory=list)
    tables: list[HtmlTable] = field(default_factory=list)
    spectra: list[EmbeddedFigure] = field(default_factory=list)
    figures: list[EmbeddedFigure] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    provenance: list[Provenance] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True when there is at least one check and every check passed."""
        return bool(self.checks) and all(check.passed for check in self.checks)
