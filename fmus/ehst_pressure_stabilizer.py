"""PressureStabilizer FMU: internal-force feedback to the valve null offsets (Eqs. 8-11).

Direct feedthrough and stateless: ``i_offset = -(I - J J_t) f_act / K``.
"""

from ehst.control.pressure_stabilizer import PressureStabilizer as StabilizerLaw
from ehst.fmi.slave import EhstSlave
from ehst.physics.kinematics import internal_force_projector


class PressureStabilizer(EhstSlave):
    """Valve offsets that drive each actuator's force towards the mean force of its DOF."""

    description = ("Pressure stabilizer (paper Eqs. 8-11): internal force (I - J J_t) f_act "
                   "fed back to the valve null offsets, i_offset = -P/K")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_plant_parameters("Plant (for the default gain): ")
        self.add_parameter("gain", 0.0, "N/A", "Pressure gain K of every actuator (Eq. 11); "
                           "0 = the gain that puts the internal-force loop at 'bandwidth'",
                           low=0.0)
        self.add_parameter("bandwidth", 5.0, "Hz", "Corner of the internal-force loop that "
                           "sets the default gain", low=1e-6, high=1e4)
        self.add_input("f_act", 8, "N", "Actuator force, x1 x2 y1 y2 z1 z2 z3 z4")
        self.add_output("i_offset", 8, "A", "Valve null offset current",
                        depends_on={"f_act": abs(internal_force_projector()) > 1e-12})
        self.law = None

    def initialize(self):
        self.law = StabilizerLaw(self.plant_parameters(), gain=self.gain or None,
                                 bandwidth=self.bandwidth)

    def compute_outputs(self):
        self.law.offsets(self.f_act, out=self.i_offset)

    def advance(self, t, h):
        """Stateless: nothing to integrate."""
