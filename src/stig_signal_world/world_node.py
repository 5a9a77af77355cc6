"""The world node: clock master, signal field, ground truth.

Lockstep: for tick k the world publishes each flying drone's stencil samples
on /drone_NNN/signal, stamped k/f, and waits until every one has answered
with its pose at (k+1)/f (on /drone_poses, where each host answers for its
drones together). Only then does it count collisions, publish /clock and
move to tick k+1. The run is therefore a pure function of the scenario,
however the drones are spread over processes. An answer that is
late is asked for again; a drone silent for `drone_timeout` is declared lost
and leaves the field.

On the firefighting mission every drone that is not lost gets its signal each
tick (docked and landed drones decide too; only airborne ones emit), and a
tick is complete only when the supervisor's /mission/phase for its end has
come as well: the mission's end is the supervisor's to say. The world takes
the phase and /fire/status for its progress reports only.
"""

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Image, PointCloud2

from stig_interfaces_py import qos, topics
from stig_interfaces_py.conversions import (encode_stencil, nanoseconds_tick, read_phase, read_poses,
                                            tick_nanoseconds, tick_stamp)
from stig_mission.factory import max_ticks, signal_world

PUBLISH_CHUNKS = 4
WATCHDOG_PERIOD_S = 0.05


class WorldNode(Node):
    def __init__(self, config: dict, real_time: bool = False, on_progress=None,
                 startup_timeout_s: float = 120.0, drone_timeout_s: float = 3.0, **node_kwargs):
        """startup_timeout_s: wall time for every drone to be discovered;
        drone_timeout_s: wall time a drone may stay silent before it is lost."""
        super().__init__("world", **node_kwargs)
        self.startup_timeout_s = startup_timeout_s
        self.drone_timeout_s = drone_timeout_s
        self.config = config
        self.freq = config["freq"]
        self.world = signal_world(config)
        self.last_tick = max_ticks(config)
        self.real_time = real_time
        self.on_progress = on_progress
        self.done = False
        self.first_tick_wall = None  # time.time() of the first tick
        self.wall_time_s = 0.0
        self.resends = 0  # ticks at which a late answer was asked for again
        self.mission = config["scenario"] == "firefighting"
        self.phase = None  # the mission's, as the supervisor last said
        self.burning_area_m2 = None  # as the fire last said
        self._phase_tick = -1  # the tick whose end the newest phase message is stamped with
        self._mission_finished = False
        self._tick_wall_s = 0.0  # moving average of a tick's wall time
        n = config["drones"]
        self._bound = 3.0 * config["domain_size"]
        self._next_position = self.world.position.copy()
        self._next_airborne = self.world.airborne.copy()
        self._pending = np.zeros(n, dtype=bool)
        self._pending_count = 0
        self._open = False  # a tick was asked and is not complete yet
        self._asked_at = 0.0
        self._resent_at = 0.0
        self._started_wall = time.monotonic()
        self._loop_started = None
        self._signals = [b""] * n  # the serialized signal of the current tick, kept for re-sends
        self._signal_pubs = topics.per_drone_publishers(self, Image, topics.SIGNAL, n, qos.LOCKSTEP)
        self._poses_sub = self.create_subscription(PointCloud2, topics.DRONE_POSES, self._on_poses,
                                                   qos.lockstep_gather(n))
        self._clock_pub = self.create_publisher(ClockMsg, topics.CLOCK, qos.CLOCK)
        self._metrics_pub = self.create_publisher(DiagnosticStatus, topics.WORLD_METRICS, qos.METRICS)
        if self.mission:
            self.create_subscription(DiagnosticArray, topics.MISSION_PHASE, self._on_phase, qos.PHASE)
            self.create_subscription(DiagnosticStatus, topics.FIRE_STATUS, self._on_fire_status, qos.METRICS)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._watchdog = self.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog, clock=steady)
        self._pacer = self.create_timer(1.0 / self.freq, self._on_pace, clock=steady) if real_time else None
        self._publish_clock()

    # -- start-up ---------------------------------------------------------
    def _discovered(self) -> np.ndarray:
        """Each drone whose signal reader is matched, once some host's answers
        are too (one not matched yet is asked again at the first tick)."""
        answers_matched = self._poses_sub.get_publisher_count() > 0
        return np.array([answers_matched and p.get_subscription_count() > 0 for p in self._signal_pubs])

    def _try_start(self) -> None:
        if self.mission and self._phase_tick < 0:
            return  # the supervisor is not ready yet
        discovered = self._discovered()
        if not discovered.all():
            if time.monotonic() - self._started_wall < self.startup_timeout_s:
                return
            missing = np.flatnonzero(~discovered)
            self.get_logger().error(f"drones never discovered, lost: {missing.tolist()}")
            self.world.lose(missing)
        self.first_tick_wall = time.time()
        self._loop_started = time.perf_counter()
        self._ask()

    # -- the lockstep -----------------------------------------------------
    def _ask(self) -> None:
        """Publishes tick k's samples to every flying drone.

        The samples go out in chunks, each published as soon as it is
        computed, in an order that visits every host's drone range early, so
        the hosts work while the world still computes and publishes. Each
        point's field is summed over the same emitters in the same order as in
        one call, so chunking changes no bit.
        """
        flying = self.world.flying
        asked = np.flatnonzero(~self.world.lost) if self.mission else flying
        if self._finish_if_over(asked):
            return
        stamp = tick_nanoseconds(self.world.tick, self.freq)
        self._pending[asked] = True
        self._pending_count = len(asked)
        self._open = True
        self._asked_at = self._resent_at = time.monotonic()
        emitters = self.world.position[flying]
        order = asked[self._spread_order(len(asked))]
        for chunk in np.array_split(order, min(PUBLISH_CHUNKS, len(order))):
            samples = self.world.samples_at(chunk, emitters)
            for row, i in enumerate(chunk.tolist()):
                self._signals[i] = encode_stencil(samples[row], stamp)
                self._signal_pubs[i].publish(self._signals[i])
        if self.world.tick == 0:  # a first measure of a tick, for asking again
            self._tick_wall_s = time.monotonic() - self._asked_at

    @staticmethod
    def _spread_order(n: int) -> np.ndarray:
        """0, s, 2s, ..., 1, 1 + s, ...: with stride s = ceil(n / 8), the first
        messages reach every one of up to 8 contiguous drone ranges."""
        stride = -(-n // 8)
        return np.argsort(np.arange(n) % stride, kind="stable")

    def _on_poses(self, msg: PointCloud2) -> None:
        poses = read_poses(msg, len(self._pending), self._bound)
        if poses is None:
            self.get_logger().error("rejected /drone_poses message: malformed, non-finite, out of range, "
                                    "or naming a drone twice or one that does not exist")
            return
        stamp, ids, xyz = poses
        if nanoseconds_tick(stamp, self.freq) != self.world.tick + 1:
            return  # an answer to an earlier tick, repeated
        fresh = self._pending[ids]
        ids, xyz = ids[fresh], xyz[fresh]
        self._next_position[ids] = xyz[:, :2]
        self._next_airborne[ids] = xyz[:, 2] > 0.0
        self._pending[ids] = False
        self._pending_count -= len(ids)
        self._complete_if_answered()

    def _on_phase(self, msg: DiagnosticArray) -> None:
        phase = read_phase(msg)
        if phase is None:
            self.get_logger().error("rejected a /mission/phase message that is not the supervisor's")
            return
        stamp, self.phase, self._mission_finished = phase
        self._phase_tick = nanoseconds_tick(stamp, self.freq)
        self._complete_if_answered()

    def _on_fire_status(self, msg: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.burning_area_m2 = float(values.get("burning_area_m2", "nan"))

    def _complete_if_answered(self) -> None:
        """Completes the tick once every drone answered and, on the mission,
        the supervisor decided the tick's phase."""
        if not self._open or self._pending_count or self.done:
            return
        if self.mission and self._phase_tick < self.world.tick + 1:
            return
        self._complete_tick()

    def _complete_tick(self) -> None:
        self._open = False
        self._tick_wall_s += 0.1 * (time.monotonic() - self._asked_at - self._tick_wall_s)
        self.world.advance(self._next_position, self._next_airborne)
        self._publish_clock()
        if self.on_progress is not None:
            self.on_progress(self)
        if self._mission_finished:
            self.stop()
        elif not self.real_time:
            self._ask()

    def _on_pace(self) -> None:
        if self._loop_started is not None and not self._open and not self.done:
            self._ask()

    def _on_watchdog(self) -> None:
        if self.done:
            return
        if self._loop_started is None:
            self._try_start()
            return
        if self._pending_count == 0:
            return
        now = time.monotonic()
        if now - self._asked_at > self.drone_timeout_s:
            silent = np.flatnonzero(self._pending)
            self.get_logger().error(f"drones silent for {self.drone_timeout_s} s at tick {self.world.tick}, lost: "
                                    f"{silent.tolist()}")
            self.world.lose(silent)
            self._pending[:] = False
            self._pending_count = 0
            self._complete_if_answered()
        elif now - self._resent_at > qos.ask_again_after(self.world.tick == 0, self._tick_wall_s):
            self._resent_at = now
            self.resends += 1
            for i in np.flatnonzero(self._pending):
                self._signal_pubs[i].publish(self._signals[i])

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

    def publish_metrics(self) -> None:
        w = self.world
        values = {"tick": w.tick, "sim_time_s": w.tick / self.freq, "collisions": w.collisions.count,
                  "flying": len(w.flying), "lost": int(w.lost.sum())}
        self._metrics_pub.publish(DiagnosticStatus(
            level=DiagnosticStatus.OK, name="world", message="running" if not self.done else "finished",
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()]))

    def summary(self) -> dict:
        wall = self.wall_time_s if self.done else time.perf_counter() - (self._loop_started or time.perf_counter())
        completed = self._mission_finished if self.mission else self.world.finished
        return {**self.world.summary(self.freq, wall, completed=completed), "resends": self.resends}
