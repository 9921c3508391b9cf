"""The per-valve dead-zone inverse for a law that computes DOF currents (ThreeState).

A law that computes DOF currents u (6,) A with no model of the valves can have the dead-zone
inverse the sliding-mode kernel carries (:mod:`.sliding_mode_kernel`): the valves' dead band
acts per valve, so its inverse (:func:`.compensation.dead_zone_inverse`) is taken on the
valve currents J u, and its part along the internal-force patterns, which J u cannot carry,
is returned separately (the loop delivers it on the decomposition's ``u_internal`` input).
The valve currents are then J u' + internal (A): u' = J^+ i_act and internal =
i_act - J J^+ i_act, with i_act the inverse of J u.
"""

from __future__ import annotations

import numpy as np

from ..physics.kinematics import PAPER_DECOMPOSITION, PAPER_SYNTHESIS
from .compensation import dead_zone_inverse, internal_current
from .validation import check_range


class DeadZoneInverse:
    """u_dof (6,) A -> compensated u_dof (6,) A, and :attr:`internal` (8,) A.

    ``dead_band`` (A) is the valves' dead band (dead_zone * rated_current), ``smoothing``
    (-, > 0) the inverse's smoothing width over it.
    """

    def __init__(self, dead_band: float, smoothing: float) -> None:
        check_range("dead_zone_smoothing", smoothing, 0.0, unit="-")
        self._dead_band = float(dead_band)
        self._width = smoothing * self._dead_band
        self.internal = np.zeros(8)  # A, of the last apply()

    def apply(self, u_dof: np.ndarray) -> np.ndarray:
        """The DOF currents (6,) A whose decomposition, plus :attr:`internal`, are the
        dead-zone inverse of the law's valve currents J ``u_dof`` (A)."""
        i_act = dead_zone_inverse(PAPER_DECOMPOSITION @ u_dof, self._dead_band, self._width)
        internal_current(i_act, PAPER_DECOMPOSITION, PAPER_SYNTHESIS, self.internal)
        return PAPER_SYNTHESIS @ i_act
