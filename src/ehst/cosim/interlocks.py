"""Interlocks: what stops a run as a shaking-table lab's safety chain would, at the first
communication point where it trips.

Three kinds, checked at every communication point ``t_k`` on the master's value buffer (the
values every FMU reported at ``t_k``, after the row there was recorded):

``non_finite`` (always on)
    A NaN or infinite value on any connection (the output of the FMU that reported it).
``pose_error`` (``[interlocks] pose_error_max``)
    ``|reference_pose - pose|`` of the ``[metrics]`` signals beyond its bound (m on X Y Z, rad
    on Rx Ry Rz) on any axis.
``limit`` (``[[interlocks.limit]]``)
    A watched variable (an output, or an input driven by a connection) outside
    ``[min, max]`` (``max_abs``: ``[-max_abs, max_abs]``) on any element.

A limit on a redundancy residual also names the likely faulty channel in its trip message
(:func:`ehst.physics.redundancy.likely_channel`), from the readings at the trip and where the
residual first went beyond its limit. A residual is known by its model description, not its
name: an output of 2 (scissor, twist) whose declared dependencies are, together, the 8
elements of one input of its component, each driven by a connection (the DofMapping's
``stroke_residual`` of ``x_act``, ``velocity_residual``, ``acceleration_residual``;
docs/model.md, "Redundancy residual").

A pose-error bound or a limit with ``hold_time`` trips only once its quantity has been beyond
the limit at every communication point over at least ``hold_time`` (s): at the first ``t_k``
with the quantity beyond at ``t_k-m .. t_k``, ``m = ceil(hold_time / h)``. A NaN quantity is
beyond any limit.

The per-point check (:meth:`Interlocks.check`) uses index arrays and scratch buffers made once
before the run: a few numpy calls, no allocation, as long as nothing is beyond a limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.jit import kernel
from ..physics.kinematics import AXES
from ..physics.redundancy import likely_channel
from .plan import Plan
from .system import System, Watched

__all__ = ["InterlockTrip", "Interlocks"]

_HOLD_TOLERANCE = 1e-9  # relative: hold_time / h that is a whole number up to rounding


@dataclass(frozen=True, kw_only=True)
class InterlockTrip:
    """Which interlock stopped a run, on which scalar, with which value, when.

    ``interlock`` is ``"non_finite"``, ``"pose_error"`` or ``"limit"``; ``key`` the scenario
    key that configured it (``interlocks.pose_error_max``, ``interlocks.limit[i]``, or
    ``non_finite`` for the always-on check); ``variable`` the scalar (``plant.x_act[3]``; for
    a pose error ``pose_error[Z]``, with ``detail`` naming the two signals); ``low``/``high``
    the limit (SI unit ``unit``); ``time`` (s) the communication point; ``held`` (s) how long
    the quantity had been beyond the limit; ``diagnosis`` the likely faulty channel of a
    redundancy-residual trip; ``action`` what ``on_trip = "hold"`` did after it.
    """

    interlock: str
    key: str
    variable: str
    value: float
    low: float
    high: float
    time: float
    hold_time: float
    held: float
    component: str
    model: str
    unit: str | None
    detail: str
    diagnosis: str = ""  # e.g. the likely faulty channel of a redundancy residual
    action: str = ""  # what the master did after the trip (on_trip = "hold")

    def describe(self) -> str:
        """One line: which interlock, when, which value against which limit."""
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        head = f"interlock {self.key} tripped at t = {self.time:.6g} s: "
        if self.interlock == "non_finite":
            return (head + f"component '{self.component}' ({self.model}) reported "
                    f"{self.variable} = {self.value} on connection {self.detail}: expected a "
                    "finite value")
        what = self.variable if not self.detail else f"{self.variable} = {self.detail}"
        held = (f" (beyond it for {self.held:.6g} s, hold_time {self.hold_time:.6g} s)"
                if self.hold_time > 0 else "")
        notes = "".join(f"; {note}" for note in (self.diagnosis, self.action) if note)
        return (head + f"{what} = {self.value:.6g}{unit}, {_bound_text(self, unit)}{held}"
                + notes)


NON_FINITE, BEYOND = 1, 2  # what gather_and_check found (0: nothing)


@kernel
def gather_and_check(values, index, buf, n_connections, n_differences, low, high) -> int:
    """Fill ``buf`` = [connection values | quantities | poses] from ``values[index]``;
    return NON_FINITE if a connection value is not finite (buf as gathered), else turn the
    first ``n_differences`` quantities into reference minus pose in place and return BEYOND
    if a quantity lies outside [low, high] or is NaN, else 0. One compiled loop instead of
    seven numpy calls per step; the differences are the same IEEE subtractions."""
    for j in range(index.size):
        buf[j] = values[index[j]]
    for j in range(n_connections):
        if not math.isfinite(buf[j]):
            return NON_FINITE
    n = low.size
    for j in range(n_differences):
        buf[n_connections + j] -= buf[n_connections + n + j]
    for j in range(n):
        q = buf[n_connections + j]
        if not (low[j] <= q <= high[j]):
            return BEYOND
    return 0


def _bound_text(trip: InterlockTrip, unit: str) -> str:
    if trip.low == -trip.high:
        return f"beyond +-{trip.high:g}{unit}"
    if trip.low == -math.inf:
        return f"above max = {trip.high:g}{unit}"
    if trip.high == math.inf:
        return f"below min = {trip.low:g}{unit}"
    return f"outside [{trip.low:g}, {trip.high:g}]{unit}"


@dataclass(frozen=True)
class _Bound:
    """What one element of the limit check is, for the message of its trip."""

    key: str
    interlock: str
    variable: str
    detail: str
    component: int
    unit: str | None
    hold_time: float
    readings: tuple[int, ...] = ()  # slots of the 8 readings behind a redundancy residual
    pattern: int = 0  # its pattern: 0 scissor, 1 twist


class Interlocks:
    """Every interlock of a system, checked on ``plan.values`` (see the module docstring).

    Build it after ``Plan(system)`` (the slots are fixed then); :attr:`trip` is the
    :class:`InterlockTrip` once one tripped, else None.
    """

    def __init__(self, system: System, plan: Plan):
        sim = system.scenario.simulation
        self.system = system
        self.trip: InterlockTrip | None = None
        self._t0, self._h = sim.start_time, sim.step_size
        self._values = plan.values
        connections: dict[int, tuple[int, int, str]] = {}
        for link in system.links:
            for vr in link.source_vrs:
                connections.setdefault(plan.slot[(link.source, vr)], (link.source, vr,
                                                                       link.label))
        slots = sorted(connections)
        self._connections = [connections[s] for s in slots]
        differences, plain = _bounds(system, plan)
        rows = differences + plain
        nc, n, nd = len(slots), len(rows), len(differences)
        self._nc, self._n, self._nd = nc, n, nd
        self._bounds = [row[-1] for row in rows]
        self._low = np.array([row[2] for row in rows], dtype=float)
        self._high = np.array([row[3] for row in rows], dtype=float)
        # an open side as the largest float: no inf - inf (a NaN and a warning) in the check
        self._low_check = np.maximum(self._low, -np.finfo(float).max)
        self._high_check = np.minimum(self._high, np.finfo(float).max)
        self._hold_steps = np.array([_hold_steps(row[-1].hold_time, self._h) for row in rows],
                                    dtype=np.int64)
        # One take per check fills [connection values | quantities | pose (for the errors)]
        self._index = np.array(slots + [row[0] for row in rows] + [row[1] for row in
                                                                   differences], dtype=np.intp)
        self._buf = np.zeros(len(self._index))
        self._conn = self._buf[:nc]
        self._q = self._buf[nc:nc + n]
        self._q_diff = self._buf[nc:nc + nd]  # reference_pose, minus pose in place
        self._q_pose = self._buf[nc + n:]
        self._finite = np.zeros(nc, dtype=bool)
        self._counts = np.zeros(n, dtype=np.int64)
        self._counting = False
        # readings of a residual bound when it first went beyond (for the channel naming)
        self._onset = np.zeros((n, 8))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The hold counters (n,) and the residual bounds' onset readings (n, 8): what a
        checkpoint keeps so that a resumed run trips where the whole run would."""
        return self._counts.copy(), self._onset.copy()

    def set_state(self, counts, onset) -> None:
        """Restore :meth:`state` (ValueError if the shapes do not fit these interlocks)."""
        counts, onset = np.asarray(counts), np.asarray(onset, dtype=float)
        if counts.shape != self._counts.shape or onset.shape != self._onset.shape:
            raise ValueError(f"interlock state of {counts.shape[0]} counters: expected "
                             f"{self._counts.shape[0]}")
        self._counts[:] = counts
        self._onset[:] = onset
        self._counting = bool(self._counts.any())

    @property
    def watching(self) -> bool:
        """True if there is anything to check (a connection, a bound or a limit)."""
        return bool(len(self._index))

    def check(self, k: int) -> str | None:
        """Check the values at ``t_k``; ``'interlock'`` (and :attr:`trip` set) if one trips."""
        if self.trip is not None:
            return "interlock"
        found = gather_and_check(self._values, self._index, self._buf, self._nc, self._nd,
                                 self._low_check, self._high_check)
        if found == NON_FINITE:
            np.isfinite(self._conn, out=self._finite)
            return self._non_finite(k)
        if self._n:
            if found == BEYOND:
                return self._beyond(k)
            if self._counting:
                self._counts.fill(0)
                self._counting = False
        return None

    # ------------------------------------------------------------------ trips (rare)
    def _time(self, k: int) -> float:
        return self._t0 + k * self._h

    def _non_finite(self, k: int) -> str | None:
        bad = np.flatnonzero(~self._finite)
        component, vr, label = self._connections[int(bad[0])]
        comp = self.system.components[component]
        self.trip = InterlockTrip(
            interlock="non_finite", key="non_finite",
            variable=self.system.scalar_name(component, vr), value=float(self._conn[bad[0]]),
            low=-math.inf, high=math.inf, time=self._time(k), hold_time=0.0, held=0.0,
            component=comp.name, model=comp.interface.model_name, unit=_unit(comp, vr),
            detail=label)
        return "interlock"

    def _beyond(self, k: int) -> str | None:
        q = self._q
        with np.errstate(invalid="ignore"):  # NaN compares as beyond
            over = ~((self._low_check - q <= 0.0) & (q - self._high_check <= 0.0))
        self._counts[~over] = 0
        self._counts[over] += 1
        self._counting = True
        for i in np.flatnonzero(over & (self._counts == 1)):
            if self._bounds[i].readings:
                self._onset[i] = self._values[list(self._bounds[i].readings)]
        due = np.flatnonzero(over & (self._counts > self._hold_steps))
        if not len(due):
            return None
        i = int(due[0])
        bound = self._bounds[i]
        comp = self.system.components[bound.component]
        diagnosis = ""
        if bound.readings:
            diagnosis = likely_channel(bound.pattern, float(self._q[i]),
                                       self._values[list(bound.readings)],
                                       self._onset[i]).text
        self.trip = InterlockTrip(
            interlock=bound.interlock, key=bound.key, variable=bound.variable,
            value=float(self._q[i]), low=float(self._low[i]), high=float(self._high[i]),
            time=self._time(k), hold_time=bound.hold_time,
            held=float(self._counts[i] - 1) * self._h, component=comp.name,
            model=comp.interface.model_name, unit=bound.unit, detail=bound.detail,
            diagnosis=diagnosis)
        return "interlock"


