"""Drone nodes on the firefighting mission.

Each drone is still its own node in /drone_NNN with the crossing's signal
(and its pose in its host's /drone_poses), plus:
- `command` in (std_msgs/Float64MultiArray, conversions.COMMAND_FIELDS): the
  supervisor's phase, this drone's landing command and the swarm best;
- `report` out (std_msgs/Float64MultiArray, conversions.REPORT_FIELDS): its
  mode, battery, water, position, own best, the temperature alarm, running
  totals and the water it just poured.
The drone hosts of one process share one /fire/temperature subscription
(the field is 320 kB; one copy per process, not per drone) and each drone
reads the temperature under itself from it.

Tick k of a drone, as in the in-process engine (stig_mission.inprocess):
move on signal k (if airborne), read the field at (k+1)/f, decide with the
command of tick k (the supervisor's decision on the reports of tick k-1),
then answer the world with the pose and the supervisor with the report. Every
drone gets a signal each tick, docked or landed, so every drone decides.
A repeated signal or command (asked again) gets the same pose or report.
"""

import time

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Float64MultiArray

from stig_fire_sim.model import field_temperature_at
from stig_interfaces_py import qos, topics
from stig_interfaces_py.conversions import (COMMAND, COMMAND_FIELDS, REPORT, ImageCodec, decode_temperature,
                                            nanoseconds_tick)
from stig_mission.factory import fire_model, mission_drones
from stig_swarm_drone.drone_node import DroneNode, PoseAnswers, host_node
from stig_swarm_drone.mission import Phase


_PHASES = frozenset(float(p) for p in Phase)


class MissionDroneNode(DroneNode):
    """One drone's messaging: signal and command in, report out."""

    def __init__(self, host: "MissionHost", row: int, drone_id: int, freq: float, **node_kwargs):
        super().__init__(host, row, drone_id, freq, **node_kwargs)
        self._report = None
        self._report_pub = self.create_publisher(Float64MultiArray, topics.REPORT, qos.LOCKSTEP)
        self.create_subscription(Float64MultiArray, topics.COMMAND, self._on_command, qos.LOCKSTEP, raw=True)

    def _on_command(self, raw: bytes) -> None:
        values = COMMAND.decode(raw)
        if values is None or not (values[0] == round(values[0]) and values[1] in _PHASES and values[2] in (0.0, 1.0)):
            self.get_logger().error("rejected command: malformed, non-finite, or an unknown phase or landing value",
                                    throttle_duration_sec=1.0)
            return
        tick = int(values[0])
        answered = self._host.answers.tick[self._row]
        if tick == answered and self._report is not None:
            self._report_pub.publish(self._report)
        elif tick == answered + 1:
            self._host.command(self._row, tick, values)

    def report(self, report: bytes) -> None:
        self._report = report
        self._report_pub.publish(report)


