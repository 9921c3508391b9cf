"""ehst: FMI 2.0 co-simulation components for 6-DOF electro-hydraulic shaking tables."""

__version__ = "0.1.0"
