"""A PD controller written with plain pythonfmu 0.7 (no ehst base class): no units, no
declared dependencies, no ``acc_ref``/``jerk_ref``/``acc`` inputs and none of the ehst
controllers' parameters.

``u_dof = s (kv vel_ref + kp (pose_ref - pose) + kd (vel_ref - vel))`` (A) on each of the 6
DOFs, ``s`` = 1 on X, Y, Z and 0.1 on Rx, Ry, Rz (at 0.32, half the hinge spacing, a rotation
mode near 20 Hz grew: measured). With the paper plant's velocity gain of about 660 m/s per A,
kv = 1/660 A per m/s feeds the reference velocity forward and kp = 0.1 A/m closes the pose
loop near 66 rad/s (10 Hz), inside the 30 Hz hydraulic mode. It tracks poorly (nothing steps
over the valve's dead zone of 2 % of 0.01 A): it shows that a foreign controller plugs in.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real

DOFS = 6
SCALE = (1.0, 1.0, 1.0, 0.1, 0.1, 0.1)  # gain of each DOF: rotations lower (a slower mode)


class PdController(Fmi2Slave):
    """u_dof from the pose and velocity errors, held over the step."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.kp, self.kd, self.kv = 0.1, 0.0005, 1.0 / 660.0
        self.register_variable(Real("kp", causality=Fmi2Causality.parameter,
                                    variability="tunable"))
        self.register_variable(Real("kd", causality=Fmi2Causality.parameter,
                                    variability="tunable"))
        for name in ("pose_ref", "vel_ref", "pose", "vel"):
            self._vector(name, Fmi2Causality.input)
        self._vector("u_dof", Fmi2Causality.output)

    def _vector(self, name, causality):
        for k in range(1, DOFS + 1):
            attribute = f"{name}_{k}"
            setattr(self, attribute, 0.0)
            self.register_variable(Real(f"{name}[{k}]", causality=causality,
                                        getter=lambda a=attribute: getattr(self, a),
                                        setter=lambda v, a=attribute: setattr(self, a, v)))

    def do_step(self, current_time, step_size):
        for k in range(1, DOFS + 1):
            error = getattr(self, f"pose_ref_{k}") - getattr(self, f"pose_{k}")
            rate = getattr(self, f"vel_ref_{k}") - getattr(self, f"vel_{k}")
            command = self.kv * getattr(self, f"vel_ref_{k}") + self.kp * error + self.kd * rate
            setattr(self, f"u_dof_{k}", SCALE[k - 1] * command)
        return True
