"""ROS node of the electrical plant (role ``electrical_plant``): generator, converters, DC link and
grid (:class:`dfig_plant.electrical_plant.ElectricalPlant`) through the lockstep adapter.

Besides its ports it publishes ``/<ns>/summary`` at the mech rate: the turbine state in engineering
units (:data:`dfig_msgs_py.topics.SUMMARY_FIELDS`), converted with the per-unit bases of
:mod:`dfig_plant.core.perunit`. Power, speed and voltages are those of the tick being stepped; pitch
and wind are the latest samples received (they are not inputs of the plant).

Run alone: ``python -m dfig_plant.nodes.electrical_plant --ros-args -r __ns:=/wt1 -p scenario:=FILE``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from sensor_msgs.msg import JointState

from dfig_msgs_py import topics
from dfig_msgs_py.lockstep import LockstepNode, main_for
from dfig_plant.core.params import validate
from dfig_plant.core.perunit import RATINGS, Bases

ROLE = "electrical_plant"


def summary_sample(bases: Bases, meas: tuple, mech: tuple | None, pitch: tuple | None,
                   wind: tuple | None) -> topics.SummarySample:
    """``/<ns>/summary`` values from the port samples (``nan`` where a sample is missing)."""
    nan = math.nan
    w_g = mech.w_g if mech is not None else meas.w_g
    return topics.SummarySample(
        P_MW=bases.power_MW(meas.P), Q_Mvar=bases.power_MW(meas.Q), speed_rpm=bases.speed_rpm(w_g),
        pitch_deg=pitch.beta if pitch is not None else nan, wind_m_s=wind.v_wind if wind is not None else nan,
        v_grid_pu=math.hypot(meas.v_sd, meas.v_sq), v_dc_V=bases.dc_volts(meas.v_dc), crowbar=float(meas.crowbar))


class ElectricalPlantNode(LockstepNode):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(ROLE, **node_kwargs)
        self.bases = Bases.from_params(validate(RATINGS, self.scenario.role_params(ROLE), ROLE, allow_unknown=True))
        self._monitor: dict[str, tuple | None] = {"wind": None, "pitch": None}
        for port in self._monitor:
            if port not in self.component.inputs:
                topics.create_port_subscription(self, self.ns, port, self._monitor_callback(port))
        self._summary_pub = self.create_publisher(JointState, topics.topic_name("summary", self.ns),
                                                  topics.SUMMARY_QOS)
        self._summary_msg = JointState()
        self._mech_ns = self.rates.mech_ns

    def _monitor_callback(self, port: str):
        def cb(t_ns: int, sample: tuple) -> None:
            self._monitor[port] = sample
        return cb

    def on_step(self, t_ns: int, inputs: Mapping[str, tuple]) -> None:
        if t_ns % self._mech_ns or "meas" not in self.latest_out:
            return
        s = summary_sample(self.bases, self.latest_out["meas"], inputs.get("mech"),
                           inputs.get("pitch", self._monitor["pitch"]), inputs.get("wind", self._monitor["wind"]))
        self._summary_pub.publish(topics.pack_summary(t_ns, s, self._summary_msg))


main = main_for(ElectricalPlantNode)

if __name__ == "__main__":
    main()
