"""An FMU whose ModelStructure declares no dependencies: every output depends on every input.

This is what plain pythonfmu writes; the master must read it that way (FMI 2.0: a missing
``dependencies`` attribute means dependence on all inputs), so such an FMU in a loop with a
feedthrough block is an algebraic loop for gauss-seidel, and runs under jacobi.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from ehst.cosim import AlgebraicLoopError, FmuInterface, resolve_system, simulate
from ehst.scenario import load_scenario

SCRIPT = Path(__file__).resolve().parent / "plain_fmus" / "cosim_plain_hold.py"


@pytest.fixture(scope="module")
def plain_hold(tmp_path_factory):
    from plain_fmu import build_plain_fmu

    return build_plain_fmu(SCRIPT, tmp_path_factory.mktemp("plain"))


LOOP = """
[simulation]
stop_time = 0.005
step_size = 0.001
algorithm = "ALGORITHM"
[components.hold]
fmu = "HOLD"
[components.g]
fmu = "{CosimGain}"
[[connections]]
from = "hold.y"
to = "g.u"
check_units = false  # plain pythonfmu declares no units
[[connections]]
from = "g.y"
to = "hold.u"
check_units = false
[record]
variables = ["hold.y"]
"""


def test_missing_dependencies_read_as_every_input(plain_hold):
    interface = FmuInterface.read(plain_hold)
    y = interface.port("y").scalars[0].vr
    assert interface.feedthrough(y) is None


def test_gauss_seidel_refuses_the_loop_jacobi_runs_it(plain_hold, scenario_file):
    def system(algorithm):
        text = LOOP.replace("HOLD", plain_hold.as_posix()).replace("ALGORITHM", algorithm)
        return resolve_system(load_scenario(scenario_file(text)))

    with pytest.raises(AlgebraicLoopError, match=r"hold\.(u|y) -> .*g\.u -> g\.y"):
        simulate(system("gauss-seidel"))
    result = simulate(system("jacobi"))
    # under jacobi the loop holds two delays: hold's step, and g's output read with the input
    # of the previous step. hold.u(t_k) = g.y(t_k) = 2 hold.y(t_k-1), so
    # hold.y(t_k+1) = hold.u(t_k) = 2 hold.y(t_k-1); with the consistent start hold.y = 1,
    # hold.u = 2: hold.y = 1, 2, 2, 4, 4, 8 = 2^ceil(k/2)
    k = np.arange(6)
    assert_array_equal(result.column("hold.y"), 2.0 ** np.ceil(k / 2))
