#!/usr/bin/env bash
# Make the Python environment ModestPy runs in (for benchmarks/identify_vs_modestpy.py).
#
#   bash benchmarks/modestpy_env.sh            # makes $EHST_MODESTPY_VENV, prints its python
#   EHST_MODESTPY_VENV=DIR bash benchmarks/modestpy_env.sh    # the venv in DIR instead
#
# ModestPy (0.1.1, the last release) cannot share ehst's environment: it needs pandas < 2,
# hence numpy < 2, and ehst's fmpy wants numpy >= 2. So it gets its own venv, outside the
# repository (default ~/.cache/ehst/modestpy-venv; never commit it).
#
# What had to be pinned, and why (found by installing as a user would, 2026-12-25):
# * pyDOE==0.3.8: modestpy's GA does `import pyDOE`; pip's unpinned choice, pyDOE 1.8.0,
#   ships the module as `pydoe` (ModuleNotFoundError: No module named 'pyDOE') and wants
#   numpy >= 2.2.
# * pandas<2: modestpy's Estimation.estimate calls DataFrame.append, removed in pandas 2.0.
#   pip's unpinned choice was pandas 3.1.2. pandas 1.5.3 is built against numpy 1.x, so:
# * numpy<2 (1.26.4 here).
# * fmpy==0.3.22: the last fmpy without numpy >= 2 (0.3.23 requires numpy >= 2.1.3).
#   modestpy itself does not pin fmpy; under numpy < 2 pip picks 0.3.22 on its own, pinned
#   here so the benchmark's simulations go through the same fmpy every time.
# * numba (unpinned: 0.68.1 with llvmlite 0.50.0 installs and compiles under numpy 1.26.4):
#   NOT a ModestPy dependency, but ehst's EhstPlant FMU (pythonfmu) runs in the host's
#   interpreter and imports numpy, scipy and numba from it (its resources/requirements.txt).
#   Without numba the FMU runs its kernels as plain Python: one 2-s simulation of EhstPlant
#   at 0.5 ms took 25.5 s here, against 0.35 s with numba (measured with fmpy.simulate_fmu
#   on the benchmark's recorded inputs). That is the "about 22 s per simulation" of issue 31.
# * scipy (unpinned: 1.17.1 works with numpy 1.26.4), the FMU's other import.
# * Python 3.11 (pyenv's 3.11.7, the same minor as ehst's venv): the FMU carries its own
#   code in resources/ as sources (and 3.11 .pyc), and pythonfmu's binary uses whatever
#   interpreter loads it, so the minor only has to run ehst's sources (>= 3.10).
set -euo pipefail

venv="${EHST_MODESTPY_VENV:-$HOME/.cache/ehst/modestpy-venv}"
python="${EHST_MODESTPY_PYTHON:-}"
if [[ -z "$python" ]]; then
    for candidate in "$HOME"/.pyenv/versions/3.11*/bin/python3 "$(command -v python3.11 || true)"; do
        if [[ -x "$candidate" ]]; then python="$candidate"; break; fi
    done
fi
if [[ -z "$python" ]]; then
    echo "modestpy_env.sh: error: no Python 3.11 found (set EHST_MODESTPY_PYTHON)" >&2
    exit 2
fi

if [[ ! -x "$venv/bin/python" ]]; then
    "$python" -m venv "$venv"
fi
"$venv/bin/pip" install -q --upgrade pip 2>&1 | grep -v "^WARNING: Location" || true
"$venv/bin/pip" install -q \
    "modestpy==0.1.1" "pyDOE==0.3.8" "pandas<2" "numpy<2" "fmpy==0.3.22" \
    "scipy" "numba" 2>&1 | grep -v "^WARNING: Location" || true
# the imports the driver and the FMU need, and numba compiling under this numpy
"$venv/bin/python" - <<'EOF'
import fmpy, modestpy, numba, numpy, pandas, scipy  # noqa: F401
from modestpy.estim.ga.ga import GA  # noqa: F401  (imports pyDOE)
numba.njit(lambda x: x + 1.0)(1.0)
print(f"modestpy env: numpy {numpy.__version__}, pandas {pandas.__version__}, "
      f"fmpy {fmpy.__version__}, numba {numba.__version__}, scipy {scipy.__version__}")
EOF
echo "$venv/bin/python"
