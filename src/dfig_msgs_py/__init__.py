"""Single source of truth for the simulator's interfaces: ports (pure Python), ROS topics, QoS,
services, pack/unpack helpers and the bag typestore."""

from .ports import PORTS, Field, Port, Rates

__version__ = "0.1.0"
__all__ = ["PORTS", "Field", "Port", "Rates"]
