"""Helpers of the reliability tests: the paper scenario, ``ehst`` in a child process (from
cli_kit) and the paper loop stepped by hand."""

from __future__ import annotations

from cli_kit import REPO, child_env, ehst_command, run_ehst
from fmu_harness import FmuHarness

__all__ = ["H", "PAPER_REFERENCE", "PAPER_SCENARIO", "REPO", "HandWiredLoop", "child_env",
           "ehst_command", "run_ehst"]

PAPER_SCENARIO = REPO / "scenarios" / "paper_random.toml"


H = 0.0005  # s, the paper's communication step
PAPER_REFERENCE = {"signal": "random", "dofs": "X,Y,Z", "rms": 0.000881, "f_min": 0.1,
                   "f_max": 10.0, "duration": 10.0}


class HandWiredLoop:
    """The paper loop's FMUs through fmpy, stepped by hand in the master's gauss-seidel order.

    ``models`` maps component names (reference, controller, mapping, plant, stabilizer and,
    optionally, sensor: then plant -> sensor -> mapping) to built-in FMU names;
    ``parameters`` maps names to start values; ``recorded`` lists (component, port) pairs
    whose values at t_k make one row of :meth:`run`.
    """

    def __init__(self, models: dict, parameters: dict, recorded):
        from ehst.fmi.build import builtin_fmu

        self.recorded = tuple(recorded)
        self.fmus = {name: FmuHarness(builtin_fmu(model), name) for name, model in models.items()}
        try:
            for name, fmu in self.fmus.items():
                fmu.initialize(**parameters.get(name, {}))
        except BaseException:
            self.close()
            raise
        self.k = 0

    def step(self):
        """Make the values consistent at t_k, step every FMU to t_k+1; the row at t_k."""
        import numpy as np

        f = self.fmus
        if "sensor" in f:
            for port in ("x", "v", "a"):
                f["sensor"].set(f"{port}_act", f["plant"].get(f"{port}_act"))
                f["mapping"].set(f"{port}_act", f["sensor"].get(f"{port}_meas"))
        else:
            for port in ("x_act", "v_act", "a_act"):
                f["mapping"].set(port, f["plant"].get(port))
        f["stabilizer"].set("f_act", f["plant"].get("f_act"))
        for port in ("pose_ref", "vel_ref", "acc_ref", "jerk_ref"):
            f["controller"].set(port, f["reference"].get(port))
        for port in ("pose", "vel", "acc"):
            f["controller"].set(port, f["mapping"].get(port))
        f["mapping"].set("u_dof", f["controller"].get("u_dof"))
        f["plant"].set("i_valve", f["mapping"].get("u_act"))
        f["plant"].set("i_offset", f["stabilizer"].get("i_offset"))
        row = np.concatenate([f[c].get(port) for c, port in self.recorded])
        for fmu in f.values():
            fmu.step(self.k * H, H)
        self.k += 1
        return row

    def run(self, steps: int):
        import numpy as np

        return np.array([self.step() for _ in range(steps)])

    def close(self) -> None:
        for fmu in self.fmus.values():
            fmu.close()
