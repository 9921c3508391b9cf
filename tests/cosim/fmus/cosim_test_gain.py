"""Test feedthrough block: y = k * u and y6 = k * u6, computed when read (no delay)."""

from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import pose_units


class CosimGain(EhstSlave):
    """Two independent direct-feedthrough gains: y depends on u only, y6 on u6 only."""

    description = "Test gain with direct feedthrough"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("k", 2.0, "1", "Gain")
        self.add_input("u", None, "m", "Scalar input")
        self.add_input("u6", 6, pose_units(), "Vector input")
        self.add_output("y", None, "m", "k * u", depends_on=("u",))
        self.add_output("y6", 6, pose_units(), "k * u6", depends_on=("u6",))

    def compute_outputs(self):
        self.y[:] = self.k * self.u
        self.y6[:] = self.k * self.u6

    def advance(self, t, h):
        """Stateless."""
