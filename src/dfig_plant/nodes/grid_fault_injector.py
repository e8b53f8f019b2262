"""ROS node of the grid fault injector (role ``grid_fault_injector``):
:class:`dfig_plant.faults.GridFaultInjector` through the lockstep adapter, plus its services.

Services (names and types in :mod:`dfig_msgs_py.services`): ``~/inject`` (SetParameters: the
fault fields, or one ``spec`` string), ``~/clear`` and ``~/list`` (Trigger). A request is checked
against the injector's sim time ``t`` (its latest published sample): it must start at ``t + T``
or later, so samples already published never change; a refused request changes nothing. Each
request costs one parse and a few comparisons (no wall-clock wait), and at most ``max_pending``
faults can be pending, so a flood of requests cannot stall stepping; refusals are logged at most
once a second.

Run alone: ``python -m dfig_plant.nodes.grid_fault_injector --ros-args -r __ns:=/wt1 -p scenario:=SCENARIO.yaml``
(normally started by ``scripts/run_scenario.py``).
"""

from __future__ import annotations

from typing import Any, Mapping

from rcl_interfaces.srv import SetParameters
from std_srvs.srv import Trigger

from dfig_msgs_py import services
from dfig_msgs_py.lockstep import LockstepNode, main_for

from ..core.errors import ScenarioError
from ..faults import fmt_s

ROLE = "grid_fault_injector"


class GridFaultInjectorNode(LockstepNode):
    """The injector component on the graph, with ``~/inject``, ``~/clear``, ``~/list``."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(ROLE, **node_kwargs)
        self.accepted = 0
        self.refused = 0
        self.last_refusal = ""
        self._srv_inject = self.create_service(SetParameters, "~/inject", self._on_inject)
        self._srv_clear = self.create_service(Trigger, "~/clear", self._on_clear)
        self._srv_list = self.create_service(Trigger, "~/list", self._on_list)

    # --- the same calls as the services, for in-process use (composed launcher, tests) ----------
    def inject(self, spec: "str | Mapping[str, Any]") -> tuple[bool, str]:
        """Schedule a fault at the node's current sim time; ``(accepted, reason)``."""
        now = self.t_ns
        try:
            sf = self.component.schedule(spec, now)
        except ScenarioError as exc:
            self.refused += 1
            self.last_refusal = str(exc)
            self.get_logger().warning(f"fault refused: {exc}", throttle_duration_sec=1.0)
            return False, f"refused: {exc}"
        if sf.duplicate:
            return True, f"already scheduled: {sf.describe()}; injector sim time {fmt_s(now)} s"
        self.accepted += 1
        self.get_logger().info(f"fault scheduled: {sf.describe()} at sim time {fmt_s(now)} s")
        return True, f"scheduled {sf.describe()}; injector sim time {fmt_s(now)} s"

    def clear_faults(self) -> tuple[bool, str]:
        now = self.t_ns
        affected = self.component.clear(now)
        what = "; ".join(sf.describe() for sf in affected) or "nothing pending or active"
        if affected:
            self.get_logger().info(f"faults cleared at sim time {fmt_s(now)} s: {what}")
        return True, f"cleared {len(affected)} fault(s) from {fmt_s(now + self.component.period_ns)} s: {what}"

    def list_faults(self) -> str:
        return self.component.list_json(self.t_ns)

    # --- service callbacks -----------------------------------------------------------------------
    def _on_inject(self, request, response):
        try:
            spec = services.request_fields(request)
        except ValueError as exc:
            self.refused += 1
            self.get_logger().warning(f"fault request refused: {exc}", throttle_duration_sec=1.0)
            return services.inject_response(False, f"refused: {exc}")
        ok, reason = self.inject(spec)
        return services.inject_response(ok, reason)

    def _on_clear(self, request, response):
        response.success, response.message = self.clear_faults()
        return response

    def _on_list(self, request, response):
        response.success, response.message = True, self.list_faults()
        return response

    def diagnostics(self) -> dict[str, Any]:
        d = super().diagnostics()
        d.update({"requests_accepted": self.accepted, "requests_refused": self.refused,
                  "last_refusal": self.last_refusal or "-"})
        return d


main = main_for(GridFaultInjectorNode)

if __name__ == "__main__":
    main()
