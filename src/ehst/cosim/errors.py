"""Exception types of the co-simulation master and the scenario loader."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Problem:
    """One problem found in a scenario: where (file or option), which key, what was expected."""

    source: str
    key: str
    message: str

    def __str__(self) -> str:
        return f"{self.source}: {self.key}: {self.message}"


class ScenarioError(ValueError):
    """A scenario that cannot be run; ``problems`` lists every problem found, not only the first.

    ``str(error)`` gives one line per problem: ``<file>: <key>: <what was expected>``.
    """

    def __init__(self, problems):
        self.problems = tuple(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class CosimError(ValueError):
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