class MissionHost:
    """The mission drone nodes of one process and their control state.

    A tick's control is vectorised over the host's drones, as the crossing's
    DroneHost does, but all of them decide together, so the host waits for
    every one's signal and command. A drone that holds the host up for
    HOLD_UP_S (half the world's drone timeout: its signals stopped, the world
    is about to declare it lost) is dropped, and the others go on.
    """

    HOLD_UP_S = 1.5

    def __init__(self, config: dict, ids, **node_kwargs):
        ids = np.asarray(list(ids), dtype=np.int64)
        self.drones = mission_drones(config, ids)
        self.freq = config["freq"]
        self._altitude = config["swarm"]["altitude"]
        self._pour_kg = config["mission"]["pour_kg"]
        fire = fire_model(config)
        self._fire_params = fire.params
        self._field_codec = ImageCodec(fire.ny, fire.nx)
        self.nodes = [MissionDroneNode(self, row, int(i), self.freq, **node_kwargs) for row, i in enumerate(ids)]
        self.host_node = host_node(ids, **node_kwargs)
        self.answers = PoseAnswers(self.host_node, ids, self.freq)
        self.host_node.create_subscription(Image, topics.FIRE_TEMPERATURE, self._on_field, qos.FIELD, raw=True)
        n = len(ids)
        self.tick = 0  # the tick being worked on
        self.dropped = np.zeros(n, dtype=bool)
        self._samples = np.zeros((n, 3, 3))
        self._signalled = np.zeros(n, dtype=bool)
        self._commands = np.zeros((n, len(COMMAND_FIELDS)))
        self._commanded = np.zeros(n, dtype=bool)
        self._stepped = False
        self._field = None  # the field at (tick + 1) / f, once it came
        self._first_signal_at = self._first_command_at = None  # this tick's first of each

    @property
    def all_nodes(self) -> list[Node]:
        return [*self.nodes, self.host_node]

    def submit(self, row: int, tick: int, samples: np.ndarray) -> None:
        if tick == self.tick and not self.dropped[row]:
            self._samples[row] = samples
            self._signalled[row] = True
            self._first_signal_at = self._first_signal_at or time.monotonic()
            self._advance()

    def command(self, row: int, tick: int, values: np.ndarray) -> None:
        if tick == self.tick and not self.dropped[row]:
            self._commands[row] = values
            self._commanded[row] = True
            self._first_command_at = self._first_command_at or time.monotonic()
            self._advance()

    def _on_field(self, raw: bytes) -> None:
        decoded = decode_temperature(raw, self._field_codec)
        if decoded is None:
            self.host_node.get_logger().error("rejected fire field: malformed or not positive finite kelvin")
            return
        stamp, field = decoded
        if nanoseconds_tick(stamp, self.freq) == self.tick + 1:
            self._field = field
            self._advance()

    def _advance(self) -> None:
        live = ~self.dropped
        if not self._stepped and np.all(self._signalled[live]):
            rows = np.flatnonzero(live & self.drones.airborne)
            if len(rows):
                self.drones.step(self._samples[rows], rows)
            self._stepped = True
        if self._stepped and self._field is not None and np.all(self._commanded[live]) and live.any():
            self._decide()

    def _decide(self) -> None:
        d, k = self.drones, self.tick
        d.sense(field_temperature_at(self._fire_params, self._field, d.position[:, 0], d.position[:, 1]))
        command = self._commands[np.flatnonzero(~self.dropped)[0]]  # phase and swarm best are the swarm's
        poured_before = d.water_drops.copy()
        d.decide(Phase(int(command[1])), self._commands[:, 2] > 0.5, command[3:5], float(command[5]))
        r = d.reports()
        rows = np.column_stack([d.ids, np.full(len(d.ids), k), r.mode, r.airborne, r.battery, r.water_kg,
                                r.position, r.best_position, r.best_temperature, r.sees_fire, r.distance_m,
                                r.water_drops, r.refills, r.recharges,
                                (d.water_drops - poured_before) * self._pour_kg]).astype(np.float64)
        live = np.flatnonzero(~self.dropped)
        self.answers.publish(k, live, d.position[live], np.where(d.airborne[live], self._altitude, 0.0))
        for row in live.tolist():
            self.nodes[row].report(REPORT.encode(rows[row]))
        self.tick = k + 1
        self._signalled[:] = self._commanded[:] = False
        self._stepped = False
        self._field = None
        self._first_signal_at = self._first_command_at = None

    def flush_if_stalled(self) -> None:
        """Drops the drones that hold the tick up for HOLD_UP_S: those still
        missing the signal (or, once the others moved, the command) that the
        others got HOLD_UP_S ago (the world sends every signal at once, the
        supervisor every command)."""
        have, first = ((self._commanded, self._first_command_at) if self._stepped
                       else (self._signalled, self._first_signal_at))
        if first is None or time.monotonic() - first < self.HOLD_UP_S:
            return
        live = ~self.dropped
        holding = live & ~have
        if holding.any():
            self.dropped |= holding
            self.nodes[0].get_logger().error(f"drones {self.drones.ids[holding].tolist()} held up tick {self.tick} "
                                             f"for {self.HOLD_UP_S} s; this host drops them")
            self._advance()
