"""FMI layer: the pythonfmu slave base class, units, and the FMU build pipeline.

``slave`` and ``units`` are vendored into every FMU (they import nothing from ``ehst`` but
relatively); ``build`` runs only on the build machine.
"""
