"""The root of every ehst exception: ``except EhstError`` catches any error ehst reports.

Each ehst exception class also keeps its own standard base (``ValueError`` for bad input,
``RuntimeError`` for a failing external tool), so code that catches those goes on working.
"""

from __future__ import annotations


class EhstError(Exception):
    """An error ehst reports with a message that names what was wrong and what was expected."""


def closest_names(name: str, names, shown: int = 5) -> str:
    """``names`` for a message about the unknown ``name``: all of them if at most ``shown``,
    else the ``shown`` closest (``difflib``; in their own order) and how many more there are
    ("(none)" if there are none)."""
    import difflib

    names = list(names)
    if len(names) <= shown:
        return ", ".join(names) or "(none)"
    close = set(difflib.get_close_matches(name, names, n=shown, cutoff=0.0))
    kept = [n for n in names if n in close]
    return f"{', '.join(kept)} (and {len(names) - len(kept)} more)"
