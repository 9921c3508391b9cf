"""Paths and small helpers shared by the interop tests (a module name unique in tests/)."""

from __future__ import annotations

import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper_random.toml"


def write_text(folder: Path, name: str, text: str, fmus: dict) -> Path:
    """Write ``text`` (dedented) to ``folder/name``; ``{CosimGain}`` etc. become the built
    test FMUs' paths."""
    body = textwrap.dedent(text)
    for model, path in fmus.items():
        body = body.replace("{" + model + "}", path.as_posix())
    path = Path(folder) / name
    path.write_text(body, encoding="utf-8")
    return path
