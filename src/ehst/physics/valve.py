"""Servo valve: current saturation, dead band and the second-order spool dynamics.

All functions act elementwise on arrays of the 8 valves (order x1 x2 y1 y2 z1..z4).
"""

from __future__ import annotations

import numpy as np


def valve_command(current, rated_current: float, dead_band: float, current_limit: float):
    """Normalised spool command u (-) from the total valve current (A).

    i = clip(current, -current_limit, current_limit); i_eff = sign(i) * max(|i| - dead_band, 0);
    u = clip(i_eff / rated_current, -1, 1). ``dead_band`` (A) is dead_zone * rated_current.
    The final clip keeps the spool's steady state inside its stops even when current_limit
    exceeds the rated current (anti-windup of the spool state).
    """
    i = np.minimum(np.maximum(current, -current_limit), current_limit)
    i_eff = np.copysign(np.maximum(np.abs(i) - dead_band, 0.0), i)
    return np.minimum(np.maximum(i_eff * (1.0 / rated_current), -1.0), 1.0)


def holding_current(command, rated_current: float, dead_band: float):
    """The total current (A) whose valve_command is ``command`` (the dead band's inverse).

    Zero commands map to zero current (the centre of the dead band).
    """
    command = np.asarray(command, dtype=float)
    return np.where(command == 0.0, 0.0,
                    np.sign(command) * (np.abs(command) * rated_current + dead_band))


def spool_acceleration(spool, spool_rate, command, omega: float, damping: float):
    """xv'' (1/s^2) = omega^2 (u - xv) - 2 damping omega xv' for spool xv (-), rate (1/s)."""
    return omega * omega * (command - spool) - 2.0 * damping * omega * spool_rate


def spool_opening(spool):
    """Spool position seen by the orifices (-): the state clipped to the stops at +-1."""
    return np.minimum(np.maximum(spool, -1.0), 1.0)
