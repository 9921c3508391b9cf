"""``python -m ehst.cli``: the ``ehst`` command."""

from . import entry_point

entry_point()
