"""Generic lockstep node adapter: one :class:`~dfig_plant.core.component.Component` as an rclpy node.

Protocol (``docs/architecture.md`` has the full argument):

* The node builds its component from the ``scenario`` file plus the ``overrides`` strings
  (``role.param=value``) with the factory module named by ``component_factory`` (default
  :mod:`dfig_plant.assembly`; it must offer ``declarations(role)``, ``check_names(scenario)`` and
  ``build_component(role, scenario)``). Every node of a turbine solves the same steady operating
  point, so they start from the state the in-process runner starts from.
* The component's parameters are declared as read-only ROS parameters whose descriptors carry type,
  range, unit, description and source; a run-time change is refused with the reason.
* Handshake: the node reports its matched endpoints on ``/sim/status`` until the coordinator
  publishes the first horizon on ``/sim/horizon``; then it publishes its outputs for t = 0.
* Stepping: the node keeps ``t`` (time of its latest published outputs). It calls
  ``step(t, inputs)`` when, for every input port, the sample stamped ``floor(t/pp)*pp`` has
  arrived and ``t < horizon``; then it publishes its outputs at ``t + period`` (for ports whose
  period divides it). Early samples are buffered; a stamp off the port's grid, a repeated or
  out-of-order stamp, or a skipped sample is a protocol error. ``/clock`` is never used.
* Progress is reported on ``/sim/status`` at every slow period and on reaching the horizon.

Subclasses extend with :meth:`LockstepNode.on_step` (e.g. the plant's ``/<ns>/summary``) and may add
services (the grid fault injector does); ``self.component`` and ``self.t_ns`` are public.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections import deque
from typing import Any, Callable, Mapping, Sequence

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, \
    SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from rosgraph_msgs.msg import Clock
from diagnostic_msgs.msg import DiagnosticArray

from . import topics

DEFAULT_FACTORY = "dfig_plant.assembly"
#: wall-time period of the handshake status messages and of /diagnostics
HANDSHAKE_PERIOD_S = 0.1
DIAGNOSTICS_PERIOD_S = 1.0


class LockstepError(RuntimeError):
    """A node broke the lockstep protocol or its component failed; names the node and sim time."""


# --- parameters -------------------------------------------------------------------------------

_ROS_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
              float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
              tuple: ParameterType.PARAMETER_DOUBLE_ARRAY}


def descriptor_for(p) -> ParameterDescriptor:
    """ROS ParameterDescriptor of a :class:`~dfig_plant.core.params.Param` (type, range, unit, source)."""
    d = ParameterDescriptor()
    d.name = p.name
    d.type = _ROS_TYPES[p.kind]
    unit = f" [{p.unit}]" if p.unit else ""
    d.description = f"{p.description}{unit}" + (f"; source: {p.source}" if p.source else "")
    d.additional_constraints = p.allowed()
    d.read_only = bool(p.read_only)
    if p.low is not None and p.high is not None:
        if p.kind is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(p.low), to_value=float(p.high), step=0.0)]
        elif p.kind is int:
            d.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high), step=1)]
    return d


def ros_value(p, value: Any) -> Any:
    """A validated value in the form rclpy stores for the declared type."""
    if p.kind is tuple:
        return [float(v) for v in value]
    if p.kind is float:
        return float(value)
    return value


def _info_descriptor(name: str, ptype: int, description: str) -> ParameterDescriptor:
    return ParameterDescriptor(name=name, type=ptype, description=description, read_only=True)


# --- the node -----------------------------------------------------------------------------------


class LockstepNode(Node):
    """Wraps the component of ``role`` (see module docstring).

    ``node_kwargs`` go to :class:`rclpy.node.Node` (``namespace``, ``parameter_overrides``,
    ``context``, ``cli_args``...). The node name is the role.
    """

    #: rate class at which progress is reported (and horizons are granted in multiples of)
    REPORT_RATE = "slow"

    def __init__(self, role: str, **node_kwargs: Any) -> None:
        super().__init__(role, **node_kwargs)
        self.role = role
        self.fqn = self.get_fully_qualified_name()
        self.ns = self.get_namespace().strip("/")
        self._declare_run_params()
        self._build()
        self._wire()

    # ---- construction -----------------------------------------------------------------------
    def _declare_run_params(self) -> None:
        S, SA = ParameterType.PARAMETER_STRING, ParameterType.PARAMETER_STRING_ARRAY
        self.scenario_path = self.declare_parameter(
            "scenario", "", _info_descriptor("scenario", S, "path of the scenario YAML file")).value
        ov = self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY, _info_descriptor(
            "overrides", SA, "parameter overrides 'role.param=value' applied to the scenario (the same for "
                             "every node of the turbine)")).value
        self.overrides = tuple(ov or ())
        self.factory_name = self.declare_parameter(
            "component_factory", DEFAULT_FACTORY, _info_descriptor(
                "component_factory", S, "module providing declarations(role), check_names(scenario) and "
                                        "build_component(role, scenario)")).value

    def _build(self) -> None:
        from dfig_plant.core.errors import ParameterError
        from dfig_plant.core.params import validate
        from dfig_plant.scenario import load_scenario

        if not self.scenario_path:
            raise ParameterError(f"{self.fqn}: parameter 'scenario' (path of the scenario YAML file) is required")
        self.factory = importlib.import_module(self.factory_name)
        self.scenario = load_scenario(self.scenario_path, self.overrides)
        self.factory.check_names(self.scenario)
        self.decls = {p.name: p for p in self.factory.declarations(self.role)}
        values = validate(tuple(self.decls.values()), self.scenario.role_params(self.role), self.role,
                          allow_unknown=True)
        for name, p in self.decls.items():
            want = ros_value(p, values[name])
            got = self.declare_parameter(name, want, descriptor_for(p)).value
            if got != want:
                raise ParameterError(
                    f"{self.fqn}: parameter {name} = {got!r} given as a ROS parameter differs from the scenario "
                    f"value {want!r}; set component parameters in the scenario file or through 'overrides' "
                    f"({self.role}.{name}=VALUE) so that every node of the turbine solves the same operating point")
        info = {"model": (self.scenario.model, ParameterType.PARAMETER_STRING,
                          "model variant (read from the scenario)"),
                "rates.control_period": (self.scenario.rates.control_ns * 1e-9, ParameterType.PARAMETER_DOUBLE,
                                         "control exchange period [s]"),
                "rates.mech_period": (self.scenario.rates.mech_ns * 1e-9, ParameterType.PARAMETER_DOUBLE,
                                      "mechanical exchange period [s]"),
                "rates.slow_period": (self.scenario.rates.slow_ns * 1e-9, ParameterType.PARAMETER_DOUBLE,
                                      "slow exchange period [s]")}
        for name, (value, ptype, text) in info.items():
            if name not in self.decls:
                self.declare_parameter(name, value, _info_descriptor(name, ptype, text))
        self.component = self.factory.build_component(self.role, self.scenario)
        self.rates = self.scenario.rates

    def _wire(self) -> None:
        from dfig_plant.core.errors import ParameterError

        c = self.component
        self.period_ns = int(c.period_ns)
        self.report_ns = self.rates.period(self.REPORT_RATE)
        if self.period_ns <= 0 or self.period_ns % self.rates.control_ns:
            raise ParameterError(f"{self.fqn}: period {self.period_ns} ns is not a positive multiple of the control "
                                 f"period {self.rates.control_ns} ns")
        self._outs = []
        for port in c.outputs:
            pp = self.rates.port_period(port)
            if pp % self.period_ns:
                raise ParameterError(f"{self.fqn}: port {port!r} period {pp} ns is not a multiple of the component "
                                     f"period {self.period_ns} ns")
            pub = self.create_publisher(JointState, topics.port_topic(self.ns, port), topics.PORT_QOS)
            self._outs.append((port, pp, pub, topics.PortCodec(port)))
        self._ins = []
        self._subs = []
        for i, port in enumerate(c.inputs):
            pp = self.rates.port_period(port)
            buf: deque = deque()
            self._ins.append((port, pp, buf))
            self._subs.append(self.create_subscription(
                JointState, topics.port_topic(self.ns, port), self._input_callback(port, pp, buf), topics.PORT_QOS,
                raw=True))
        self.t_ns = 0
        self.horizon_ns = 0
        self.started = False
        self.state = "starting"
        self.failure: str | None = None
        self.latest_out: dict[str, tuple] = {}
        self.steps = 0
        self.step_wall_s = 0.0
        self.step_wall_max_s = 0.0
        self.steps_over_period = 0
        self._last_report = -1
        self._status_pub = self.create_publisher(JointState, topics.topic_name("status"), topics.STATUS_QOS)
        self._status_msg = JointState()
        self._diag_pub = self.create_publisher(DiagnosticArray, topics.topic_name("diagnostics"),
                                               topics.DIAGNOSTICS_QOS)
        self._horizon_sub = self.create_subscription(Clock, topics.topic_name("horizon"), self._on_horizon,
                                                     topics.HORIZON_QOS)
        self._status_timer = self.create_timer(HANDSHAKE_PERIOD_S, self._on_status_timer)
        self._diag_timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self.publish_diagnostics)

    def _input_callback(self, port: str, pp: int, buf: deque) -> Callable[[JointState], None]:
        codec = topics.PortCodec(port)
        last = [-1]

        def callback(data: bytes) -> None:
            if self.failure is not None:
                return
            try:
                t, sample = codec.unpack_raw(data)
            except Exception as exc:  # noqa: BLE001 - layout or encoding: a protocol error either way
                self._fail(f"{self.fqn}: bad message on {topics.port_topic(self.ns, port)}: {exc}")
            if t % pp:
                self._fail(f"{self.fqn}: sample on {topics.port_topic(self.ns, port)} stamped {t} ns is not on the "
                           f"port's period grid ({pp} ns)")
            if t <= last[0]:
                self._fail(f"{self.fqn}: sample on {topics.port_topic(self.ns, port)} stamped {t} ns after {last[0]} "
                           f"ns (repeated or out of order; one publisher per port, increasing stamps)")
            last[0] = t
            buf.append((t, sample))
            self._advance()

        return callback

    # ---- ROS parameters: refuse run-time changes -------------------------------------------
    def _refusal(self, param: Parameter) -> str | None:
        name = param.name
        if name in ("scenario", "overrides", "component_factory", "model") or name.startswith("rates."):
            return (f"{self.fqn}: parameter {name!r} is read-only: the node was built from it at start; "
                    f"restart the simulation to change it")
        p = self.decls.get(name)
        if p is None:
            return None
        if p.read_only:
            return (f"{self.fqn}: parameter {name!r} is read-only while the simulation runs (the component and the "
                    f"turbine's steady operating point were built from it); change it in the scenario file or "
                    f"with --set {self.role}.{name}=VALUE and restart")
        from dfig_plant.core.errors import ParameterError
        try:
            value = p.check(param.value, self.role)
        except ParameterError as exc:
            return str(exc)
        setter = getattr(self.component, "set_parameter", None)
        if not callable(setter):
            return f"{self.fqn}: the {self.role} component does not support changing {name!r} at run time"
        try:
            setter(name, value)
        except (ParameterError, ValueError) as exc:
            return str(exc)
        return None

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        for param in parameter_list:
            reason = self._refusal(param)
            if reason:
                self.get_logger().warning(f"refused: {reason}")
                return SetParametersResult(successful=False, reason=reason)
        return super().set_parameters_atomically(parameter_list)

    def set_parameters(self, parameter_list: list[Parameter]) -> list[SetParametersResult]:
        return [self.set_parameters_atomically([p]) for p in parameter_list]

    # ---- protocol -----------------------------------------------------------------------------
    def matched_endpoints(self) -> dict[str, int]:
        """``pub:<topic>`` -> matched subscriptions, ``sub:<topic>`` -> matched publishers."""
        out = {f"pub:{pub.topic_name}": pub.get_subscription_count() for _, _, pub, _ in self._outs}
        out.update({f"sub:{s.topic_name}": s.get_publisher_count() for s in self._subs})
        out[f"sub:{self._horizon_sub.topic_name}"] = self._horizon_sub.get_publisher_count()
        return out

    def publish_status(self) -> None:
        self._status_pub.publish(topics.pack_status(self.fqn, self.t_ns, self.state, self.matched_endpoints(),
                                                    self._status_msg))
        self._last_report = self.t_ns

    def _on_status_timer(self) -> None:
        if not self.started:
            self.publish_status()
        elif self._status_timer.timer_period_ns < int(DIAGNOSTICS_PERIOD_S * 1e9):
            # after the start: a slow heartbeat only (progress is reported on events)
            self._status_timer.cancel()
            self._status_timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_status_timer)
        else:
            self.publish_status()

    def _on_horizon(self, msg: Clock) -> None:
        h = topics.unpack_clock(msg)
        if h <= self.horizon_ns and self.started:
            return
        self.horizon_ns = max(h, self.horizon_ns)
        if not self.started and self.failure is None:
            self.started = True
            self.state = "running"
            self._publish_outputs(0)
        self._advance()

    def _publish_outputs(self, t: int) -> None:
        latest = self.latest_out
        comp = self.component
        for port, pp, pub, codec in self._outs:
            if t % pp == 0:
                sample = comp.output(port, t)
                latest[port] = sample
                pub.publish(codec.pack_raw(t, sample))

    def on_step(self, t_ns: int, inputs: Mapping[str, tuple]) -> None:
        """Hook called just before ``component.step(t_ns, inputs)`` (outputs at ``t_ns`` are in
        ``self.latest_out``). Default: nothing."""

    def _advance(self) -> None:
        """Step while every input sample for the current tick is there and the horizon allows."""
        if not self.started or self.failure is not None:
            return
        t, h, period = self.t_ns, self.horizon_ns, self.period_ns
        comp, ins_spec, report = self.component, self._ins, self.report_ns
        perf = time.perf_counter
        while t < h:
            inputs = {}
            for port, pp, buf in ins_spec:
                s = t - t % pp
                while buf and buf[0][0] < s:
                    buf.popleft()
                if not buf:
                    self.t_ns = t
                    return
                if buf[0][0] != s:
                    self._fail(f"{self.fqn}: at t = {t} ns needs the {port!r} sample stamped {s} ns but the next one "
                               f"received is stamped {buf[0][0]} ns (a sample was lost or skipped)")
                inputs[port] = buf[0][1]
            try:
                self.on_step(t, inputs)
                w0 = perf()
                comp.step(t, inputs)
                dw = perf() - w0
            except Exception as exc:  # noqa: BLE001 - any component failure ends this node's run
                self._fail(f"{self.fqn}: step at t = {t * 1e-9:.6f} s failed: {type(exc).__name__}: {exc}", exc)
            self.steps += 1
            self.step_wall_s += dw
            if dw > self.step_wall_max_s:
                self.step_wall_max_s = dw
            if dw * 1e9 > period:
                self.steps_over_period += 1
            t += period
            self.t_ns = t
            self._publish_outputs(t)
            if t % report == 0 or t >= h:
                self.state = "blocked" if t >= h else "running"
                self.publish_status()
        self.t_ns = t
        if self._last_report != t:
            self.state = "blocked"
            self.publish_status()

    def _fail(self, message: str, cause: BaseException | None = None) -> None:
        self.failure = message
        self.state = "error"
        self.get_logger().error(message)
        try:
            self.publish_status()
            self.publish_diagnostics()
        except Exception:  # noqa: BLE001 - reporting must not hide the original failure
            pass
        raise LockstepError(message) from cause

    # ---- diagnostics --------------------------------------------------------------------------
    def diagnostics(self) -> dict[str, Any]:
        from dfig_plant.core.component import diagnostics_of

        d = {"role": self.role, "model": self.scenario.model, "state": self.state, "t_sim_s": f"{self.t_ns * 1e-9:.6f}",
             "horizon_s": f"{self.horizon_ns * 1e-9:.6f}", "steps": self.steps,
             "step_wall_mean_us": f"{1e6 * self.step_wall_s / self.steps:.2f}" if self.steps else "0",
             "step_wall_max_us": f"{1e6 * self.step_wall_max_s:.2f}",
             "steps_over_period": self.steps_over_period}
        try:
            d.update(diagnostics_of(self.component))
        except Exception as exc:  # noqa: BLE001
            d["diagnostics_error"] = repr(exc)
        if self.failure:
            d["failure"] = self.failure
        return d

    def publish_diagnostics(self) -> None:
        level = "error" if self.failure else "ok"
        message = self.failure or self.state
        st = topics.diagnostic_status(self.fqn, level, message, self.diagnostics(), hardware_id=self.ns)
        self._diag_pub.publish(topics.diagnostic_array(self.t_ns, [st]))


# --- entry point ---------------------------------------------------------------------------------


def spin_until(executor: Any, future: Any = None, slice_s: float = 0.25, context: Any = None) -> None:
    """Spin ``executor`` until ``future`` is done (never, if None) or the context shuts down.

    Spins in time slices: rclpy 7.1's EventsExecutor does not run timers (and does not notice a
    shutdown) in an untimed ``spin()`` / ``spin_until_future_complete(f)``.
    """
    from rclpy.task import Future

    future = Future() if future is None else future
    while rclpy.ok(context=context) and not future.done():
        executor.spin_until_future_complete(future, timeout_sec=slice_s)


def run_node(make: Callable[[], Node], args: Sequence[str] | None = None,
             config_errors: tuple[type[BaseException], ...] = ()) -> int:
    """Init rclpy, build the node with ``make()``, spin it with the EventsExecutor; return an exit code.

    0 on Ctrl-C/SIGTERM/external shutdown, 2 on a bad parameter or scenario (a ``DfigError`` or one of
    ``config_errors``), 1 on a lockstep failure. The node is destroyed however the spin ended.
    """
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor

    from dfig_plant.core.errors import DfigError

    rclpy.init(args=args)
    node = None
    rc = 0
    try:
        node = make()
        executor = EventsExecutor()
        executor.add_node(node)
        spin_until(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (DfigError, *config_errors) as exc:
        print(f"error: {exc}", file=sys.stderr)
        rc = 2
    except LockstepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        rc = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


def main_for(node_cls: type, role: str | None = None) -> Callable[[Sequence[str] | None], None]:
    """A ``main(args=None)`` for a node module: ``main = main_for(WindSourceNode)``."""

    def main(args: Sequence[str] | None = None) -> None:
        make = (lambda: node_cls(role)) if role is not None else node_cls
        sys.exit(run_node(make, args))

    return main


__all__ = ["DEFAULT_FACTORY", "LockstepError", "LockstepNode", "descriptor_for", "main_for", "run_node", "spin_until"]


def main(args: Sequence[str] | None = None) -> None:
    """``python -m dfig_msgs_py.lockstep ROLE --ros-args ...``: the generic node of any role."""
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv[1:] if args is None else args)
    plain = remove_ros_args(["lockstep"] + argv)[1:]
    if len(plain) != 1:
        print("usage: python -m dfig_msgs_py.lockstep ROLE --ros-args -r __ns:=/wt1 -p scenario:=FILE",
              file=sys.stderr)
        sys.exit(2)
    role = plain[0]
    sys.exit(run_node(lambda: LockstepNode(role), ["lockstep"] + argv))


if __name__ == "__main__":
    main()
