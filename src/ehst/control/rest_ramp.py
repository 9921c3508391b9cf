"""A reference brought to rest: the quintic from a moving state to a standstill.

From position ``p0``, velocity ``v0`` and acceleration ``a0`` at ``tau = 0`` to position
``p1`` at rest (velocity and acceleration 0) at ``tau = T``, per axis:

    p(tau) = p0 + v0 tau + a0 tau^2 / 2 + c3 tau^3 + c4 tau^4 + c5 tau^5,
    c3 = (20 D - 12 v0 T - 3 a0 T^2) / (2 T^3),
    c4 = (-30 D + 16 v0 T + 3 a0 T^2) / (2 T^4),
    c5 = (12 D - 6 v0 T - a0 T^2) / (2 T^5),     D = p1 - p0,

so position, velocity and acceleration are continuous at both ends; ``p1`` from
``tau = T`` on. Any unit (m, rad) per axis; times in s.
"""

from __future__ import annotations

import numpy as np


def rest_ramp(p0, v0, a0, p1, duration: float, tau: float) -> np.ndarray:
    """(4, n): position, velocity, acceleration, jerk at ``tau`` (s) after the start."""
    p0, v0, a0, p1 = (np.asarray(x, dtype=float) for x in (p0, v0, a0, p1))
    if tau >= duration:
        return np.stack([p1, np.zeros_like(p1), np.zeros_like(p1), np.zeros_like(p1)])
    t, d = duration, p1 - p0
    c = [p0, v0, a0 / 2.0,
         (20.0 * d - 12.0 * v0 * t - 3.0 * a0 * t**2) / (2.0 * t**3),
         (-30.0 * d + 16.0 * v0 * t + 3.0 * a0 * t**2) / (2.0 * t**4),
         (12.0 * d - 6.0 * v0 * t - a0 * t**2) / (2.0 * t**5)]
    x = max(tau, 0.0)
    pos = c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * (c[4] + x * c[5]))))
    vel = c[1] + x * (2 * c[2] + x * (3 * c[3] + x * (4 * c[4] + x * 5 * c[5])))
    acc = 2 * c[2] + x * (6 * c[3] + x * (12 * c[4] + x * 20 * c[5]))
    jerk = 6 * c[3] + x * (24 * c[4] + x * 60 * c[5])
    return np.stack([pos, vel, acc, jerk])
