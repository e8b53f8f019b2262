"""DFIG turbine controllers (no ROS imports): RSC vector control with MPPT, GSC with PLL, pitch."""

__version__ = "0.1.0"
