"""The world node: clock master, ground truth.

Lockstep: for tick k the world publishes, stamped k/f, one message on
/lockstep/field with the pose of every drone the tick asks (the flying
ones; on the mission every drone not lost), from which the field shard in
each drone host computes its own drones' signals (shard_node.py), and waits
until every drone has answered with its pose at (k+1)/f (on /drone_poses,
where each host answers for its drones together). Only then does it move to
tick k+1, which it asks at once; it counts the step's collisions and
publishes /clock while the drones compute. The run is therefore a pure
function of the scenario, however the drones are spread over processes.
Tick 0 starts only once every drone host has said that its endpoints have
matched (readiness), so no first message is lost; a late answer is asked
for again, and a drone silent for lockstep.drone_timeout_s is declared lost
and leaves the field.

On the firefighting mission every drone that is not lost gets its signal each
tick (docked and landed drones decide too; only airborne ones emit). The
mission's end is the supervisor's to say, on /mission/phase (published
when the phase changes): the world starts on its first phase, asks tick
k + 1 as soon as tick k is answered, and stops once a phase says the
mission ended with tick k. The answers to tick k + 1 cannot come before
the mission went on past tick k (a host answers only with the command of
tick k + 1, which the supervisor sends only then). It takes /fire/status
for its progress reports only.
"""

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import PointCloud2

from stig_interfaces_py.model.choices import ScenarioKind
from stig_interfaces_py.model.config import max_step, max_ticks
from stig_interfaces_py.model.lockstep import AskRound, LockstepSettings
from stig_interfaces_py.runtime.readiness import WORLD, Announcement, Roster
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import encode_field, read_poses
from stig_interfaces_py.wire.diagnostics import read_phase, status_values
from stig_interfaces_py.wire.stamps import nanoseconds_tick, tick_nanoseconds, tick_stamp
from stig_signal_world.world import SignalWorld

WATCHDOG_PERIOD_S = 0.05
# A drone moves at most v / f in a tick; an answer farther from where the
# world last saw it cannot be the drone's (the factor covers rounding).
_REACH_MARGIN = 1.0 + 1e-9


