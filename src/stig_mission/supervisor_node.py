"""The mission supervisor node: the phase machine of stig_mission.supervisor
on the drones' reports, in the lockstep.

    python -m stig_mission.supervisor_node --config RUN/scenario.yaml [--snapshots RUN/snapshots.npz]

Each tick k it waits for every drone's /drone_NNN/report of tick k (its
state after deciding, std_msgs/Float64MultiArray, conversions.REPORT_FIELDS),
then, in this order:
- publishes the tick's water drops, gathered from the reports, as one
  /fire/water_drops message (sensor_msgs/PointCloud2), empty if none: the
  fire steps on it, so it must come every tick;
- updates the phase machine and the swarm best, and publishes /mission/phase
  (diagnostic_msgs/DiagnosticArray, stamped (k+1)/f; reliable, transient
  local), which also tells the world and the fire when the mission is over;
- sends each drone its /drone_NNN/command for tick k+1 (phase, landing
  command, swarm best; conversions.COMMAND_FIELDS).

It never sees the fire's ground truth: /fire/temperature is read only for the
pictures. A report that is malformed, non-finite, out of range or from
another drone is logged and dropped. Late reports are asked for again; a
drone silent for `drone_timeout_s` is lost and no longer counts.

Prints JSON lines like the world: {"result": ...} at the end (the mission's
entries of results.json).
"""

import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray

from stig_interfaces_py import qos, topics
from stig_interfaces_py.conversions import (COMMAND, REPORT, REPORT_FIELDS, ImageCodec, decode_temperature,
                                            drops_message, phase_message, tick_stamp)
from stig_interfaces_py.process import emit, node_process
from stig_mission.factory import fire_model, max_ticks, supervisor
from stig_mission.record import MissionRecord, mission_results
from stig_mission.scenario import initial_layout, parse_child_args
from stig_mission.supervisor import swarm_best_of
from stig_swarm_drone.mission import NO_SWARM_BEST, DroneReports, Mode

WATCHDOG_PERIOD_S = 0.05
_COLUMN = {name: k for k, name in enumerate(REPORT_FIELDS)}


def reports_of(rows: np.ndarray) -> DroneReports:
    """DroneReports from report rows (n, len(REPORT_FIELDS))."""
    c = _COLUMN
    return DroneReports(
        mode=rows[:, c["mode"]].astype(np.int64), airborne=rows[:, c["airborne"]] > 0.5,
        battery=rows[:, c["battery"]].copy(), water_kg=rows[:, c["water_kg"]].copy(),
        position=rows[:, [c["x"], c["y"]]], best_position=rows[:, [c["best_x"], c["best_y"]]],
        best_temperature=rows[:, c["best_k"]].copy(), sees_fire=rows[:, c["sees_fire"]] > 0.5,
        distance_m=rows[:, c["distance_m"]].copy(), water_drops=rows[:, c["water_drops"]].astype(np.int64),
        refills=rows[:, c["refills"]].astype(np.int64), recharges=rows[:, c["recharges"]].astype(np.int64))


_MODES = frozenset(float(m) for m in Mode)


def report_problem(values: np.ndarray, drone_id: int, bound: float) -> str | None:
    """Why a decoded report row is not acceptable from drone `drone_id`, or None."""
    row = dict(zip(REPORT_FIELDS, values.tolist()))  # plain floats: cheaper than numpy for 17 values
    if row["drone"] != drone_id:
        return f"it names drone {row['drone']:g}"
    if not (row["tick"] >= 0 and row["tick"] == int(row["tick"])):
        return "its tick is not a whole number >= 0"
    if row["mode"] not in _MODES:
        return f"unknown mode {row['mode']:g}"
    if row["airborne"] not in (0.0, 1.0) or row["sees_fire"] not in (0.0, 1.0):
        return "airborne and sees_fire must be 0 or 1"
    if not all(row[k] >= 0 and row[k] == int(row[k]) for k in ("water_drops", "refills", "recharges")):
        return "its counts are not whole numbers >= 0"
    if min(row["water_kg"], row["distance_m"], row["drop_kg"], row["best_k"]) < 0:
        return "a negative water mass, distance, drop or temperature"
    if max(abs(row[k]) for k in ("x", "y", "best_x", "best_y")) > bound:
        return "a position out of range"
    return None


