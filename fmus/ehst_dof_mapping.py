"""DofMapping FMU: DOF synthesis (Eq. 6) of actuator signals and decomposition (Eq. 7) of u_dof.

Direct feedthrough: every output is computed from the current inputs when it is read, so the
block adds no communication-step delay.
"""

import numpy as np

from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import pose_units
from ehst.physics.kinematics import PAPER_DECOMPOSITION, PAPER_SYNTHESIS, synthesis_matrix


class DofMapping(EhstSlave):
    """6-DOF synthesis of actuator stroke/velocity/acceleration and decomposition of u_dof."""

    description = "DOF synthesis J_t (paper Eq. 6) and decomposition J (Eq. 7) of a 6-DOF table"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("hinge_spacing", 0.64, "m", "Spacing of the hinges of an actuator "
                           "pair; the rotation lever arm is half of it", low=1e-6, high=100.0)
        self.add_input("x_act", 8, "m", "Actuator stroke from mid position, x1 x2 y1 y2 z1..z4")
        self.add_input("v_act", 8, "m/s", "Actuator velocity")
        self.add_input("a_act", 8, "m/s2", "Actuator acceleration")
        self.add_input("u_dof", 6, "A", "Control current per DOF X Y Z Rx Ry Rz")
        self.add_input("u_internal", 8, "A", "Valve current along the internal-force patterns, "
                       "added to J u_dof (the controller's per-valve dead-zone inverse part "
                       "that no DOF current can carry); zero when unconnected")
        self.add_output("pose", 6, pose_units(), "Synthesised pose X Y Z Rx Ry Rz",
                        depends_on={"x_act": PAPER_SYNTHESIS != 0})
        self.add_output("vel", 6, pose_units("/s"), "Synthesised velocity",
                        depends_on={"v_act": PAPER_SYNTHESIS != 0})
        self.add_output("acc", 6, pose_units("/s2"), "Synthesised acceleration",
                        depends_on={"a_act": PAPER_SYNTHESIS != 0})
        self.add_output("u_act", 8, "A", "Valve current per actuator, J u_dof + u_internal",
                        depends_on={"u_dof": PAPER_DECOMPOSITION != 0,
                                    "u_internal": np.eye(8, dtype=bool)})
        self.synthesis = synthesis_matrix(0.32)

    def initialize(self):
        self.synthesis = synthesis_matrix(0.5 * self.hinge_spacing)

    def compute_outputs(self):
        # np.dot into the port arrays: the matrix products without temporaries
        np.dot(self.synthesis, self.x_act, out=self.pose)
        np.dot(self.synthesis, self.v_act, out=self.vel)
        np.dot(self.synthesis, self.a_act, out=self.acc)
        np.dot(PAPER_DECOMPOSITION, self.u_dof, out=self.u_act)
        if self.u_internal.any():  # unconnected: J u_dof exactly as before
            self.u_act += self.u_internal

    def advance(self, t, h):
        """Stateless: nothing to integrate."""
