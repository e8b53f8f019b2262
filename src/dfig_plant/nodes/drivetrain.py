"""ROS node of the drivetrain (rotor aerodynamics and shaft) (role ``drivetrain``):
:class:`dfig_plant.drivetrain.Drivetrain` through the lockstep adapter.

Run alone: ``python -m dfig_plant.nodes.drivetrain --ros-args -r __ns:=/wt1 -p scenario:=SCENARIO.yaml``
(normally started by ``scripts/run_scenario.py``).
"""

from __future__ import annotations

from typing import Any

from dfig_msgs_py.lockstep import LockstepNode, main_for

ROLE = "drivetrain"


class DrivetrainNode(LockstepNode):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(ROLE, **node_kwargs)


main = main_for(DrivetrainNode)

if __name__ == "__main__":
    main()
