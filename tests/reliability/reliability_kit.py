"""Helpers of the reliability tests: the paper scenario, ``ehst`` in a child process (from
cli_kit) and the paper loop stepped by hand."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import time

from cli_kit import REPO, child_env, ehst_command, run_ehst
from fmu_harness import FmuHarness

__all__ = ["H", "PAPER_REFERENCE", "PAPER_SCENARIO", "REPO", "HandWiredLoop", "child_env",
           "ehst_command", "latest_checkpoint_step", "reaped", "run_ehst",
           "signal_after_checkpoint"]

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


def latest_checkpoint_step(folder) -> int:
    """The step of the newest checkpoint file in ``folder`` (-1: none yet)."""
    return max((int(p.stem.split("-")[1]) for p in folder.glob("checkpoint-*.npz")), default=-1)


def signal_after_checkpoint(argv, out, number, after_step, while_writing=None,
                            timeout: float = 300.0):
    """Start ``ehst ARGV`` (writing ``out``), send it signal ``number`` once the checkpoint at
    ``after_step`` (or a later one) exists; (exit code, stderr) once it has ended.

    ``while_writing(pid)``, if given, is called once the first checkpoint exists, with the run
    held still by SIGSTOP (it keeps its lock and its files), and the run then goes on.
    """
    child = subprocess.Popen(ehst_command(*argv), cwd=REPO, env=child_env(),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with reaped(child):
        deadline = time.monotonic() + timeout
        while latest_checkpoint_step(out / "checkpoints") < after_step:
            assert child.poll() is None, child.communicate()[1]
            assert time.monotonic() < deadline, f"no checkpoint at step {after_step} in time"
            if while_writing is not None and latest_checkpoint_step(out / "checkpoints") >= 0:
                child.send_signal(signal.SIGSTOP)
                try:
                    while_writing(child.pid)
                finally:
                    child.send_signal(signal.SIGCONT)
                while_writing = None
            time.sleep(0.01)
        child.send_signal(number)
        _, stderr = child.communicate(timeout=120)
    return child.returncode, stderr


@contextlib.contextmanager
def reaped(child: subprocess.Popen):
    """Kill and reap ``child`` if it is still running when the block ends (a failed test)."""
    try:
        yield child
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
