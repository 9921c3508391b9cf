"""ehst: FMI 2.0 co-simulation components for 6-DOF electro-hydraulic shaking tables."""

import os as _os

# The co-simulation hot path multiplies small arrays thousands of times per second; BLAS
# worker threads only contend for the cores (with several FMUs, or several Dask workers on
# one machine, a spinning OpenBLAS pool made steps 100x slower: measured). Single-threaded
# BLAS unless the user chose otherwise; it takes effect when ehst is imported before numpy.
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_name, "1")

__version__ = "0.1.0"
