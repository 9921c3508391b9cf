"""A plain pythonfmu slave (no EhstSlave): its model description declares no dependencies."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class CosimPlainHold(Fmi2Slave):
    """y holds the u of the last step (no feedthrough, but nothing says so)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.y = 1.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = self.u
        return True
