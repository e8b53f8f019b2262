"""DFIG wind-turbine plant models (no ROS imports): aerodynamics, wind, drivetrain, machine,
converters, grid, crowbar, initialisation and the in-process runner."""

__version__ = "0.1.0"
