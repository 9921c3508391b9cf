"""Exception types of the co-simulation master and the scenario loader."""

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


class CosimError(ValueError, EhstError):
    """A co-simulation that cannot be set up (e.g. an algebraic loop)."""


class AlgebraicLoopError(CosimError):
    """A cycle made only of direct-feedthrough dependencies; ``cycle`` names its ports."""

    def __init__(self, cycle):
        self.cycle = tuple(cycle)
        super().__init__(
            "algebraic loop (a cycle of direct-feedthrough dependencies, which gauss-seidel "
            "cannot order): " + " -> ".join(self.cycle)
        )


class SimulationError(CosimError):
    """A run that stopped because an FMU failed; ``failure`` says when, which FMU and why."""

    def __init__(self, failure):
        self.failure = failure
        super().__init__(failure.describe())


class InterlockError(CosimError):
    """A run that an interlock stopped; ``trip`` says which, on which variable, when."""

    def __init__(self, trip):
        self.trip = trip
        super().__init__(trip.describe())
