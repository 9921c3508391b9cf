"""Pressure stabilizer (paper Section 2.3, Eqs. 8-11): valve offsets against internal forces.

The internal force of each actuator is its force less the mean force of its DOF,
P = P' - J J_t P' = (I - J J_t) P' (Eqs. 9-10 with the paper's J and J_t; the matrix printed in
Eq. 10 has sign errors, ``internal_force_projector()`` is the correct I - J J_t). The valve
offset of each actuator is i_offset = -P / K (Eq. 11), K in N/A.

The 8 actuators have 6 DOFs, so there are two internal patterns: the horizontal "scissor"
x1 - x2 - y1 + y2 and the vertical twist z1 - z2 + z3 - z4. A rigid table cannot move along
them, so their force is pure oil compression and the offset closes a first-order loop on it:
d(P_int)/dt = -(4 beta / V_t) (K_q A / K + C_tl) P_int. The default K puts that loop's corner
at ``bandwidth`` (5 Hz): far below the valve (120 Hz) and the hydraulic modes (20-30 Hz), so
it does not fight the motion control, and an internal force of 10 % of A Ps (4.75 kN) gives
only about 0.08 % of rated current.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.kinematics import internal_force_projector
from ..physics.parameters import PlantParameters
from .validation import ControlParameterError, check_range


def default_pressure_gain(params: PlantParameters, bandwidth: float) -> float:
    """K (N/A) that puts the internal-force loop corner at ``bandwidth`` (Hz).

    K = 4 beta K_q A / (V_t 2 pi f_p) (leakage neglected; it only adds damping).
    """
    omega = 2.0 * math.pi * bandwidth
    return (4.0 * params.bulk_modulus * params.no_load_flow_gain * params.area
            / (params.total_volume * omega))


class PressureStabilizer:
    """i_offset (8,) A from actuator forces f_act (8,) N; stateless.

    Parameters
    ----------
    params : plant parameters used for the default gain (default ``PlantParameters()``).
    gain : pressure gain K (N/A), a scalar or one per actuator (8,); default from
        ``bandwidth``.
    bandwidth : corner (Hz) of the internal-force loop giving the default gain (5 Hz).
    """

    def __init__(self, params: PlantParameters | None = None,
                 gain: float | np.ndarray | None = None, bandwidth: float = 5.0) -> None:
        self.params = params if params is not None else PlantParameters()
        check_range("bandwidth", bandwidth, 0.0, unit="Hz")
        if gain is None:
            gain = default_pressure_gain(self.params, bandwidth)
        arr = np.asarray(gain, dtype=float)
        if arr.ndim > 1 or arr.size not in (1, 8):
            raise ControlParameterError(f"parameter 'gain': expected a scalar or 8 values, "
                                        f"got shape {arr.shape}")
        k = np.full(8, float(arr.reshape(-1)[0])) if arr.size == 1 else arr.copy()
        for i, value in enumerate(k):
            check_range(f"gain[{i + 1}]", value, 0.0, unit="N/A")
        self.gain = k
        self._projector = internal_force_projector()

    def internal_forces(self, f_act: np.ndarray) -> np.ndarray:
        """P = (I - J J_t) f_act (8,), N."""
        return self._projector @ np.asarray(f_act, dtype=float)

    def offsets(self, f_act: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """i_offset = -P / K (8,), A; written into ``out`` (contiguous float64 (8,)) if given
        (P = (I - J J_t) f_act as in :meth:`internal_forces`, formed there directly)."""
        out = np.dot(self._projector, np.asarray(f_act, dtype=float), out=out)
        np.divide(out, self.gain, out=out)
        return np.negative(out, out=out)

    def get_state(self) -> np.ndarray:
        """The internal state: empty (the law is static)."""
        return np.zeros(0)

    def set_state(self, state: np.ndarray) -> None:
        """Restore the (empty) state; raises ControlParameterError on a wrong size."""
        if np.asarray(state).size != 0:
            raise ControlParameterError("PressureStabilizer has no state: expected []")

    def reset(self) -> None:
        """Nothing to reset."""
