"""ROS node of the pitch controller (role ``pitch_controller``):
:class:`dfig_control.pitch.PitchController` through the lockstep adapter.

Run alone: ``python -m dfig_control.nodes.pitch_controller --ros-args -r __ns:=/wt1 -p scenario:=SCENARIO.yaml``
(normally started by ``scripts/run_scenario.py``).
"""

from __future__ import annotations

from typing import Any

from dfig_msgs_py.lockstep import LockstepNode, main_for

ROLE = "pitch_controller"


class PitchControllerNode(LockstepNode):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(ROLE, **node_kwargs)


main = main_for(PitchControllerNode)

if __name__ == "__main__":
    main()
