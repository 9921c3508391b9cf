"""Step participants by role: what watches or changes the master's loop besides the FMUs.

libcosim splits a co-simulation into an algorithm, observers and manipulators; ehst's loops
(:mod:`ehst.cosim.stepping`) likewise only call FMI and their participants, each in one role:

:class:`Observer`
    Reads the values at each communication point: ``observe(k)`` at ``t_k`` (k < n), with
    the value buffer consistent at ``t_k``, before the FMUs step from it; ``finish(n)`` once at
    the last point ``t_n`` of a run that reached its stop time. Either may give a reason to end
    the run (``"interlock"``, ``"SIGTERM"``); the first observer to give one ends it and the
    loop returns that reason (:class:`~ehst.cosim.stepping.LoopEnd`). The recorder, the
    interlock check with its hold, a stop request and the progress report are observers.
:class:`Manipulator`
    Overrides the outputs of one named component (``component``, an index) in the value
    buffer: the plan calls its ``override()`` right after each read of that component's
    outputs (:meth:`ehst.cosim.plan.Plan.bind`); the master binds every manipulator the same
    way (:func:`overrides_by_component`). The hold after a trip is one.
:class:`Stateful`
    Gives its state for a checkpoint (``state()``, a dict of numpy arrays under its ``key``)
    and takes it back in the resumed run (``restore(state)``), so that the resumed run is the
    uninterrupted one. The checkpoint taker asks every stateful participant.

A participant may hold several roles (the trip hold is all three); no participant edits the
plan or has a method replaced on it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["Manipulator", "Observer", "Progress", "Stateful", "StopRequest",
           "overrides_by_component"]


class Observer:
    """Reads values at each point (see the module docstring); does nothing by default."""

    def observe(self, k: int) -> str | None:
        """At ``t_k`` (k < n): a reason to end the run there, or None."""
        return None

    def finish(self, k: int) -> str | None:
        """At the last point ``t_k`` of a run that reached its stop time: a reason (an
        interlock that trips there) or None."""
        return None


class Manipulator:
    """Overrides the outputs of component ``component`` after each read of them."""

    component: int | None = None  # None: overrides nothing in this run

    def override(self) -> int:
        """Change the component's values in the value buffer; an FMI status (0)."""
        return 0


class Stateful:
    """Gives its state for checkpoints under ``key``."""

    key = ""

    def state(self) -> dict[str, np.ndarray]:
        """What a checkpoint keeps (arrays only)."""
        return {}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Take back what :meth:`state` gave at a checkpoint (ValueError if it does not fit)."""


def overrides_by_component(participants) -> dict[int, list[Callable[[], int]]]:
    """component index -> the ``override`` of every manipulator of it, in order."""
    bound: dict[int, list[Callable[[], int]]] = {}
    for part in participants:
        if isinstance(part, Manipulator) and part.component is not None:
            bound.setdefault(part.component, []).append(part.override)
    return bound


class StopRequest(Observer):
    """``stop()`` asked at every point: its non-empty answer (e.g. :class:`SignalStop`'s
    signal name) ends the run there."""

    def __init__(self, stop: Callable[[], str | None]):
        self.stop = stop

    def observe(self, k: int) -> str | None:
        return self.stop()


class Progress(Observer):
    """``progress(k, n_steps)`` about every 1 % of the run, and ``(n_steps, n_steps)`` at its
    end."""

    def __init__(self, progress: Callable[[int, int], None], n_steps: int):
        self.progress, self.n_steps = progress, n_steps
        self.every = max(1, n_steps // 100)

    def observe(self, k: int) -> None:
        if k % self.every == 0:
            self.progress(k, self.n_steps)

    def finish(self, k: int) -> None:
        self.progress(self.n_steps, self.n_steps)