class WorldNode(Node):
    def __init__(
        self,
        config: dict,
        real_time: bool = False,
        on_progress=None,
        signing: Signing | None = None,
        **node_kwargs,
    ):
        super().__init__("world", **node_kwargs)
        n = config["drones"]
        self.signing = signing or Signing(None, config["freq"])
        self.settings = LockstepSettings.from_config(config)
        self.freq = config["freq"]
        self.world = SignalWorld.from_config(config)
        self.last_tick = max_ticks(config)
        self.real_time = real_time
        self.on_progress = on_progress
        self.done = False
        self.first_tick_wall = None  # time.time() of the first tick
        self.wall_time_s = 0.0
        self.mission = ScenarioKind.of(config).mission
        self.phase = None  # the mission's, as the supervisor last said
        self.burning_area_m2 = None  # as the fire last said
        self.rejected = 0  # lockstep messages rejected as malformed, out of step or out of reach
        # Nodes other than the graph's hosts writing on /drone_poses.
        self.foreign_writers: set[str] = set()
        self.round = AskRound(n, self.settings)
        self.roster = Roster(self, n, self.signing)
        self._phase_tick = -1  # the tick whose end the newest phase message is stamped with
        self._mission_finished = False
        self._bound = 3.0 * config["domain_size"]
        self._reach = max_step(config) * _REACH_MARGIN
        self._altitude = config["swarm"]["altitude"]
        self._dims = config["dimensions"]
        self._next_position = self.world.position.copy()
        self._next_airborne = self.world.airborne.copy()
        self._started_wall = time.monotonic()
        self._loop_started = None
        self._asked = np.zeros(0, dtype=np.int64)  # the drones of the tick in progress
        self._create_endpoints(n)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._watchdog = self.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog, clock=steady)
        self._pacer = (
            self.create_timer(1.0 / self.freq, self._on_pace, clock=steady) if real_time else None
        )
        self._publish_clock()
        # Before the supervisor may start: it waits for this announcement.
        self.ready = Announcement(self, WORLD, lambda: True, self.signing)
        self.ready.poll()  # transient local: a supervisor that comes later still hears it

    def _create_endpoints(self, n: int) -> None:
        """The writer of the tick to the field shards, the reader of the
        hosts' answers, /clock and /world/metrics; on the mission, the
        readers of the phase and the fire's status."""
        signing = self.signing
        self._field_pub = signing.publisher(self, PointCloud2, topics.LOCKSTEP_FIELD, qos.LOCKSTEP)
        self._poses_sub = signing.subscription(
            self, PointCloud2, topics.DRONE_POSES, self._on_poses, qos.lockstep_gather(n)
        )
        self._clock_pub = self.create_publisher(ClockMsg, topics.CLOCK, qos.CLOCK)
        self._metrics_pub = self.create_publisher(
            DiagnosticStatus, topics.WORLD_METRICS, qos.METRICS
        )
        if self.mission:
            signing.subscription(
                self,
                DiagnosticArray,
                topics.MISSION_PHASE,
                self._on_phase,
                qos.PHASE_READER,
                raw=False,
            )
            self.create_subscription(
                DiagnosticStatus, topics.FIRE_STATUS, self._on_fire_status, qos.METRICS
            )

    @property
    def resends(self) -> int:
        return self.round.resends

    # -- start-up ---------------------------------------------------------
    def _ready(self) -> np.ndarray:
        """Each drone that may be asked: its host said it is ready, and the
        world's reader of /drone_poses and writer of /lockstep/field have
        matched as many ends as there are ready hosts."""
        hosts = len(self.roster.hosts)
        matched = (
            self._poses_sub.get_publisher_count() >= hosts > 0
            and self._field_pub.get_subscription_count() >= hosts
        )
        return self.roster.drones & matched

    def _try_start(self) -> None:
        if self.mission and self._phase_tick < 0:
            return  # the supervisor is not ready yet
        ready = self._ready()
        if not ready.all():
            if time.monotonic() - self._started_wall < self.settings.startup_timeout_s:
                return
            missing = np.flatnonzero(~ready)
            self.get_logger().error(
                f"drones not ready after {self.settings.startup_timeout_s} s, lost: "
                f"{missing.tolist()}"
            )
            self.world.lose(missing)
        self.first_tick_wall = time.time()
        self._loop_started = time.perf_counter()
        self._ask()

    # -- the lockstep -----------------------------------------------------
    def _ask(self) -> None:
        """Publishes tick k to the field shards: every drone asked, where
        it is and whether it emits."""
        asked = np.flatnonzero(~self.world.lost) if self.mission else self.world.flying
        if self._finish_if_over(asked):
            return
        self._asked = asked
        self._publish_field(np.ones(len(asked), dtype=bool))
        self.round.start(asked)  # once it is out: answers run only after this callback

    def _publish_field(self, again: np.ndarray) -> None:
        """The tick in progress, asking the drones where `again` (as the
        tick's asked drones) holds; the same poses each time, so that a
        shard that missed the first computes the same signals."""
        asked = self._asked
        self._field_pub.publish(
            encode_field(
                asked,
                self.world.position[asked],
                self.world.airborne[asked],
                again,
                self._altitude,
                tick_nanoseconds(self.world.tick, self.freq),
            )
        )

    def _reject(self, why: str) -> None:
        self.rejected += 1
        self.get_logger().error(
            f"rejected a /drone_poses message: {why}", throttle_duration_sec=1.0
        )

    def _on_poses(self, msg: bytes) -> None:
        poses = read_poses(msg, len(self.world.position), self._bound)
        if poses is None:
            self._reject(
                "malformed, non-finite, out of range, or naming a drone twice or one that does "
                "not exist"
            )
            return
        stamp, ids, xyz = poses
        tick = nanoseconds_tick(stamp, self.freq)
        if tick != self.world.tick + 1:
            if tick > self.world.tick + 1:
                self._reject(
                    f"stamped for tick {tick - 1}, ahead of the world's tick {self.world.tick}"
                )
            return  # an answer to an earlier tick, repeated
        if not self._reachable(ids, xyz):
            self._reject(
                "a pose no drone can reach in one tick, or at an altitude it cannot have (in "
                "the plane neither 0 nor flight's; in 3D below the ground)"
            )
            return
        fresh = self.round.pending[ids]
        self._next_position[ids[fresh]] = xyz[fresh, : self._dims]
        self._next_airborne[ids[fresh]] = xyz[fresh, 2] > 0.0
        self.round.take(ids)
        self._complete_if_answered()

    def _reachable(self, ids: np.ndarray, xyz: np.ndarray) -> bool:
        """Whether each pose is one the drone can have flown to in a tick:
        within v / f across; in the plane at flight altitude or 0; in 3D not
        below the ground and within v / f of its height unless it takes off
        or lands (the 3D crossing lands where it is, a take-off starts at the
        ground clearance)."""
        before = self.world.position[ids]
        gap = xyz[:, :2] - before[:, :2]
        across = gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1] <= self._reach * self._reach
        if self._dims == 2:
            z = xyz[:, 2]
            return bool(np.all(across & ((z == 0.0) | (z == self._altitude))))
        climb = np.abs(xyz[:, 2] - before[:, 2]) <= self._reach
        flew = (xyz[:, 2] > 0.0) & self.world.airborne[ids]
        return bool(np.all(across & (xyz[:, 2] >= 0.0) & (climb | ~flew)))

    def _on_phase(self, msg: DiagnosticArray) -> None:
        phase = read_phase(msg)
        if phase is None:
            self.get_logger().error(
                "rejected a /mission/phase message that is not the supervisor's"
            )
            return
        stamp, self.phase, self._mission_finished = phase
        self._phase_tick = nanoseconds_tick(stamp, self.freq)
        self._complete_if_answered()

    def _on_fire_status(self, msg: DiagnosticStatus) -> None:
        self.burning_area_m2 = float(status_values(msg).get("burning_area_m2", "nan"))

    def _complete_if_answered(self) -> None:
        """Completes the tick once every drone answered, and asks the next
        one at once: the step's collisions, /clock and the progress report
        come while the drones compute it.

        On the mission the world asks tick k + 1 before the supervisor has
        decided on tick k, so that its decision and the next tick's signals,
        moves and fire readings run side by side; if the supervisor's phase
        says the mission ended with tick k, the world stops there and tick
        k + 1 never completes (no host answers it without the command of
        tick k + 1)."""
        if self.done:
            return
        if self._mission_over():
            self.stop()
            return
        if not self.round.complete:
            return
        self.round.close()
        step = self.world.move(self._next_position, self._next_airborne)
        if not self.real_time and not self._mission_over():
            self._ask()
        self.world.count_collisions(step)
        self._publish_clock()
        if self.on_progress is not None:
            self.on_progress(self)
        if self._mission_over():
            self.stop()

    def _mission_over(self) -> bool:
        """Whether the supervisor said the mission ended with the tick just completed."""
        return self._mission_finished and self.world.tick >= self._phase_tick

    def _on_pace(self) -> None:
        if self._loop_started is not None and not self.round.open and not self.done:
            self._ask()

    def _on_watchdog(self) -> None:
        if self.done:
            return
        if self._loop_started is None:
            self._try_start()
            return
        due = self.round.due()
        if due is None:
            return
        action, drones = due
        if action == "lose":
            self.get_logger().error(
                f"drones silent for {self.round.drone_timeout_s:.3g} s at tick {self.world.tick}, "
                f"lost: {drones.tolist()}"
            )
            self.world.lose(drones)
            self._complete_if_answered()
        else:
            self._publish_field(np.isin(self._asked, drones))

    def _finish_if_over(self, asked: np.ndarray) -> bool:
        if len(asked) and self.world.tick < self.last_tick:
            return False
        self.stop()
        return True

    def stop(self) -> None:
        """Ends the tick loop (at the end of the run, or when interrupted)."""
        if not self.done and self._loop_started is not None:
            self.wall_time_s = time.perf_counter() - self._loop_started
        self.done = True

    # -- outputs ----------------------------------------------------------
    def _publish_clock(self) -> None:
        msg = ClockMsg()
        msg.clock = tick_stamp(self.world.tick, self.freq)
        self._clock_pub.publish(msg)

    def check_writers(self) -> None:
        """Notes nodes that are not the graph's drone hosts writing on
        /drone_poses: their messages cannot be told from the hosts' (rclpy
        does not tell a callback which writer a message came from)."""
        if self._loop_started is None or self._poses_sub.get_publisher_count() <= len(
            self.roster.hosts
        ):
            return
        new = self.roster.unknown_writers(topics.DRONE_POSES) - self.foreign_writers
        for name in sorted(new):
            self.get_logger().error(
                f"{name} writes on {topics.DRONE_POSES} and is not one of this graph's drone "
                "hosts: a well-formed answer of its could change the run"
            )
        self.foreign_writers |= new

    def publish_metrics(self) -> None:
        w = self.world
        values = {
            "tick": w.tick,
            "sim_time_s": w.tick / self.freq,
            "collisions": w.collisions.total,
            "flying": len(w.flying),
            "lost": int(w.lost.sum()),
        }
        self._metrics_pub.publish(
            DiagnosticStatus(
                level=DiagnosticStatus.OK,
                name="world",
                message="running" if not self.done else "finished",
                values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
            )
        )

    def summary(self) -> dict:
        wall = (
            self.wall_time_s
            if self.done
            else time.perf_counter() - (self._loop_started or time.perf_counter())
        )
        completed = self._mission_finished if self.mission else self.world.finished
        return {
            **self.world.summary(self.freq, wall, completed=completed),
            "resends": self.resends,
            "rejected": self.rejected,
            "foreign_writers": sorted(self.foreign_writers),
        }
