"""Exception types of the scenario loader: one :class:`Problem` per problem found, all of
them in one :class:`ScenarioError`."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import EhstError


@dataclass(frozen=True)
class Problem:
    """One problem found in a scenario: where (file or option), which key, what was expected."""

    source: str
    key: str
    message: str

    def __str__(self) -> str:
        key = one_line(self.key, _KEY_CHARS) if self.key else '""'  # TOML's empty key
        return one_line(f"{self.source}: {key}: {self.message}")


_KEY_CHARS = 200  # a key longer than this is shown cut (keys come from untrusted files)
_LINE_CHARS = 2000  # a problem line longer than this is shown cut
_SHOWN_PROBLEMS = 50  # str(ScenarioError) shows this many problems, then how many more


def one_line(text: str, limit: int = _LINE_CHARS) -> str:
    """``text`` with control characters escaped (so it stays one line) and cut to ``limit``
    characters with ``...`` (names and values in messages may come from a hostile file)."""
    text = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in str(text))
    return text if len(text) <= limit else text[:limit - 3] + "..."


class ScenarioError(ValueError, EhstError):
    """A scenario that cannot be run; ``problems`` lists every problem found, not only the first.

    ``str(error)`` gives one line per problem: ``<file>: <key>: <what was expected>``.
    """

    def __init__(self, problems):
        self.problems = tuple(problems)
        lines = [str(p) for p in self.problems[:_SHOWN_PROBLEMS]]
        if len(self.problems) > _SHOWN_PROBLEMS:
            lines.append(f"{self.problems[0].source}: ({len(self.problems) - _SHOWN_PROBLEMS} "
                         "more problems not shown)")
        super().__init__("\n".join(lines))
