"""The root of every ehst exception: ``except EhstError`` catches any error ehst reports.

Each ehst exception class also keeps its own standard base (``ValueError`` for bad input,
``RuntimeError`` for a failing external tool), so code that catches those goes on working.
"""

from __future__ import annotations


class EhstError(Exception):
    """An error ehst reports with a message that names what was wrong and what was expected."""