class SupervisorNode(Node):
    def __init__(self, config: dict, drone_timeout_s: float = 3.0, startup_timeout_s: float = 120.0,
                 **node_kwargs):
        super().__init__("supervisor", **node_kwargs)
        n = config["drones"]
        self.freq = config["freq"]
        self.period_s = 1.0 / self.freq
        self.ids = np.arange(n)
        self.drone_timeout_s = drone_timeout_s
        self.startup_timeout_s = startup_timeout_s
        self.core = supervisor(config)
        self.last_tick = max_ticks(config)
        self.tick = 0  # the tick whose reports it waits for
        self.started = False
        self.done = False
        self.resends = 0
        self._bound = 3.0 * config["domain_size"]
        self._rows = np.zeros((n, len(REPORT_FIELDS)))  # each drone's newest report
        self.reports = None  # the reports the phase machine last took
        self._have = np.zeros(n, dtype=bool)  # which drones' reports of self.tick are in
        self._swarm_best = NO_SWARM_BEST
        fire = fire_model(config)
        self._field_raw = None  # the newest field as it came, decoded only for a snapshot
        self._initial_field = fire.temperature
        self._field_codec = ImageCodec(fire.ny, fire.nx)
        self.record = MissionRecord(config["domain_size"], initial_layout(config)[0], fire.temperature)
        self._commands = [b""] * n  # each drone's command of the current tick, kept for re-sends
        self._drops = None  # the last drops message, kept for re-sends
        self._waiting_since = self._resent_at = self._created = time.monotonic()
        self._first_report_at = None  # of the current tick
        self._tick_wall_s = 0.0

        self._command_pubs = topics.per_drone_publishers(self, Float64MultiArray, topics.COMMAND, n, qos.LOCKSTEP)
        self._report_subs = topics.per_drone_subscriptions(self, Float64MultiArray, topics.REPORT, n, qos.LOCKSTEP,
                                                           self._on_report)
        self._drops_pub = self.create_publisher(PointCloud2, topics.FIRE_WATER_DROPS, qos.LOCKSTEP)
        self._phase_pub = self.create_publisher(DiagnosticArray, topics.MISSION_PHASE, qos.PHASE)
        self.create_subscription(Image, topics.FIRE_TEMPERATURE, self._on_field, qos.FIELD, raw=True)
        self.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))

    # -- start-up ---------------------------------------------------------
    def _try_start(self) -> None:
        drones = np.array([p.get_subscription_count() > 0 and s.get_publisher_count() > 0
                           for p, s in zip(self._command_pubs, self._report_subs)])
        fire = self._drops_pub.get_subscription_count() > 0
        if not (drones.all() and fire):
            if time.monotonic() - self._created < self.startup_timeout_s:
                return
            if not fire:
                self.get_logger().error("the fire node never appeared: the mission runs without water landing")
            if not drones.all():
                missing = np.flatnonzero(~drones)
                self.get_logger().error(f"drones never discovered, lost: {missing.tolist()}")
                self.core.lose(missing)
        self.started = True
        self._send_commands()
        self._publish_phase(0)  # the world starts on it

    # -- the lockstep -----------------------------------------------------
    def _on_report(self, i: int, raw: bytes) -> None:
        values = REPORT.decode(raw)
        problem = "malformed or non-finite" if values is None else report_problem(values, i, self._bound)
        if problem is not None:
            self.get_logger().error(f"rejected report on {topics.drone_topic(i, topics.REPORT)}: {problem}",
                                    throttle_duration_sec=1.0)
            return
        if values[_COLUMN["tick"]] != self.tick or self._have[i] or self.core.lost[i] or self.done:
            return  # a repeat, or from a drone already lost
        self._rows[i] = values
        self._have[i] = True
        self._first_report_at = self._first_report_at or time.monotonic()
        if np.all(self._have | self.core.lost):
            self._complete_tick()

    def _complete_tick(self) -> None:
        self._tick_wall_s += 0.1 * (time.monotonic() - self._waiting_since - self._tick_wall_s)
        k = self.tick
        time_s = (k + 1) * self.period_s  # the in-process engine's arithmetic, to the bit
        rows, present = self._rows, ~self.core.lost
        pour = (rows[:, _COLUMN["drop_kg"]] > 0.0) & present
        self._drops = drops_message(rows[pour][:, [_COLUMN["x"], _COLUMN["y"], _COLUMN["drop_kg"]]],
                                    tick_stamp(k + 1, self.freq))
        self._drops_pub.publish(self._drops)
        self.reports = reports_of(rows)
        self.core.update(time_s, self.reports)
        self._swarm_best = swarm_best_of(self.reports, self.core.lost)
        self.record.add(time_s, self.core, self.reports, self._field)
        self.tick = k + 1
        self._publish_phase(self.tick)
        if self.core.finished or self.tick >= self.last_tick:
            self.done = True
            return
        self._have[:] = False
        self._send_commands()

    def _publish_phase(self, tick: int) -> None:
        core = self.core
        self._phase_pub.publish(phase_message(tick_stamp(tick, self.freq), core.phase.name.lower(),
                                              core.phase_start_s, core.finished))

    def _send_commands(self) -> None:
        """Each drone's command for tick self.tick: the phase, its landing
        command and the swarm best, as decided from the previous tick."""
        position, temperature = self._swarm_best
        phase = int(self.core.phase)
        for i in np.flatnonzero(~self.core.lost).tolist():
            self._commands[i] = COMMAND.encode([self.tick, phase, float(self.core.land[i]), position[0],
                                                position[1], temperature])
            self._command_pubs[i].publish(self._commands[i])
        self._waiting_since = self._resent_at = time.monotonic()
        self._first_report_at = None

    def _on_field(self, raw: bytes) -> None:
        self._field_raw = raw

    def _field(self) -> np.ndarray:
        """The newest valid fire field (the initial one before any came)."""
        decoded = None if self._field_raw is None else decode_temperature(self._field_raw, self._field_codec)
        return self._initial_field if decoded is None else decoded[1]

    def _on_watchdog(self) -> None:
        if self.done:
            return
        if not self.started:
            self._try_start()
            return
        # A drone is late, and after drone_timeout_s silent, once others
        # reported this tick: before any report the world may not have
        # started the tick yet. Asking again needs no report: when every
        # command of a tick was lost, no drone can report at all.
        now = time.monotonic()
        pending = ~self._have & ~self.core.lost
        first_tick = self.tick == 0 and self._first_report_at is not None  # a report: the world has started it
        if self._first_report_at is not None and now - self._first_report_at > self.drone_timeout_s:
            silent = np.flatnonzero(pending)
            self.get_logger().error(f"drones silent for {self.drone_timeout_s} s at tick {self.tick}, lost: "
                                    f"{silent.tolist()}")
            self.core.lose(silent)
            self._complete_tick()
        elif now - self._resent_at > qos.ask_again_after(first_tick, self._tick_wall_s):
            # Ask again: the command, and the fire's field through its drops.
            self._resent_at = now
            self.resends += 1
            for i in np.flatnonzero(pending).tolist():
                self._command_pubs[i].publish(self._commands[i])
            if self._drops is not None:
                self._drops_pub.publish(self._drops)

    def results(self) -> dict:
        reports = self.reports if self.reports is not None else reports_of(self._rows)
        return {**mission_results(self.core, reports, self.record, self.ids),
                "supervisor_resends": self.resends}


def main(argv=None) -> int:
    parsed = parse_child_args("stig_mission.supervisor_node", __doc__.splitlines()[0], argv, lambda parser: (
        parser.add_argument("--snapshots", help="write the top views' data here (.npz) at the end")))
    if parsed is None:
        return 2
    args, config = parsed
    with node_process() as process:
        node = process.add(SupervisorNode(config))
        process.spin(until=lambda: node.done)
        if args.snapshots:
            node.record.save(args.snapshots)
        emit("result", {**node.results(), "interrupted": process.interrupted})
    return 0


if __name__ == "__main__":
    sys.exit(main())
