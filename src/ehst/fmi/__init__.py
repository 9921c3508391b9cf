"""FMI layer: the pythonfmu slave base class and what it is made of, the FMU build pipeline,
and FMU inspection.

Vendored into every FMU (they import nothing from ``ehst`` but relatively): ``slave`` (the
base class :class:`~ehst.fmi.slave.EhstSlave`), ``controller_slave`` (the controllers' common
slave), ``ports`` (ports, their storage, vector-element names), ``description`` (the model
description), ``units``. On the build machine and the host only: ``build`` (the build
pipeline), ``crosscheck`` (FMI cross-check references), ``fmu_info`` (``ehst info`` and
``ehst validate``).
"""
