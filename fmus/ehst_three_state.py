"""ThreeState FMU: the three-variable feedforward + feedback controller of Eqs. 1-4."""

import math
from dataclasses import fields

from ehst.control.three_state import ThreeState as ThreeStateLaw
from ehst.control.three_state import ThreeStateCompensation
from ehst.fmi.controller_slave import ControllerSlave

#: the compensations' parameters (all off by default: the paper's law), unit and description
COMPENSATION_SPECS = {
    "dead_zone_compensation": ("1", "Apply the per-valve dead-zone inverse (its part along "
                               "the internal-force patterns goes out on u_internal)"),
    "dead_zone_smoothing": ("1", "Smoothing width of the dead-zone inverse, over the dead band"),
    "friction_compensation": ("1", "Feed the nominal plant's Coulomb/Stribeck friction forward "
                              "at the table's designed motion (the reference through the "
                              "closed loop 1/P(s) of Eq. 2)"),
}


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
        defaults = ThreeStateCompensation()
        for field in fields(ThreeStateCompensation):
            unit, text = COMPENSATION_SPECS[field.name]
            self.add_parameter(field.name, getattr(defaults, field.name), unit, text)

    def make_controller(self):
        compensation = ThreeStateCompensation(**{
            f.name: getattr(self, f.name) for f in fields(ThreeStateCompensation)})
        return ThreeStateLaw(self.plant_parameters(), omega_b=self.omega_b,
                             omega_h=self.omega_h, xi_h=self.xi_h,
                             delay=self.delay_settings(), compensation=compensation)

    diagnostic_size = 8

    def diagnostics(self):
        return (self.controller.internal_current,)

    def present_diagnostics(self, values):
        self.u_internal[:] = values

    def write_diagnostics(self):
        if self.controller.valves_compensated:  # otherwise u_internal stays zero
            self.u_internal[:] = self.controller.internal_current
