"""The per-valve dead-zone inverse for a law that computes DOF currents (ThreeState).

A law that computes DOF currents u (6,) A with no model of the valves can have the dead-zone
inverse the sliding-mode kernel carries (:mod:`.sliding_mode_kernel`): the valves' dead band
acts per valve, so its inverse (:func:`.compensation.dead_zone_inverse`) is taken on the
valve currents, and its part along the internal-force patterns, which J u cannot carry, is
returned separately (the loop delivers it on the decomposition's ``u_internal`` input).

As the kernel's, the inverse is taken about the valves' operating point b (8,) A: here the
static opening each valve needs at the static equilibrium (the chamber leakage under the
static load: 6.7 uA on the vertical valves of the default plant, none on the horizontal
ones), which a law without an integral does not command at rest (a lab sets it as the
valves' null balance). Without it the spools close at the start and the table sags.
The valve currents are then J u' + internal (A): u' = J^+ i_act and internal =
i_act - J J^+ i_act, with i_act the inverse of b + J u.
"""

from __future__ import annotations

import numpy as np

from ..physics.kinematics import PAPER_DECOMPOSITION, PAPER_SYNTHESIS
from ..physics.parameters import PlantParameters
from ..physics.plant import SPOOL, PlantModel
from .compensation import dead_zone_inverse, internal_current
from .validation import check_range


def static_opening(params: PlantParameters) -> np.ndarray:
    """The valve currents (8,) A past the dead band that open each spool as far as the static
    equilibrium of ``params`` has it (the chamber leakage under the static load)."""
    return PlantModel(params).initial_state()[SPOOL] * params.rated_current


class DeadZoneInverse:
    """u_dof (6,) A -> compensated u_dof (6,) A, and :attr:`internal` (8,) A.

    ``params``: the nominal plant (its dead band dead_zone * rated_current and its
    :func:`static_opening`); ``smoothing`` (-, > 0): the inverse's smoothing width over the
    dead band.
    """

    def __init__(self, params: PlantParameters, smoothing: float) -> None:
        check_range("dead_zone_smoothing", smoothing, 0.0, unit="-")
        self._dead_band = params.dead_zone * params.rated_current
        self._width = smoothing * self._dead_band
        self.opening = static_opening(params)  # A (8,), the operating point
        self.internal = np.zeros(8)  # A, of the last apply()

    def apply(self, u_dof: np.ndarray) -> np.ndarray:
        """The DOF currents (6,) A whose decomposition, plus :attr:`internal`, are the
        dead-zone inverse of the valve currents b + J ``u_dof`` (A)."""
        i_act = dead_zone_inverse(self.opening + PAPER_DECOMPOSITION @ u_dof, self._dead_band,
                                  self._width)
        internal_current(i_act, PAPER_DECOMPOSITION, PAPER_SYNTHESIS, self.internal)
        return PAPER_SYNTHESIS @ i_act
