"""ROS node of the wind source (role ``wind_source``):
:class:`dfig_plant.wind.WindSource` through the lockstep adapter.

Run alone: ``python -m dfig_plant.nodes.wind_source --ros-args -r __ns:=/wt1 -p scenario:=SCENARIO.yaml``
(normally started by ``scripts/run_scenario.py``).
"""

from __future__ import annotations

from typing import Any

from dfig_msgs_py.lockstep import LockstepNode, main_for

ROLE = "wind_source"


class WindSourceNode(LockstepNode):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(ROLE, **node_kwargs)


main = main_for(WindSourceNode)

if __name__ == "__main__":
    main()
