"""Test feedthrough block: y = u until t >= at_time, then a non-finite value (NaN or +-inf).

y depends on u directly, so EhstSlave does not check it after a step (it checks
non-feedthrough outputs): the non-finite value reaches the connection, as from any FMU that
does not check its outputs.
"""

from ehst.fmi.slave import EhstSlave


class CosimSpike(EhstSlave):
    """Passes u through to y; from at_time on, y = float(kind)."""

    description = "Test pass-through that turns non-finite at a given time"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("at_time", 0.5, "s", "First time y is non-finite")
        self.add_parameter("kind", "nan", "1", "The value from at_time on: nan, inf or -inf")
        self.add_input("u", None, "m", "Scalar input")
        self.add_output("y", None, "m", "u, then float(kind) from at_time on",
                        depends_on=("u",))
        self.time = 0.0

    def compute_outputs(self):
        spiked = self.time >= self.at_time - 1e-12
        self.y[:] = float(self.kind) if spiked else self.u

    def advance(self, t, h):
        self.time = t + h

    def get_internal_state(self):
        return {"time": self.time}

    def set_internal_state(self, state):
        self.time = state["time"]
