"""ROS node of the rotor-side converter controller (role ``rsc_controller``):
:class:`dfig_control.rsc.RscController` through the lockstep adapter.

Run alone: ``python -m dfig_control.nodes.rsc_controller --ros-args -r __ns:=/wt1 -p scenario:=SCENARIO.yaml``
(normally started by ``scripts/run_scenario.py``).
"""

from __future__ import annotations

from typing import Any

from dfig_msgs_py.lockstep import LockstepNode, main_for

ROLE = "rsc_controller"


class RscControllerNode(LockstepNode):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(ROLE, **node_kwargs)


main = main_for(RscControllerNode)

if __name__ == "__main__":
    main()
