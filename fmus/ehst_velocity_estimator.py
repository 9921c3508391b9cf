"""VelocityEstimator FMU: actuator velocity (and a filtered stroke) from stroke and acceleration.

For a table without velocity transducers: per actuator, the kinematic filter of
ehst.control.velocity_estimator fuses the stroke reading (the low frequencies) with the
integrated acceleration reading (the high frequencies). Direct feedthrough, channel by
channel: the estimate at t_k uses the readings at t_k, so the block adds no
communication-step delay. The estimates and the acceleration reading of the last step are
the internal state (saved and restored with the FMU state). The first estimate is the first
stroke reading at rest (zero velocity).
"""

import numpy as np

from ehst.control.validation import check_range
from ehst.control.velocity_estimator import DAMPING_MAX, estimate_step, filter_gains
from ehst.fmi.slave import EhstSlave


class VelocityEstimator(EhstSlave):
    """Kinematic filter per actuator: x_est, v_est from the stroke and acceleration readings."""

    description = ("Actuator velocity and filtered stroke from stroke and acceleration "
                   "readings (kinematic complementary filter), for tables without velocity "
                   "transducers")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("crossover_frequency", 15.0, "Hz", "Frequency where the estimate "
                           "passes from the stroke (below) to the integrated acceleration "
                           "(above); below a quarter of the sample rate")
        self.add_parameter("damping", 0.7071, "1", "Damping ratio of the estimation-error "
                           f"poles, (0, {DAMPING_MAX:g}]")
        diagonal = np.eye(8, dtype=bool)
        both = {"x_meas": diagonal, "a_meas": diagonal}
        self.add_input("x_meas", 8, "m", "Stroke reading, x1 x2 y1 y2 z1 z2 z3 z4")
        self.add_input("a_meas", 8, "m/s2", "Acceleration reading")
        self.add_output("x_est", 8, "m", "Filtered stroke", depends_on=both)
        self.add_output("v_est", 8, "m/s", "Estimated velocity", depends_on=both)
        self.gains = None
        self.primed = False
        self.x_prev = np.zeros(8)
        self.v_prev = np.zeros(8)
        self.a_prev = np.zeros(8)

    def initialize(self):
        check_range("crossover_frequency", self.crossover_frequency, 0.0, unit="Hz")
        check_range("damping", self.damping, 0.0, DAMPING_MAX)
        self.gains = None
        self.primed = False

    def _estimate(self):
        """(x_hat, v_hat) of the current readings."""
        if not self.primed:
            return np.array(self.x_meas, dtype=float), np.zeros(8)
        return estimate_step(self.gains, self.x_prev, self.v_prev, self.a_prev,
                             self.x_meas, self.a_meas)

    def compute_outputs(self):
        self.x_est[:], self.v_est[:] = self._estimate()

    def advance(self, t, h):
        x_hat, v_hat = self._estimate()
        if self.gains is None or self.gains.step != h:
            self.gains = filter_gains(self.crossover_frequency, self.damping, h)
        self.x_prev, self.v_prev = x_hat, v_hat
        self.a_prev = np.array(self.a_meas, dtype=float)
        self.primed = True

    def get_internal_state(self):
        return {"primed": self.primed, "step": None if self.gains is None else self.gains.step,
                "x": self.x_prev.tolist(), "v": self.v_prev.tolist(),
                "a": self.a_prev.tolist()}

    def set_internal_state(self, state):
        self.primed = bool(state["primed"])
        step = state["step"]
        self.gains = (None if step is None
                      else filter_gains(self.crossover_frequency, self.damping, float(step)))
        self.x_prev = np.array(state["x"], dtype=float)
        self.v_prev = np.array(state["v"], dtype=float)
        self.a_prev = np.array(state["a"], dtype=float)
