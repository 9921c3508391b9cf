"""Pure-numpy physics of the 8-actuator, 6-DOF electro-hydraulic shaking table.

No FMI imports here: every function is a plain function of numpy arrays and a
:class:`~ehst.physics.parameters.PlantParameters`. Modules inside this package import each
other relatively, because the FMU build vendors the package under another name.
"""