def _hold_steps(hold_time: float, h: float) -> int:
    """Communication steps a quantity must stay beyond its limit: ceil(hold_time / h)."""
    ratio = hold_time / h
    return max(0, math.ceil(ratio - _HOLD_TOLERANCE * max(1.0, ratio)))


def _slot(plan: Plan, watched: Watched, i: int) -> int:
    """The value-buffer slot of element ``i``: the output's, or the driving output's."""
    key = (watched.component, watched.vrs[i])
    return plan.slot[key if watched.causality == "output" else plan.sources[key]]


def _bounds(system: System, plan: Plan):
    """Rows (slot a, slot b, low, high, _Bound): the pose errors (quantity a - b), then the
    limits (quantity a, b None)."""
    spec = system.scenario.interlocks
    differences, plain = [], []
    if not spec.enabled:
        return differences, plain
    if spec.pose_error_max is not None:
        metrics = system.scenario.metrics
        ref, pose = system.watched_of(metrics.reference_pose), system.watched_of(metrics.pose)
        for i, (axis, limit) in enumerate(zip(AXES, spec.pose_error_max, strict=True)):
            bound = _Bound("interlocks.pose_error_max", "pose_error", f"pose_error[{axis}]",
                           f"{ref.names[i]} - {pose.names[i]}", pose.component, pose.units[i],
                           spec.hold_time)
            differences.append((_slot(plan, ref, i), _slot(plan, pose, i), -limit, limit,
                                bound))
    for limit in spec.limits:
        watched = system.watched_of(limit.variable)
        for i, name in enumerate(watched.names):
            readings, pattern = _residual_readings(system, plan, watched, i)
            bound = _Bound(limit.key, "limit", name, "", watched.component, watched.units[i],
                           limit.hold_time, readings, pattern)
            plain.append((_slot(plan, watched, i), None, limit.low, limit.high, bound))
    return differences, plain


