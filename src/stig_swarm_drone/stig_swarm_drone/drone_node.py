"""Drone nodes: each hears only its own sampled field; its host answers for
it with its next pose.

A drone node never receives another drone's position: its only input is
/drone_NNN/signal. Each signal is one lockstep tick; the answer is the
drone's pose one control period later. A repeated signal (the world asks
again when an answer is late) gets the same answer, and never steps the
drone again.

The drone nodes of one process belong to a host, which runs their control
steps for a tick in one vectorised call of the same core the in-process
engine uses (each drone's row computes to the same bits alone or in a
batch), and answers for all of them in one message on /drone_poses. Per
message, rclpy and Fast DDS cost more CPU than a drone's whole control step,
and the world, which receives every answer, is the lockstep's serial part:
one answer per host instead of one per drone halves a tick's CPU. Every
drone is still its own node with its own signal topic.
"""

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image, PointCloud2

from stig_interfaces_py.model.lockstep import Collect, LockstepSettings
from stig_interfaces_py.model.places import stencil_shape
from stig_interfaces_py.runtime.process import LEAN_NODE
from stig_interfaces_py.runtime.readiness import HOST, Announcement
from stig_interfaces_py.runtime.signing import Signing, type_name
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import POSE_POINT, encode_cloud, pose_altitude
from stig_interfaces_py.wire.images import decode_stencil, decode_stencils, stencil_stamp
from stig_interfaces_py.wire.signatures import Refusal, TopicSignature, check_all
from stig_interfaces_py.wire.stamps import (
    STAMP_BYTES,
    nanoseconds_tick,
    serialized_stamp,
    tick_nanoseconds,
)
from stig_swarm_drone.drones import DroneGroup


class DroneNode(Node):
    """One drone's messaging: its signal in; its host answers."""

    def __init__(self, host: "Host", row: int, drone_id: int, **node_kwargs):
        super().__init__(
            "drone", namespace=topics.drone_namespace(drone_id), **LEAN_NODE, **node_kwargs
        )
        self._host = host
        self._row = row
        # Raw: its host checks the tick's signals, signatures included, together.
        self.signal = self.create_subscription(
            Image, topics.SIGNAL, self._on_signal, qos.LOCKSTEP, raw=True
        )

    def _on_signal(self, raw: bytes) -> None:
        self._host.submit(self._row, raw)

    def reject(self) -> None:
        self.get_logger().error(
            "rejected malformed signal (non-finite, negative, or not the stencil's 64FC1 Image)",
            throttle_duration_sec=1.0,
        )

    def refuse(self, reason: Refusal) -> None:
        self._host.signing.refused[reason] += 1
        self.get_logger().error(
            f"refused a {self.signal.topic_name} message: {reason.value}",
            throttle_duration_sec=1.0,
        )


class PoseAnswers:
    """A host's answers to the world on /drone_poses: a PointCloud2 per tick,
    one point (x, y, z, drone) per drone it stepped, its pose one period
    later. A drone asked again gets its answer again, alone."""

    def __init__(
        self, node: Node, ids: np.ndarray, freq: float, flight_altitude: float, signing: Signing
    ):
        self.publisher = signing.publisher(node, PointCloud2, topics.DRONE_POSES, qos.LOCKSTEP)
        self._freq = freq
        self._flight_altitude = flight_altitude
        self.tick = np.full(len(ids), -1)  # each drone's last answered tick
        self._poses = np.zeros(len(ids), dtype=POSE_POINT)
        self._poses["drone"] = ids

    def publish(
        self, tick: int, rows: np.ndarray, position: np.ndarray, airborne: np.ndarray
    ) -> None:
        """Answers tick `tick` for the drones at `rows`: (k, D) positions, (k,) airborne."""
        poses = self._poses
        poses["x"][rows], poses["y"][rows], poses["z"][rows] = (
            position[:, 0],
            position[:, 1],
            pose_altitude(position, airborne, self._flight_altitude),
        )
        self.tick[rows] = tick
        self.publisher.publish(encode_cloud(poses[rows], tick_nanoseconds(tick + 1, self._freq)))

    def repeat(self, row: int, tick: int) -> None:
        """Answers `row` again if its last answer was to `tick`."""
        if self.tick[row] == tick:
            self.publisher.publish(
                encode_cloud(self._poses[row : row + 1], tick_nanoseconds(tick + 1, self._freq))
            )


