"""ThreeState FMU: the three-variable feedforward + feedback controller of Eqs. 1-4."""

import math

from ehst.control.three_state import ThreeState as ThreeStateLaw
from ehst.fmi.controller_slave import ControllerSlave


class ThreeState(ControllerSlave):
    """Three-state (displacement, velocity, acceleration) feedforward and feedback control."""

    description = ("Three-variable controller (paper Eqs. 1-4): feedforward and feedback of "
                   "displacement, velocity and acceleration, gains from the plant parameters")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("omega_b", 2 * math.pi * 20, "rad/s", "Desired bandwidth of the "
                           "first-order closed-loop factor (Eq. 2)", low=1e-3, high=1e5)
        self.add_parameter("omega_h", 2 * math.pi * 30, "rad/s", "Desired second-order "
                           "closed-loop frequency (Eq. 2; paper: 30 Hz)", low=1e-3, high=1e5)
        self.add_parameter("xi_h", 0.6, "1", "Desired second-order closed-loop damping "
                           "(paper: 0.6)", low=1e-3, high=10.0)

    def make_controller(self):
        return ThreeStateLaw(self.plant_parameters(), omega_b=self.omega_b,
                             omega_h=self.omega_h, xi_h=self.xi_h,
                             delay=self.delay_settings())
