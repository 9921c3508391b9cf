"""Kinematic redundancy of the 8 actuator readings: the residual and the likely faulty channel.

Eight strokes measure a six-DOF table, so two combinations of them are not motion: the left
null space of the decomposition J (paper Eq. 7) is spanned by the two internal patterns, the
same two the pressure stabilizer sees in the forces:

* the horizontal scissor ``x1 - x2 - y1 + y2`` (pattern 1, actuators x1 x2 y1 y2),
* the vertical twist ``z1 - z2 + z3 - z4`` (pattern 2, actuators z1 z2 z3 z4).

The residual of readings ``s`` (8,) is ``r = N s`` (2,) with ``N`` = :data:`PATTERNS` (entries
+-1), in the unit of the readings (m for strokes, m/s, m/s^2). ``N J = 0``, so readings of a
rigid table that follow the small-angle map ``s = J q`` give ``r = 0`` exactly; the orthogonal
part of ``s`` outside the range of J is ``(I - J J_t) s = N^T r / 4``. With this scaling an
error ``e`` on one channel ``i`` reads as ``r = N[:, i] e``: exactly ``+e`` or ``-e`` on the
pattern of its group and 0 on the other, so a residual is "the error of one channel" in m.

Which channel: the pattern names the group (horizontal or vertical actuators). Inside a group
every channel enters its pattern with the same weight 1, so from one set of readings an
error ``+e`` on a channel with coefficient +1 is indistinguishable from ``-e`` on one with
coefficient -1, or ``+e`` on the other +1 channel: a residual names two channels reading high
or the other two reading low. A stale channel (a reading that has not changed while the
table moved, the signature of a frozen or dropped transducer) separates them:
:func:`likely_channel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kinematics import ACTUATORS

#: N (2, 8): rows are the scissor and twist patterns; N @ decomposition_matrix(r) == 0.
PATTERNS = np.array(
    [
        [1, -1, -1, 1, 0, 0, 0, 0],
        [0, 0, 0, 0, 1, -1, 1, -1],
    ],
    dtype=float,
)
PATTERNS.setflags(write=False)
PATTERN_NAMES = ("scissor x1-x2-y1+y2", "twist z1-z2+z3-z4")
GROUP_NAMES = ("horizontal actuators x1 x2 y1 y2", "vertical actuators z1 z2 z3 z4")


def redundancy_residual(readings, out: np.ndarray | None = None) -> np.ndarray:
    """r = N s (2,): scissor and twist residual of 8 readings (unit of the readings).

    Written into ``out`` (contiguous float64 (2,)) if given.
    """
    return np.dot(PATTERNS, np.asarray(readings, dtype=float), out=out)


def orthogonal_residual(readings) -> np.ndarray:
    """(I - J J_t) s (8,): the part of the readings outside the range of J, = N^T r / 4."""
    return PATTERNS.T @ redundancy_residual(readings) / 4.0


@dataclass(frozen=True)
class Suspect:
    """The likely faulty channel(s) for a residual beyond its limit.

    ``pattern`` 0 (scissor) or 1 (twist); ``channels`` the actuator names that fit (one if
    the readings single it out, else those reading high followed by those reading low);
    ``text`` one phrase for a message.
    """

    pattern: int
    channels: tuple[str, ...]
    text: str


def likely_channel(pattern: int, residual: float, readings_now, readings_before) -> Suspect:
    """The channel(s) of ``pattern`` (0 or 1) that explain ``residual`` (its sign).

    ``readings_now`` and ``readings_before`` (8,) are the readings at the trip and at an
    earlier point (when the residual first went beyond its limit). A channel of the group
    whose reading did not change at all while another of its group did is stale (frozen, or
    dropped if it reads exactly 0): if exactly one is, it is named alone. Otherwise the
    channels are told apart only by the sign of the residual, and the message says so.
    """
    now = np.asarray(readings_now, dtype=float)
    before = np.asarray(readings_before, dtype=float)
    coefficients = PATTERNS[pattern]
    group = np.flatnonzero(coefficients)
    unchanged = [int(i) for i in group if now[i] == before[i]]
    moved = len(unchanged) < len(group)
    if len(unchanged) == 1 and moved:
        i = unchanged[0]
        how = "it reads 0 (dropped)" if now[i] == 0.0 else "its reading is stale (frozen)"
        return Suspect(pattern, (ACTUATORS[i],),
                       f"likely channel {ACTUATORS[i]}: {how} while the other "
                       f"{GROUP_NAMES[pattern].split()[0]} actuators moved")
    sign = 1.0 if residual >= 0.0 else -1.0
    high = tuple(ACTUATORS[i] for i in group if coefficients[i] * sign > 0)
    low = tuple(ACTUATORS[i] for i in group if coefficients[i] * sign < 0)
    return Suspect(pattern, high + low,
                   f"likely one of the {GROUP_NAMES[pattern]}: {' or '.join(high)} reading "
                   f"high, or {' or '.join(low)} reading low (the {PATTERN_NAMES[pattern]} "
                   "residual cannot tell these apart)")
