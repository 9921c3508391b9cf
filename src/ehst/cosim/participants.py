"""Step participants: what watches or changes the master's loop besides the FMUs.

libcosim splits a co-simulation into an algorithm, observers and manipulators; ehst's loops
(:mod:`ehst.cosim.stepping`) likewise only call FMI and, at each communication point, their
participants, each through the same small interface (:class:`Participant`):

``at_point(k)``
    At ``t_k``, with the value buffer consistent at ``t_k`` and its row recorded, before the
    FMUs step from it: a reason to end the run there (``"interlock"``, ``"SIGTERM"``) or None.
    The first participant to give a reason ends the run; the others are not asked.
``at_end(k)``
    Once, at the last point ``t_n`` of a run that reached its stop time.
``state()`` / ``restore(state)``
    What a checkpoint keeps of the participant (a dict of numpy arrays under its ``key``), and
    how a participant made for the resumed run takes it back, so that the resumed run is the
    uninterrupted one.

A participant that changes what the FMUs see (the hold after a trip: :mod:`ehst.cosim.trip_hold`)
names a component in ``after_read``; the plan calls its ``override()`` right after each read of
that component's outputs (:meth:`ehst.cosim.plan.Plan.bind`). No participant edits the plan.

The participants of a run: the recorder (:mod:`ehst.cosim.recorder`: rows), the interlocks
with the trip hold, a stop request, the progress report, and the checkpoint taker
(:mod:`ehst.cosim.checkpoint_taker`), which asks every other one for its ``state()``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["Participant", "Progress", "StopRequest"]


class Participant:
    """The interface of a step participant (see the module docstring); each method does
    nothing by default. ``key``: the name of its state in a checkpoint ('' keeps none);
    ``checks``: whether the loops call its ``at_point``; ``after_read``: the component whose
    outputs its ``override()`` changes after each read (None: none)."""

    key = ""
    checks = False
    after_read: int | None = None

    def at_point(self, k: int) -> str | None:
        """A reason to end the run at ``t_k``, or None."""
        return None

    def at_end(self, k: int) -> None:
        """The last point ``t_k`` of a run that reached its stop time."""

    def state(self) -> dict[str, np.ndarray]:
        """What a checkpoint keeps (arrays only)."""
        return {}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Take back what :meth:`state` gave at a checkpoint (ValueError if it does not fit)."""


class StopRequest(Participant):
    """``stop()`` asked at every point: its non-empty answer (e.g. :class:`SignalStop`'s
    signal name) ends the run there."""

    checks = True

    def __init__(self, stop: Callable[[], str | None]):
        self.at_point = lambda k: stop()


class Progress(Participant):
    """``progress(k, n_steps)`` about every 1 % of the run, and ``(n_steps, n_steps)`` at its
    end."""

    checks = True

    def __init__(self, progress: Callable[[int, int], None], n_steps: int):
        self.progress, self.n_steps = progress, n_steps
        self.every = max(1, n_steps // 100)

    def at_point(self, k: int) -> None:
        if k % self.every == 0:
            self.progress(k, self.n_steps)

    def at_end(self, k: int) -> None:
        self.progress(self.n_steps, self.n_steps)
