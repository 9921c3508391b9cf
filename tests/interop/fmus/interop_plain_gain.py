"""A plain pythonfmu 0.7 slave (no ehst base class): no units, undeclared dependencies."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class InteropPlainGain(Fmi2Slave):
    """y = 2 u, with nothing but what pythonfmu writes by itself."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = 2.0 * self.u
        return True
