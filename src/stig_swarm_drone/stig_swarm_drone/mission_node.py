"""Drone hosts on the firefighting mission.

Each drone is still its own node in /drone_NNN with the crossing's signal
(and its pose in its host's /drone_poses). The host node of the process
also hears, once for all its drones:
- /mission/command (std_msgs/Float64MultiArray, wire.tables.command_message):
  the supervisor's phase and swarm best for the tick, and each drone's
  landing flag;
- /fire/readings (sensor_msgs/PointCloud2): the temperature under each of
  its drones, the fire's answer to the host's /fire/probes (where its
  drones are after their move): the fire measures for each drone, as the
  world does the signal, and no field crosses the lockstep;
and answers the supervisor for all its drones in one /drone_reports table
(records.REPORT_FIELDS): mode, battery, water, position, own best, the
temperature alarm, running totals and the water just poured.

Tick k of a host, as in the in-process engine (stig_bringup.engine.inprocess):
move on signal k (the airborne drones), probe the fire and read the
temperature at (k+1)/f, decide with the command of tick k (the supervisor's
decision on the reports of tick k-1), then answer the world with the poses
and the supervisor with the reports. Every drone gets a signal each tick,
docked or landed, so every drone decides. A repeated signal or command
(asked again) gets the same pose or reports; a repeated command while the
readings have not come sends the probe again.
"""

import numpy as np
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64MultiArray

from stig_interfaces_py.model.records import Phase, command_problem
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import POSE_POINT, encode_cloud, pose_altitude, read_readings
from stig_interfaces_py.wire.stamps import nanoseconds_tick, tick_nanoseconds
from stig_interfaces_py.wire.tables import command_tick, encode_table, read_command
from stig_swarm_drone.drone_node import Host, SignalSource
from stig_swarm_drone.firefighting import MissionDrones


class MissionHost(Host):
    """The mission drone nodes of one process and their control state. All
    of them decide together, so a tick waits for every live drone's signal,
    the tick's command and the fire's readings."""

    group = MissionDrones

    def __init__(self, config: dict, ids, source: SignalSource, signing=None, **node_kwargs):
        super().__init__(config, ids, source, signing, **node_kwargs)
        self._swarm = config["drones"]
        self._temperature = None  # under each drone at (tick + 1) / f, once the fire answered
        self._probe = None  # where the drones are after the tick's move, asked of the fire
        # (COMMAND record, this host's landing flags) of the tick, once it came.
        self._command = None
        self._stepped = False
        self._reports = None  # the last reports message, for a repeated command
        node, signing, swarm = self.host_node, self.signing, self._swarm
        self._reports_pub = signing.publisher(
            node, Float64MultiArray, topics.DRONE_REPORTS, qos.LOCKSTEP
        )
        self._command_sub = signing.subscription(
            node,
            Float64MultiArray,
            topics.MISSION_COMMAND,
            self._on_command,
            qos.LOCKSTEP,
            tick_of=lambda checked: command_tick(checked, swarm),
        )
        self._probes_pub = signing.publisher(node, PointCloud2, topics.FIRE_PROBES, qos.LOCKSTEP)
        self._readings_sub = signing.subscription(
            node, PointCloud2, topics.FIRE_READINGS, self._on_readings, qos.lockstep_gather(swarm)
        )

    def matched(self) -> bool:
        return (
            super().matched()
            and self._reports_pub.get_subscription_count() > 0
            and self._command_sub.get_publisher_count() > 0
            and self._probes_pub.get_subscription_count() > 0
            and self._readings_sub.get_publisher_count() > 0
        )

    def expected(self) -> np.ndarray:
        return ~self.dropped

    def _on_command(self, msg: bytes) -> None:
        decoded = read_command(msg, self._swarm)
        problem = "malformed or non-finite" if decoded is None else command_problem(*decoded)
        if problem is not None:
            self.host_node.get_logger().error(
                f"rejected a {topics.MISSION_COMMAND} message: {problem}",
                throttle_duration_sec=1.0,
            )
            return
        command, land = decoded
        tick = int(command["tick"])
        if tick == self.tick and self._command is None:
            self._command = (command.copy(), land[self.drones.ids] > 0.5)
            self.advance()
        elif tick == self.tick and self._probe is not None and self._temperature is None:
            self._probes_pub.publish(self._probe)  # asked again, still waiting for the fire
        elif tick == self.tick - 1 and self._reports is not None:
            self._reports_pub.publish(self._reports)  # asked again

    def _on_readings(self, msg: bytes) -> None:
        decoded = read_readings(msg)
        if decoded is None:
            self.host_node.get_logger().error(
                f"rejected a {topics.FIRE_READINGS} message: malformed or not positive finite "
                "kelvin",
                throttle_duration_sec=1.0,
            )
            return
        stamp, ids, temperature = decoded
        if (
            self._probe is not None
            and self._temperature is None
            and nanoseconds_tick(stamp, self.freq) == self.tick + 1
            and np.array_equal(ids, self.drones.ids)  # the answer to this host's probe
        ):
            self._temperature = temperature.copy()
            self.advance()

    def advance(self) -> None:
        live = self.waiting_for
        if not live.any():
            return
        if not self._stepped and self.taken:
            rows = np.flatnonzero(live & self.drones.airborne)
            if len(rows):
                self.drones.step(self._samples[rows], rows)
            self._stepped = True
            self._ask_the_fire()
        if self._stepped and self._temperature is not None and self._command is not None:
            self._decide()

    def _ask_the_fire(self) -> None:
        """Where every drone of the host is now (dropped ones too: the answer
        covers them all, as the in-process engine's reading does)."""
        d = self.drones
        poses = np.zeros(len(d.ids), dtype=POSE_POINT)
        poses["drone"], poses["x"], poses["y"] = d.ids, d.position[:, 0], d.position[:, 1]
        poses["z"] = pose_altitude(d.position, d.airborne, self.altitude)
        self._probe = encode_cloud(poses, tick_nanoseconds(self.tick + 1, self.freq))
        self._probes_pub.publish(self._probe)

    def _decide(self) -> None:
        d, k = self.drones, self.tick
        command, land = self._command
        d.sense(self._temperature)
        d.decide(
            Phase(int(command["phase"])),
            land,
            np.array([command["swarm_best_x"], command["swarm_best_y"]]),
            float(command["swarm_best_k"]),
        )
        live = np.flatnonzero(~self.dropped)
        self.answers.publish(k, live, d.position[live], d.airborne[live])
        rows = d.reports().rows(d.ids, k, d.dose_kg)
        self._reports = encode_table(rows[live])
        self._reports_pub.publish(self._reports)
        self._next_tick()
        self._stepped = False
        self._temperature = self._command = self._probe = None
