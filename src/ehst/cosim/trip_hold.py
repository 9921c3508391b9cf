"""What the master does after a trip with ``[interlocks] on_trip = "hold"``: like a lab's
controller on a fault, it does not drop the table but brings its reference to rest.

From the communication point ``t_trip`` of the trip, the [metrics] reference pose and, if its
component outputs them, ``vel_ref``, ``acc_ref`` and ``jerk_ref`` (the Reference FMU does) are
replaced in the master's value buffer, after each read of that component, by the quintic of
:func:`ehst.control.rest_ramp.rest_ramp`: from the reference's pose, velocity and acceleration
at ``t_trip`` to rest at its pose at ``t_trip``, over ``ramp_time``; then held there for
``settle_time``; then the run ends (with the trip as its outcome). The controller, the plant
and every other FMU go on as before, so the table follows the held reference. A non-finite
value on a connection while holding ends the run at once.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.rest_ramp import rest_ramp
from .interlocks import Interlocks
from .plan import Plan
from .system import HOLD_RATES, System

__all__ = ["TripHold"]


class TripHold:
    """The interlock check of the loops, with the hold after a trip (see module docstring).

    ``check(k)`` is :meth:`Interlocks.check` until a trip; with ``on_trip = "hold"`` it then
    starts the hold and answers None until the hold is over. Build it after
    ``plan.bind(instances)``: it adds its overrides to the plan's calls.
    """

    def __init__(self, system: System, plan: Plan, interlocks: Interlocks):
        spec = system.scenario.interlocks
        self.interlocks = interlocks
        self.holding = spec.enabled and spec.on_trip == "hold"
        self.active = False
        self.end_step = -1
        self.held_pose: np.ndarray | None = None
        self.diverged_at: float | None = None
        if not self.holding:
            return
        sim = system.scenario.simulation
        self._t0, self._h = sim.start_time, sim.step_size
        self._ramp, self._duration = spec.ramp_time, spec.ramp_time + spec.settle_time
        ref = system.scenario.metrics.reference_pose
        component = system.index(ref.component)
        names = [str(ref)] + [f"{ref.component}.{n}" for n in HOLD_RATES]
        watched = {w.ref for w in system.watched}
        # kind 0 pose, 1 velocity, 2 acceleration, 3 jerk: the rows of rest_ramp
        self._kinds = [kind for kind, name in enumerate(names) if name in watched]
        self._slots = np.array([[plan.slot[(component, vr)] for vr in
                                 system.watched_of(names[kind]).vrs]
                                for kind in self._kinds], dtype=np.intp)  # (1..4, 6)
        self._values = plan.values
        self._start = np.zeros((3, 6))
        self._now = 0.0
        plan.propagate = self._with_overrides(plan.propagate, component)
        plan.jacobi_transfer = self._with_overrides(plan.jacobi_transfer, component)

    def _with_overrides(self, calls, component: int):
        out = []
        for call in calls:
            out.append(call)
            if call[1] == component and call[2] == "fmi2GetReal":
                out.append((self._override, component, "hold"))
        return out

    def _override(self) -> int:
        if self.active:
            k_time = self._now
            ramp = rest_ramp(self._start[0], self._start[1], self._start[2], self._start[0],
                             self._ramp, k_time)
            self._values[self._slots] = ramp[self._kinds]
        return 0

    def check(self, k: int) -> str | None:
        """The reason to end the run at step ``k`` (``'interlock'``), or None."""
        if not self.active:
            reason = self.interlocks.check(k)
            if reason is None or not self.holding or self.interlocks.trip.interlock == \
                    "non_finite":
                return reason
            self._begin(k)
            return None
        if not np.isfinite(self._values).all():
            self.diverged_at = self._t0 + k * self._h
            return "interlock"
        if k >= self.end_step:
            return "interlock"
        self._now = (k + 1 - self._begun) * self._h  # the ramp time of the next point
        return None

    def _begin(self, k: int) -> None:
        rows = self._values[self._slots]
        self._start[:] = 0.0
        for row, kind in zip(rows, self._kinds, strict=True):
            if kind < 3:
                self._start[kind] = row
        self.held_pose = rows[0].copy()
        self.active = True
        self._begun = k
        self._now = self._h
        self.end_step = k + max(1, math.ceil(self._duration / self._h - 1e-9))

    def note(self) -> str:
        """What the hold did, for the trip message ('' if it did not hold)."""
        if not self.active:
            return ""
        if self.diverged_at is not None:
            return (f"holding the table at its pose at the trip: a non-finite value at t = "
                    f"{self.diverged_at:.6g} s ended the run")
        return (f"held: the reference brought to rest at its pose at the trip over "
                f"{self._ramp:g} s, then held to t = {self._t0 + self.end_step * self._h:.6g} s")
