"""ROS node of the grid-side converter controller (role ``gsc_controller``):
:class:`dfig_control.gsc.GscController` through the lockstep adapter.

Run alone: ``python -m dfig_control.nodes.gsc_controller --ros-args -r __ns:=/wt1 -p scenario:=SCENARIO.yaml``
(normally started by ``scripts/run_scenario.py``).
"""

from __future__ import annotations

from typing import Any

from dfig_msgs_py.lockstep import LockstepNode, main_for

ROLE = "gsc_controller"


class GscControllerNode(LockstepNode):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(ROLE, **node_kwargs)


main = main_for(GscControllerNode)

if __name__ == "__main__":
    main()
