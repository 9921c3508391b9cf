"""Test integrator: x(t_k+1) = x(t_k) + h * u(t_k), exact for a zero-order-hold input."""

from ehst.fmi.slave import EhstSlave


class CosimIntegrator(EhstSlave):
    """Integrates its held input over each communication step."""

    description = "Test integrator"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_input("u", None, "m", "Rate, held over the step (m/s per m of u)")
        self.add_output("x", None, "m", "Integral of u over time (unit kept as u's for the tests)")

    def advance(self, t, h):
        self.x[:] = self.x + h * self.u

    def get_internal_state(self):
        return {}
