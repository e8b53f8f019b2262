"""ROS 2 nodes of the plant side (wind source, drivetrain, electrical plant, grid fault injector,
recorder) and the coordinator. Each node module has ``main(args=None)`` and runs as
``python -m dfig_plant.nodes.<role>``; the converter and pitch controllers are in
:mod:`dfig_control.nodes`.
"""

from __future__ import annotations

import importlib

#: role -> (module, node class) of its ROS node
NODE_CLASSES = {
    "wind_source": ("dfig_plant.nodes.wind_source", "WindSourceNode"),
    "drivetrain": ("dfig_plant.nodes.drivetrain", "DrivetrainNode"),
    "electrical_plant": ("dfig_plant.nodes.electrical_plant", "ElectricalPlantNode"),
    "grid_fault_injector": ("dfig_plant.nodes.grid_fault_injector", "GridFaultInjectorNode"),
    "rsc_controller": ("dfig_control.nodes.rsc_controller", "RscControllerNode"),
    "gsc_controller": ("dfig_control.nodes.gsc_controller", "GscControllerNode"),
    "pitch_controller": ("dfig_control.nodes.pitch_controller", "PitchControllerNode"),
}


def node_module(role: str) -> str:
    """Module to run (``python -m``) for a role's node."""
    try:
        return NODE_CLASSES[role][0]
    except KeyError:
        raise KeyError(f"unknown role {role!r}; allowed: {', '.join(NODE_CLASSES)}") from None


def node_class(role: str) -> type:
    """The node class of a role (imports its module)."""
    module, cls = NODE_CLASSES[role]
    return getattr(importlib.import_module(module), cls)


__all__ = ["NODE_CLASSES", "node_class", "node_module"]
