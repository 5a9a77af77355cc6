"""The mission supervisor node: the phase machine of stig_mission.supervisor
on the drones' reports, in the lockstep.

    python -m stig_mission.supervisor_node --config RUN/scenario.yaml
        [--snapshots RUN/snapshots.npz]
    (installed as `stig-supervisor`; `ros2 run stig_mission supervisor`)

Each tick k it waits for every drone's report of tick k (each host sends one
/drone_reports table for its drones, std_msgs/Float64MultiArray,
records.REPORT_FIELDS), then, in this order:
- publishes the tick's water drops, gathered from the reports, as one
  /fire/water_drops message (sensor_msgs/PointCloud2), empty if none: the
  fire steps on it, so it must come every tick;
- updates the phase machine and the swarm best, and, when the phase changed
  or the mission is over, publishes /mission/phase
  (diagnostic_msgs/DiagnosticArray, stamped (k+1)/f; reliable, transient
  local, so a reader that joins later gets the phase in force), which also
  tells the world and the fire when the mission is over;
- sends every host the /mission/command for tick k+1 (phase, swarm best,
  and one landing flag per drone; wire.tables.command_message).

It starts (the commands and the phase of tick 0) once every drone host and
the fire have said they are ready. It never sees the fire's ground truth:
/fire/temperature is read only for the pictures. A report that is
malformed, non-finite, out of range or out of step is logged and dropped.
Late reports are asked for again (the command, which a host that has
answered repeats its reports for); a drone silent for
lockstep.drone_timeout_s after the tick's first report is lost and no
longer counts.

Prints JSON lines like the world: {"result": ...} at the end (the mission's
entries of results.json).
"""

import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray

from stig_interfaces_py.model.config import max_ticks
from stig_interfaces_py.model.lockstep import AskRound, LockstepSettings
from stig_interfaces_py.model.places import FieldGrid, starts_and_goals
from stig_interfaces_py.model.records import (
    COMMAND,
    NO_SWARM_BEST,
    REPORT,
    DroneReports,
    report_problem,
)
from stig_interfaces_py.runtime.process import (
    Part,
    declare_run_parameters,
    run_node_process,
    spin_parts,
)
from stig_interfaces_py.runtime.readiness import Roster
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import encode_drops
from stig_interfaces_py.wire.diagnostics import phase_message, status_values
from stig_interfaces_py.wire.images import ImageCodec, decode_temperature
from stig_interfaces_py.wire.stamps import nanoseconds_tick, tick_nanoseconds, tick_stamp
from stig_interfaces_py.wire.tables import encode_command, read_reports, reports_tick
from stig_mission.results import MissionRecord, Timeline, mission_results
from stig_mission.supervisor import Supervisor

WATCHDOG_PERIOD_S = 0.05


