"""Test state block: a unit delay y(t_k+1) = u(t_k), and y6 likewise (no feedthrough)."""

from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import pose_units


class CosimDelay(EhstSlave):
    """One-step delay; the output is the input held during the last step."""

    description = "Test unit delay"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("initial", 0.0, "m", "Output before the first step")
        self.add_input("u", None, "m", "Scalar input")
        self.add_input("u6", 6, pose_units(), "Vector input")
        self.add_output("y", None, "m", "u one step ago")
        self.add_output("y6", 6, pose_units(), "u6 one step ago")

    def initialize(self):
        self.y[0] = self.initial
        self.y6[:] = self.initial

    def advance(self, t, h):
        self.y[:] = self.u
        self.y6[:] = self.u6
