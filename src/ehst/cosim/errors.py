"""Exception types of the co-simulation master: a system that cannot be set up, a run that an
FMU or an interlock stopped."""

from __future__ import annotations

from ..errors import EhstError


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
