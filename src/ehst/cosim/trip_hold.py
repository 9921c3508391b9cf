"""The interlocks as a step participant, with what the master does after a trip with
``[interlocks] on_trip = "hold"``: like a lab's controller on a fault, it does not drop the
table but brings its reference to rest.

From the communication point ``t_trip`` of the trip, the [metrics] reference pose and its
rates (``[interlocks] hold_rates``: velocity, acceleration, jerk; by default the Reference
FMU's ``vel_ref``, ``acc_ref`` and ``jerk_ref`` where the component has them) are replaced in
the master's value buffer, after each read of that component, by the quintic of
:func:`ehst.control.rest_ramp.rest_ramp`: from the reference's pose, velocity and acceleration
at ``t_trip`` to rest at its pose at ``t_trip``, over ``ramp_time``; then held there for
``settle_time``; then the run ends (with the trip as its outcome). The controller, the plant
and every other FMU go on as before, so the table follows the held reference. A non-finite
value on a connection while holding ends the run at once.

A stop request inside the hold (SIGINT, SIGTERM) ends the run as interrupted, not tripped. The
hold's state (whether it holds, from which step, from which reference values) and the
interlocks' (hold counters, the trip) go into a checkpoint, so a run resumed inside a hold
holds as the uninterrupted run did and ends with its trip.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ..control.rest_ramp import rest_ramp
from .interlocks import Interlocks, InterlockTrip
from .participants import Manipulator, Observer, Stateful
from .plan import Plan
from .system import System

__all__ = ["TripHold"]


class TripHold(Observer, Manipulator, Stateful):
    """The interlock check of the loops, with the hold after a trip (see module docstring).

    An observer: ``observe(k)`` is :meth:`Interlocks.check` until a trip; with ``on_trip =
    "hold"`` it then starts the hold and answers None until the hold is over. A manipulator of
    the reference's ``component`` when holding (its outputs are overridden after each read).
    Stateful: the interlocks' counters and the hold go into a checkpoint. ``needed``: whether
    the run has anything for it to check or hold (the master leaves it out otherwise).
    """

    key = "interlocks"

    def __init__(self, system: System, plan: Plan):
        spec = system.scenario.interlocks
        self.interlocks = interlocks = Interlocks(system, plan)
        self.holding = spec.enabled and spec.on_trip == "hold"
        self.needed = self.holding or interlocks.watching
        self.active = False
        self.end_step = self._begun = -1
        self.diverged_at: float | None = None
        self._values = plan.values
        self._start = np.zeros((3, 6))  # pose, velocity, acceleration at the trip
        self._now = 0.0  # the ramp time of the next point
        sim = system.scenario.simulation
        self._t0, self._h = sim.start_time, sim.step_size
        if self.holding:
            self._ramp, self._duration = spec.ramp_time, spec.ramp_time + spec.settle_time
            self.component, self._kinds, self._slots = _held_slots(system, plan)

    @property
    def trip(self) -> InterlockTrip | None:
        """The trip, with what the hold did after it (None if none tripped)."""
        trip = self.interlocks.trip
        if trip is None or not self.active:
            return trip
        return dataclasses.replace(trip, action=self.note())

    def interrupted(self, k: int) -> bool:
        """True if a run that ended at step ``k`` was stopped inside its hold (by a stop
        request): it is an interrupted run, whose resume goes on holding, and its trip the
        outcome of the run that ends the hold."""
        return self.active and self.diverged_at is None and k < self.end_step

    def finish(self, k: int) -> str | None:
        """The last point: the interlocks checked there (a hold cannot start any more)."""
        return self.interlocks.check(k)

    def override(self) -> int:
        """After a read of the reference's outputs: the ramp's values in their place."""
        if self.active:
            ramp = rest_ramp(self._start[0], self._start[1], self._start[2], self._start[0],
                             self._ramp, self._now)
            self._values[self._slots] = ramp[self._kinds]
        return 0

    def observe(self, k: int) -> str | None:
        """The reason to end the run at step ``k`` (``'interlock'``), or None."""
        if not self.holding:
            return self.interlocks.check(k)
        if not self.active:
            reason = self.interlocks.check(k)
            if reason is None or self.interlocks.trip.interlock == "non_finite":
                return reason
            self._begin(k)
            return None
        if not np.isfinite(self._values).all():
            self.diverged_at = self._t0 + k * self._h
            return "interlock"
        if k >= self.end_step:
            return "interlock"
        self._now = (k + 1 - self._begun) * self._h
        return None

    def _begin(self, k: int) -> None:
        rows = self._values[self._slots]
        self._start[:] = 0.0
        for row, kind in zip(rows, self._kinds, strict=True):
            if kind < 3:
                self._start[kind] = row
        self.active = True
        self._begun = k
        self._now = self._h
        self.end_step = k + max(1, math.ceil(self._duration / self._h - 1e-9))

    def state(self) -> dict[str, np.ndarray]:
        counts, onset = self.interlocks.state()
        trip = self.interlocks.trip
        text = "" if trip is None else json.dumps(dataclasses.asdict(trip))
        return {"counts": counts, "onset": onset,
                "trip": np.frombuffer(text.encode(), dtype=np.uint8),
                "hold": np.array([self.active, self._begun, self.end_step, self._now]),
                "hold_start": self._start.copy()}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        self.interlocks.set_state(state["counts"], state["onset"])
        text = bytes(state["trip"]).decode()
        self.interlocks.trip = InterlockTrip(**json.loads(text)) if text else None
        active, begun, end_step, now = state["hold"]
        if active and not self.holding:
            raise ValueError("the checkpoint holds after a trip: this run does not hold")
        self.active, self._begun, self.end_step = bool(active), int(begun), int(end_step)
        self._now = float(now)
        self._start[:] = state["hold_start"]

    def note(self) -> str:
        """What the hold did, for the trip message ('' if it did not hold)."""
        if not self.active:
            return ""
        if self.diverged_at is not None:
            return (f"holding the table at its pose at the trip: a non-finite value at t = "
                    f"{self.diverged_at:.6g} s ended the run")
        return (f"held: the reference brought to rest at its pose at the trip over "
                f"{self._ramp:g} s, then held to t = {self._t0 + self.end_step * self._h:.6g} s")


def _held_slots(system: System, plan: Plan) -> tuple[int, list[int], np.ndarray]:
    """(the reference's component, the kinds held: 0 pose, 1 velocity, 2 acceleration,
    3 jerk, the rows of rest_ramp; their value-buffer slots (kinds, 6))."""
    ref = system.scenario.metrics.reference_pose
    component = system.index(ref.component)
    names = [str(ref)] + [str(rate) for rate in system.scenario.interlocks.hold_rates]
    watched = {w.ref for w in system.watched}
    kinds = [kind for kind, name in enumerate(names) if name in watched]
    slots = np.array([[plan.slot[(component, vr)] for vr in system.watched_of(names[kind]).vrs]
                      for kind in kinds], dtype=np.intp)
    return component, kinds, slots
