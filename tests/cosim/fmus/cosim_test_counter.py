"""Test source: y(t_k) = scale * (k + offset_steps), exactly, in four variants of unit/size."""

from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import pose_units


class CosimCounter(EhstSlave):
    """Counts communication steps; one parameter of each FMI type."""

    description = "Test source counting steps: y = scale * (k + offset_steps)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("scale", 1.0, "m", "Value per step")
        self.add_parameter("offset_steps", 0, "1", "Steps added to the count")
        self.add_parameter("negate", False, "1", "Negate every output")
        self.add_parameter("label", "counter", "1", "Free text")
        self.add_parameter("axes", 6, "1", "Elements of y6 that move (the others stay 0)")
        self.add_output("y", None, "m", "scale * (k + offset_steps)")
        self.add_output("speed", None, "m/s", "Same number, in m/s (for unit checks)")
        self.add_output("y6", 6, pose_units(), "y * (1, 2, .., 6), elements past 'axes' 0")
        self.count = 0

    def initialize(self):
        self._publish()

    def _publish(self):
        sign = -1.0 if self.negate else 1.0
        value = sign * self.scale * (self.count + self.offset_steps)
        self.y[0] = value
        self.speed[0] = value
        self.y6[:] = [value * (i + 1) if i < self.axes else 0.0 for i in range(6)]

    def advance(self, t, h):
        self.count += 1
        self._publish()

    def get_internal_state(self):
        return {"count": self.count}

    def set_internal_state(self, state):
        self.count = state["count"]
