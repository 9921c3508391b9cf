"""A specimen FMU not built by ehst: plain pythonfmu, plain Python, the Specimen's ports.

One storey along X (mass, stiffness, damping ratio at a height above the table's reference
point) and the mass's vertical mode: what a user would export from another tool. The motion
relative to the table over a step is the closed-form free response of each damped oscillator
(the table moving at constant velocity); the wrench is computed from the current inputs when
it is read.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


def free_response(u, rate, omega, ratio, h):
    """(u, u') after h of u'' + 2 ratio omega u' + omega^2 u = 0 (underdamped)."""
    sigma, omega_d = ratio * omega, omega * math.sqrt(1.0 - ratio * ratio)
    decay, c, s = math.exp(-sigma * h), math.cos(omega_d * h), math.sin(omega_d * h)
    return (decay * (u * c + (rate + sigma * u) / omega_d * s),
            decay * (rate * c - (omega * omega * u + sigma * rate) / omega_d * s))


class CosimPlainSpecimen(Fmi2Slave):
    """m a = -k u - c u' along X (u = x - X_t - h Ry) and along Z (u = z - Z_t);
    wrench (-m a_x, 0, -m a_z, 0, -h m a_x, 0)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mass, self.ratio, self.height = 300.0, 0.02, 0.75  # kg, -, m
        self.frequency, self.vertical_frequency = 8.0, 25.0  # Hz
        self.pose, self.vel = [0.0] * 6, [0.0] * 6
        self.absolute = None  # [x, x', z, z'] of the mass, m and m/s
        for name in ("mass", "ratio", "height", "frequency", "vertical_frequency"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability="fixed"))
        for port in ("pose", "vel"):
            for k in range(6):
                self.register_variable(Real(
                    f"{port}[{k + 1}]", causality=Fmi2Causality.input,
                    getter=lambda p=port, k=k: getattr(self, p)[k],
                    setter=lambda value, p=port, k=k: getattr(self, p).__setitem__(k, value)))
        for k in range(6):
            self.register_variable(Real(f"wrench[{k + 1}]", causality=Fmi2Causality.output,
                                        getter=lambda k=k: self.wrench()[k]))

    def _rigid(self):
        """Where a rigid specimen's mass would be, and its rates: [X_t + h Ry, its rate,
        Z_t, its rate] (m, m/s)."""
        pose, vel, h = self.pose, self.vel, self.height
        return [pose[0] + h * pose[4], vel[0] + h * vel[4], pose[2], vel[2]]

    def _relative(self):
        rigid = self._rigid()
        if self.absolute is None:
            self.absolute = list(rigid)
        return [a - r for a, r in zip(self.absolute, rigid, strict=True)]

    def _omegas(self):
        return 2.0 * math.pi * self.frequency, 2.0 * math.pi * self.vertical_frequency

    def wrench(self):
        u, rate, w, w_rate = self._relative()
        omega, omega_z = self._omegas()
        acc = -(omega * omega * u + 2.0 * self.ratio * omega * rate)
        acc_z = -(omega_z * omega_z * w + 2.0 * self.ratio * omega_z * w_rate)
        m = self.mass
        return [-m * acc, 0.0, -m * acc_z, 0.0, -self.height * m * acc, 0.0]

    def do_step(self, current_time, step_size):
        u, rate, w, w_rate = self._relative()
        omega, omega_z = self._omegas()
        moved = (free_response(u, rate, omega, self.ratio, step_size)
                 + free_response(w, w_rate, omega_z, self.ratio, step_size))
        rigid = self._rigid()
        self.absolute = [moved[0] + rigid[0] + rigid[1] * step_size, moved[1] + rigid[1],
                         moved[2] + rigid[2] + rigid[3] * step_size, moved[3] + rigid[3]]
        return True