class Host:
    """The drone nodes of one process, their control state and their tick.

    All the host's drones work on the same tick. Signals for it are
    collected until every drone expected has one, then stepped together. A
    drone whose signal is still missing lockstep.hold_up_s after the first
    of the tick came (the world has stopped asking it: declared lost) is
    dropped, and the others go on; a dropped drone answers nothing more.
    """

    def __init__(
        self, config: dict, ids, drones: DroneGroup, signing: Signing | None, **node_kwargs
    ):
        ids = np.asarray(list(ids), dtype=np.int64)
        self.drones = drones
        self.signing = signing or Signing(None, config["freq"])
        self.freq = config["freq"]
        self.altitude = config["swarm"]["altitude"]
        self._work_on(0)  # self.tick: the tick being worked on
        self.dropped = np.zeros(len(ids), dtype=bool)
        dims = config["dimensions"]
        self.nodes = [DroneNode(self, row, int(i), **node_kwargs) for row, i in enumerate(ids)]
        self.host_node = Node(topics.host_node_name(ids[0], ids[-1]), **node_kwargs)
        self.answers = PoseAnswers(self.host_node, ids, self.freq, self.altitude, self.signing)
        self.signals = Collect(len(ids), LockstepSettings.from_config(config))
        self._dims = dims
        self._raw_signals: list[bytes | None] = [None] * len(ids)
        # Signed: each drone's signature, and the signals of the tick that
        # came after its first, in case the first is refused.
        self._signatures = (
            None
            if self.signing.key is None
            else [
                TopicSignature(self.signing.key, node.signal.topic_name, type_name(Image))
                for node in self.nodes
            ]
        )
        self._later: list[list[bytes]] = [[] for _ in ids]
        self._samples = np.zeros((len(ids), *stencil_shape(dims)))
        self.ready = Announcement(self.host_node, HOST, self.matched, self.signing, drones=ids)
        self._plan()

    @property
    def all_nodes(self) -> list[Node]:
        return [*self.nodes, self.host_node]

    def matched(self) -> bool:
        """Every endpoint of the host's own has matched its other end."""
        return self.answers.publisher.get_subscription_count() > 0 and all(
            node.signal.get_publisher_count() > 0 for node in self.nodes
        )

    def expected(self) -> np.ndarray:
        """The drones that get a signal this tick."""
        raise NotImplementedError

    def _plan(self) -> None:
        """The signals the tick waits for (a count, so that a signal costs O(1))."""
        self.waiting_for = self.expected()
        self.missing = int(np.count_nonzero(self.waiting_for & ~self.signals.has))

    def submit(self, row: int, raw: bytes) -> None:
        """A drone's signal, serialized; those of the tick are checked in
        full, signatures included, once they have all come. One stamped as
        the world stamps the tick is taken on a byte comparison: this runs
        for every signal (the stamp lies before the signature)."""
        if raw[STAMP_BYTES] != self._stamp:
            raw = self._other_stamp(row, raw)
        if raw is None or not self.waiting_for[row]:
            return
        if self.signals.add(row):
            self._raw_signals[row] = raw
            self.missing -= 1
            if self.missing == 0:
                self._signals_in()
        elif self._signatures is not None and len(self._later[row]) < qos.LOCKSTEP.depth:
            self._later[row].append(raw)  # the first may be a forgery

    def _other_stamp(self, row: int, raw: bytes) -> bytes | None:
        """A signal not stamped as the world stamps the tick, checked alone:
        the world's repeat of the tick before (answered again), one of this
        tick stamped otherwise (taken, checked), or refused (None)."""
        unsigned = raw if self._signatures is None else self._signatures[row].check(raw)
        if type(unsigned) is Refusal:
            self.nodes[row].refuse(unsigned)
            return None
        stamp = stencil_stamp(unsigned, self._dims)
        tick = None if stamp is None else nanoseconds_tick(stamp, self.freq)
        if tick == self.tick:
            return raw  # checked again with the tick's others
        if tick is None or (tick < self.tick and decode_stencil(unsigned, self._dims) is None):
            self.nodes[row].reject()
        elif self._signatures is not None and tick < self.tick - 1:
            self.nodes[row].refuse(Refusal.REPLAYED)  # the world is never two ticks behind
        elif tick < self.tick:
            self.answers.repeat(row, tick)  # asked again
        return None

    def _checked(self, rows: np.ndarray) -> list[bytes | None]:
        """The tick's signals of `rows` without their signatures, checked
        together; a refused one is replaced by the first later one that
        checks, or None."""
        raws = [self._raw_signals[row] for row in rows]
        if self._signatures is None:
            return raws
        checked = check_all([self._signatures[row] for row in rows], raws)
        for k, row in enumerate(rows.tolist()):
            while type(checked[k]) is Refusal:
                self.nodes[row].refuse(checked[k])
                later = self._later[row]
                checked[k] = self._signatures[row].check(later.pop(0)) if later else None
        return checked

    def _signals_in(self) -> None:
        """Every signal the tick waits for has come: checks and decodes them
        together (one numpy pass, not one per message) and advances; a
        refused or malformed one is waited for again (the world asks again)."""
        rows = np.flatnonzero(self.waiting_for)
        checked = self._checked(rows)
        signed = np.array([raw is not None for raw in checked], dtype=bool)
        samples, well = decode_stencils(
            [raw if raw is not None else self._raw_signals[rows[0]] for raw in checked],
            self._dims,
        )
        for row in rows[signed & ~well]:
            self.nodes[row].reject()
        well &= signed
        if not well.all():
            self.signals.discard(rows[~well])
            self.missing += int(np.count_nonzero(~well))
            return
        self._samples[rows] = samples
        self.advance()

    def advance(self) -> None:
        """Steps the tick once it has every input it waits for."""
        raise NotImplementedError

    def poll(self) -> None:
        """Between spins: the readiness announcement; dropping drones that hold a tick up."""
        self.ready.poll()
        if not self.missing or not self.signals.late():
            return
        holding = self.waiting_for & ~self.signals.has
        self.dropped |= holding
        self.host_node.get_logger().error(
            f"drones {self.drones.ids[holding].tolist()} have had no signal for tick {self.tick} "
            f"{self.signals.hold_up_s:.3g} s after the others; this host drops them"
        )
        self._plan()
        self._signals_in()

    def _work_on(self, tick: int) -> None:
        self.tick = tick
        self._stamp = serialized_stamp(tick_nanoseconds(tick, self.freq))  # as the world stamps it

    def _next_tick(self) -> None:
        self._work_on(self.tick + 1)
        self.signals.reset()
        for later in self._later:
            later.clear()
        self._plan()


class DroneHost(Host):
    """A crossing's drone host: its airborne drones fly to their goals."""

    def __init__(self, config: dict, ids, signing: Signing | None = None, **node_kwargs):
        drones = DroneGroup.from_config(config, list(ids))
        super().__init__(config, ids, drones, signing, **node_kwargs)

    def expected(self) -> np.ndarray:
        return self.drones.airborne & ~self.dropped

    def advance(self) -> None:
        if self.missing or not self.waiting_for.any():
            return
        rows = np.flatnonzero(self.waiting_for)
        self.drones.step(self._samples[rows], rows)
        self.answers.publish(
            self.tick, rows, self.drones.position[rows], self.drones.airborne[rows]
        )
        self._next_tick()