def _residual_readings(system: System, plan: Plan, watched: Watched,
                       i: int) -> tuple[tuple[int, ...], int]:
    """(slots of the 8 connected readings, pattern) if element ``i`` of ``watched`` is an
    element of a redundancy residual (see the module docstring), else ((), 0)."""
    interface = system.components[watched.component].interface
    residual = next((p for p in interface.ports.values() if p.vector
                     and watched.vrs[i] in p.vrs), None)
    if watched.causality != "output" or residual is None or residual.size != 2:
        return (), 0
    depends: set[int] = set()
    for vr in residual.vrs:
        declared = interface.feedthrough(vr)
        if declared is None:  # undeclared: depends on every input, no readings to name
            return (), 0
        depends |= set(declared)
    reading = next((p for p in interface.ports_of("input") if p.size == 8
                    and set(p.vrs) == depends), None)
    keys = [] if reading is None else [(watched.component, vr) for vr in reading.vrs]
    if not keys or not all(key in plan.sources for key in keys):
        return (), 0
    return (tuple(plan.slot[plan.sources[key]] for key in keys),
            residual.vrs.index(watched.vrs[i]))


def _unit(component, vr: int) -> str | None:
    for port in component.interface.ports.values():
        if not port.vector and port.scalars[0].vr == vr:
            return port.scalars[0].unit
    return None
