"""DofMapping FMU: DOF synthesis (Eq. 6) of actuator signals and decomposition (Eq. 7) of u_dof.

It also outputs the redundancy residual of the readings (ehst.physics.redundancy): the
scissor x1 - x2 - y1 + y2 and the twist z1 - z2 + z3 - z4 of the strokes, velocities and
accelerations, zero for a rigid table (up to finite-rotation terms) and +-e for an error e
on one channel.

Direct feedthrough: every output is computed from the current inputs when it is read, so the
block adds no communication-step delay; a read computes only the product it needs.
"""

import numpy as np

from ehst.fmi.ports import any_nonzero
from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import pose_units
from ehst.physics.kinematics import PAPER_DECOMPOSITION, PAPER_SYNTHESIS, synthesis_matrix
from ehst.physics.redundancy import PATTERNS

_RESIDUALS = (("stroke_residual", "x_act", "m", "strokes"),
              ("velocity_residual", "v_act", "m/s", "velocities"),
              ("acceleration_residual", "a_act", "m/s2", "accelerations"))


class DofMapping(EhstSlave):
    """6-DOF synthesis of actuator stroke/velocity/acceleration and decomposition of u_dof."""

    description = "DOF synthesis J_t (paper Eq. 6) and decomposition J (Eq. 7) of a 6-DOF table"

    # three independent products: a loop reads the pose before it writes u_dof, so each read
    # computes only what it asks for (the residuals only when something reads them)
    feedthrough_groups = {"compute_synthesis": ("pose", "vel", "acc"),
                          "compute_decomposition": ("u_act",),
                          "compute_residuals": ("stroke_residual", "velocity_residual",
                                                "acceleration_residual")}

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
        for name, reading, unit, what in _RESIDUALS:
            self.add_output(name, 2, unit, f"Redundancy residual of the {what}: scissor "
                            "x1-x2-y1+y2, twist z1-z2+z3-z4; 0 for a rigid table",
                            depends_on={reading: PATTERNS != 0})
        self.synthesis = synthesis_matrix(0.32)

    def initialize(self):
        self.synthesis = synthesis_matrix(0.5 * self.hinge_spacing)

    def compute_synthesis(self):
        # np.dot into the port arrays: the matrix products without temporaries
        np.dot(self.synthesis, self.x_act, out=self.pose)
        np.dot(self.synthesis, self.v_act, out=self.vel)
        np.dot(self.synthesis, self.a_act, out=self.acc)

    def compute_decomposition(self):
        np.dot(PAPER_DECOMPOSITION, self.u_dof, out=self.u_act)
        if any_nonzero(self.u_internal):  # unconnected: J u_dof exactly as before
            self.u_act += self.u_internal

    def compute_residuals(self):
        np.dot(PATTERNS, self.x_act, out=self.stroke_residual)
        np.dot(PATTERNS, self.v_act, out=self.velocity_residual)
        np.dot(PATTERNS, self.a_act, out=self.acceleration_residual)

    def advance(self, t, h):
        """Stateless: nothing to integrate."""