class SupervisorNode(Node):
    def __init__(self, config: dict, signing: Signing | None = None, **node_kwargs):
        super().__init__("supervisor", **node_kwargs)
        n = config["drones"]
        signing = self.signing = signing or Signing(None, config["freq"])
        self.settings = LockstepSettings.from_config(config)
        self.freq = config["freq"]
        self.period_s = 1.0 / self.freq
        self.ids = np.arange(n)
        self.core = Supervisor.from_config(config)
        self.last_tick = max_ticks(config)
        self.tick = 0  # the tick whose reports it waits for
        self.started = False
        self.done = False
        self.rejected = 0
        self.foreign_writers: set[str] = set()
        self.round = AskRound(n, self.settings)
        self.roster = Roster(self, n, signing)
        self._bound = 3.0 * config["domain_size"]
        self._rows = np.zeros(n, dtype=REPORT)  # each drone's newest report
        self.reports = None  # the reports the phase machine last took
        self._swarm_best = NO_SWARM_BEST
        grid = FieldGrid.from_config(config)
        self._field_raw = None  # the newest field as it came, decoded only for a snapshot
        self._field_codec = ImageCodec(*grid.shape)
        self._ambient_field = np.full(grid.shape, grid.ambient_k)
        self._fire_status = dict.fromkeys(Timeline.FIRE_STATUS_KEYS, float("nan"))
        self.record = MissionRecord(config["domain_size"], starts_and_goals(config)[0], self.freq)
        self._phase = None  # (name, start, finished) as last published
        self._command = None  # the current tick's command, kept for asking again
        self._drops = None  # the last drops message, kept for asking again
        self._created = time.monotonic()

        self._command_pub = signing.publisher(
            self, Float64MultiArray, topics.MISSION_COMMAND, qos.LOCKSTEP
        )
        self._reports_sub = signing.subscription(
            self,
            Float64MultiArray,
            topics.DRONE_REPORTS,
            self._on_reports,
            qos.lockstep_gather(n),
            tick_of=reports_tick,
        )
        self._drops_pub = signing.publisher(
            self, PointCloud2, topics.FIRE_WATER_DROPS, qos.LOCKSTEP
        )
        self._phase_pub = signing.publisher(self, DiagnosticArray, topics.MISSION_PHASE, qos.PHASE)
        self.create_subscription(
            Image, topics.FIRE_TEMPERATURE, self._on_field, qos.FIELD, raw=True
        )
        self.create_subscription(
            DiagnosticStatus, topics.FIRE_STATUS, self._on_fire_status, qos.METRICS
        )
        self.create_timer(
            WATCHDOG_PERIOD_S, self._on_watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    @property
    def resends(self) -> int:
        return self.round.resends

    # -- start-up ---------------------------------------------------------
    def _ready(self) -> bool:
        hosts = len(self.roster.hosts)
        return (
            self.roster.drones.all()
            and self.roster.fire
            and self.roster.world
            and self._drops_pub.get_subscription_count() > 0
            and self._reports_sub.get_publisher_count() >= hosts
            and self._command_pub.get_subscription_count() >= hosts
        )

    def _try_start(self) -> None:
        if not self._ready():
            if time.monotonic() - self._created < self.settings.startup_timeout_s:
                return
            if not self.roster.world:
                self.get_logger().error("the world never said it was ready")
            if not self.roster.fire:
                self.get_logger().error(
                    "the fire node never said it was ready (it waits for every drone's host): "
                    "its first answers may have to be asked for again"
                )
            missing = np.flatnonzero(~self.roster.drones)
            if len(missing):
                self.get_logger().error(
                    f"drones not ready after {self.settings.startup_timeout_s} s, lost: "
                    f"{missing.tolist()}"
                )
                self.core.lose(missing)
        self.started = True
        self._send_command()
        self._publish_phase(0)  # the world starts on it

    # -- the lockstep -----------------------------------------------------
    def _reject(self, why: str) -> None:
        self.rejected += 1
        self.get_logger().error(
            f"rejected a {topics.DRONE_REPORTS} message: {why}", throttle_duration_sec=1.0
        )

    def _on_reports(self, msg: bytes) -> None:
        rows = read_reports(msg)
        problem = (
            "malformed or non-finite"
            if rows is None
            else report_problem(rows, len(self.ids), self._bound)
        )
        if problem is not None:
            self._reject(problem)
            return
        if self.done or not self.started or len(rows) == 0:
            return
        if rows["tick"].max() > self.tick:
            self._reject(
                f"reports of tick {int(rows['tick'].max())}, ahead of the supervisor's tick "
                f"{self.tick}"
            )
            return
        rows = rows[rows["tick"] == self.tick]  # the others repeat earlier ticks
        ids = rows["drone"].astype(np.int64)
        fresh = self.round.pending[ids]
        self._rows[ids[fresh]] = rows[fresh]
        self.round.take(ids)
        if self.round.complete:
            self._complete_tick()

    def _complete_tick(self) -> None:
        self.round.close()
        k = self.tick
        time_s = (k + 1) * self.period_s  # the in-process engine's arithmetic, to the bit
        rows, present = self._rows, ~self.core.lost
        pour = (rows["drop_kg"] > 0.0) & present
        self._drops = encode_drops(
            np.column_stack([rows["x"][pour], rows["y"][pour], rows["drop_kg"][pour]]),
            tick_nanoseconds(k + 1, self.freq),
        )
        self._drops_pub.publish(self._drops)
        self.reports = DroneReports.of_rows(rows)
        self.core.update(time_s, self.reports)
        self._swarm_best = self.core.swarm_best(self.reports)
        self.record.add(time_s, self.core, self.reports, self._fire)
        self.tick = k + 1
        self._publish_phase(self.tick)
        if self.core.finished or self.tick >= self.last_tick:
            self.done = True
            return
        self._send_command()

    def _publish_phase(self, tick: int) -> None:
        """The phase at tick `tick`, if it is not the one last published: no
        reader needs the same phase every tick (the hosts' answers to tick
        k + 1 already tell the world that the mission went on after tick k),
        and a reliable message a tick, made and read as message objects, cost
        the supervisor, the world and the fire CPU on the lockstep's path."""
        core = self.core
        phase = (core.phase.name.lower(), core.phase_start_s, core.finished)
        if phase == self._phase:
            return
        self._phase = phase
        self._phase_pub.publish(phase_message(tick_stamp(tick, self.freq), *phase))

    def _send_command(self) -> None:
        """The command for tick self.tick: the phase, the swarm best and the
        landing commands, as decided from the previous tick."""
        position, temperature = self._swarm_best
        command = np.zeros(1, dtype=COMMAND)
        command["tick"], command["phase"] = self.tick, int(self.core.phase)
        command["swarm_best_x"], command["swarm_best_y"], command["swarm_best_k"] = (
            position[0],
            position[1],
            temperature,
        )
        self._command = encode_command(command, self.core.land)
        self._command_pub.publish(self._command)
        # Before any report the world may not have started the tick: the loss
        # clock waits for the first.
        self.round.start(np.flatnonzero(~self.core.lost), loss_clock=False)

    def _on_field(self, raw: bytes) -> None:
        self._field_raw = raw

    def _on_fire_status(self, msg: DiagnosticStatus) -> None:
        texts = status_values(msg)
        self._fire_status = {
            k: float(texts[k] == "true") if k == "extinguished" else float(texts[k])
            for k in Timeline.FIRE_STATUS_KEYS
        }

    def _fire(self) -> tuple[int, np.ndarray, dict]:
        """The newest valid fire field (an ambient one at tick 0 before any
        came) with its tick, and the newest fire status: outside the
        lockstep, they may be a few ticks older than the tick just completed."""
        decoded = (
            None
            if self._field_raw is None
            else decode_temperature(self._field_raw, self._field_codec)
        )
        if decoded is None:
            return 0, self._ambient_field, self._fire_status
        return nanoseconds_tick(decoded[0], self.freq), decoded[1], self._fire_status

    def _on_watchdog(self) -> None:
        if self.done:
            return
        if not self.started:
            self._try_start()
            return
        due = self.round.due()
        if due is None:
            return
        action, drones = due
        if action == "lose":
            self.get_logger().error(
                f"drones silent for {self.round.drone_timeout_s:.3g} s at tick {self.tick}, lost: "
                f"{drones.tolist()}"
            )
            self.core.lose(drones)
            self._complete_tick()
        else:
            # Ask again: the command (a host that has answered repeats its
            # reports), and the fire's field through its drops. Asking needs
            # no report: when every command of a tick was lost, no host can report.
            self._command_pub.publish(self._command)
            if self._drops is not None:
                self._drops_pub.publish(self._drops)

    def check_writers(self) -> None:
        """Notes nodes that are not the graph's drone hosts writing on
        /drone_reports, once every host has said who it is (the start)."""
        if not self.started or self._reports_sub.get_publisher_count() <= len(self.roster.hosts):
            return
        new = self.roster.unknown_writers(topics.DRONE_REPORTS) - self.foreign_writers
        for name in sorted(new):
            self.get_logger().error(
                f"{name} writes on {topics.DRONE_REPORTS} and is not one of this graph's drone "
                "hosts: a well-formed report of its could change the run"
            )
        self.foreign_writers |= new

    def results(self) -> dict:
        reports = self.reports if self.reports is not None else DroneReports.of_rows(self._rows)
        return {
            **mission_results(self.core, reports, self.record, self.ids),
            "supervisor_resends": self.resends,
            "supervisor_rejected": self.rejected,
            "supervisor_foreign_writers": sorted(self.foreign_writers),
        }


def add_arguments(parser) -> None:
    parser.add_argument("--snapshots", help="write the top views' data here (.npz) at the end")


def start(process, args, config) -> Part:
    """The supervisor node on `process`; its result (and the snapshots
    written) once the mission is over."""
    node = process.add(SupervisorNode(config, signing=process.signing))
    declare_run_parameters(node, config, args.config)
    last_check = [0.0]

    def check_writers() -> None:
        if time.monotonic() - last_check[0] > 1.0:
            last_check[0] = time.monotonic()
            node.check_writers()

    def finish(_error) -> dict:
        if args.snapshots:
            node.record.save(args.snapshots)
        return node.results()

    return Part(finish, done=lambda: node.done, poll=check_writers)


def run(process, args, config) -> dict:
    return spin_parts(process, [start(process, args, config)])


def main(argv=None) -> int:
    return run_node_process(
        "stig_mission.supervisor_node", __doc__.splitlines()[0], run, argv, add_arguments
    )


if __name__ == "__main__":
    sys.exit(main())
