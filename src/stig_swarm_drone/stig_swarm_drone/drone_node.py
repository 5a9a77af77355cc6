"""Drone nodes: each hears only its own sampled field; its host answers for
it with its next pose.

A drone node never receives another drone's position: its only input is
/drone_NNN/signal, which the field shard of its process publishes (the
radio emulation: stig_signal_world.shard_node), handing it to the drone's
host directly while nothing outside the process subscribes to the topic
(runtime.publishing.InProcessWriters). Each signal is one lockstep
tick; the answer is the drone's pose one control period later. A repeated
signal (the world asks again when an answer is late) gets the same answer,
and never steps the drone again.

The drone nodes of one process belong to a host, which runs their control
steps for a tick in one vectorised call of the same core the in-process
engine uses (each drone's row computes to the same bits alone or in a
batch), and answers for all of them in one message on /drone_poses. Per
message, rclpy and Fast DDS cost more CPU than a drone's whole control step,
and the world, which receives every answer, is the lockstep's serial part:
one answer per host instead of one per drone halves a tick's CPU. Every
drone is still its own node with its own signal topic.
"""

from collections.abc import Callable
from typing import Protocol

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image, PointCloud2

from stig_interfaces_py.model.lockstep import Collect, LockstepSettings
from stig_interfaces_py.model.places import stencil_shape
from stig_interfaces_py.runtime.process import LEAN_NODE
from stig_interfaces_py.runtime.readiness import HOST, Announcement
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import POSE_POINT, encode_cloud, pose_altitude
from stig_interfaces_py.wire.images import (
    StencilData,
    decode_stencil,
    decode_stencils,
    stencil_data,
    stencil_stamp,
)
from stig_interfaces_py.wire.signatures import Refusal
from stig_interfaces_py.wire.stamps import (
    STAMP_BYTES,
    nanoseconds_tick,
    serialized_stamp,
    tick_nanoseconds,
)
from stig_swarm_drone.drones import DroneGroup

# Signed: how many signals of a drone's tick after its first a host keeps, in
# case the first is not its field shard's (a refused one is asked for again anyway).
LATER_SIGNALS = 8


class SignalSource(Protocol):
    """What publishes a host's signals within its process (its field shard)."""

    # Set by the host: called (when signed) with each tick's signal values, a
    # row's bytes as a signal's data holds them (b"": none), before the
    # signals are sent; and with the tick, the rows and the values (k,
    # *stencil) of the signals that it hands to drones within the process
    # (one it publishes through DDS, because something outside the process
    # subscribes to the topic too, comes through the drone's subscription).
    on_tick: Callable[[int, StencilData], None] | None
    deliver: Callable[[int, np.ndarray, np.ndarray], None] | None

    def matched(self) -> bool: ...


class DroneNode(Node):
    """One drone's messaging: its signal in; its host answers."""

    def __init__(self, host: "Host", row: int, drone_id: int, **node_kwargs):
        super().__init__(
            "drone", namespace=topics.drone_namespace(drone_id), **LEAN_NODE, **node_kwargs
        )
        self._host = host
        self._row = row
        # Raw: its host checks the tick's signals together. Its shard's
        # signals come in the process (Host.take_in_process), so the reader
        # is idle unless something else subscribes to the topic or another
        # writer publishes on it.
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
        self._host.signing.refuse(self, self.signal.topic_name, reason)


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

    Its drones' signals come from `source`, its process's field shard;
    signed, a host takes a signal only if its values are bit for bit the
    shard's (a node off the graph can publish on a drone's signal topic,
    and rclpy does not say who wrote a message). All the host's drones work
    on the same tick. Signals for it are
    collected until every drone expected has one, then stepped together. A
    drone whose signal is still missing lockstep.hold_up_s after the first
    of the tick came (the world has stopped asking it: declared lost) is
    dropped, and the others go on; a dropped drone answers nothing more.
    """

    group = DroneGroup  # the kind of the host's drones' control state

    def __init__(self, config: dict, ids, source: SignalSource, signing=None, **node_kwargs):
        ids = np.asarray(list(ids), dtype=np.int64)
        self.drones = self.group.from_config(config, ids.tolist())
        self.signing = signing or Signing(None, config["freq"])
        self.freq = config["freq"]
        self.altitude = config["swarm"]["altitude"]
        self._work_on(0)  # self.tick: the tick being worked on
        self.taken = False  # the tick's signals are checked and in self._samples
        self.dropped = np.zeros(len(ids), dtype=bool)
        dims = config["dimensions"]
        self.nodes = [DroneNode(self, row, int(i), **node_kwargs) for row, i in enumerate(ids)]
        self.host_node = Node(topics.host_node_name(ids[0], ids[-1]), **node_kwargs)
        self.answers = PoseAnswers(self.host_node, ids, self.freq, self.altitude, self.signing)
        self.signals = Collect(len(ids), LockstepSettings.from_config(config))
        self._dims = dims
        self._raw_signals: list[bytes | None] = [None] * len(ids)
        # Signed: the tick's signal values as the shard computed them, and
        # the signals of the tick that came after a drone's first, in case
        # the first is not the shard's.
        self._signed = self.signing.key is not None
        self._source = source
        if self._signed:  # unsigned, any signal is taken: no values to compare with
            source.on_tick = self.trust
        source.deliver = self.take_in_process
        # Each row's values as a signal's data holds them (b"": none).
        self._trusted: StencilData | None = None
        self._trusted_before: StencilData | None = None  # for the world's repeats of that tick
        self._later: list[list[bytes]] = [[] for _ in ids]
        self._later_rows: set[int] = set()  # the rows with any
        # Which rows' signals were compared with the shard's values as they
        # came, and which the shard handed over in the process (in self._samples).
        self._compared = np.zeros(len(ids), dtype=bool)
        self._in_process = np.zeros(len(ids), dtype=bool)
        self._samples = np.zeros((len(ids), *stencil_shape(dims)))
        self.ready = Announcement(self.host_node, HOST, self.matched, self.signing, drones=ids)
        self._plan()

    def matched(self) -> bool:
        """Every endpoint of the host's own has matched its other end."""
        return (
            self.answers.publisher.get_subscription_count() > 0
            and all(node.signal.get_publisher_count() > 0 for node in self.nodes)
            and self._source.matched()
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
        full (signed: against the shard's values) once they have all come.
        One stamped as the world stamps the tick is taken on a byte
        comparison: this runs for every signal."""
        if raw[STAMP_BYTES] != self._stamp:
            raw = self._other_stamp(row, raw)
        if raw is None or not self.waiting_for[row]:
            return
        trusted = self._trusted
        if trusted is not None and stencil_data(raw, self._dims) != trusted[row]:
            self.nodes[row].refuse(Refusal.BAD_SIGNATURE)  # not the shard's: refused at once
            return
        if self.signals.add(row):
            self._raw_signals[row] = raw
            self._compared[row] = trusted is not None
            self.missing -= 1
            if self.missing == 0:
                self._signals_in()
        elif self._signed and len(self._later[row]) < LATER_SIGNALS:
            self._later[row].append(raw)  # the first may not be the shard's
            self._later_rows.add(row)

    def take_in_process(self, tick: int, rows: np.ndarray, values: np.ndarray) -> None:
        """The shard's signals of `tick` for the drones at `rows`, handed
        over in the process: values (k, *stencil), no message, so no
        per-signal Python and nothing to check. They stand in for any signal
        of those drones that came through DDS this tick (signed: refused
        first if it is not the shard's); one of the tick before is the
        world asking again."""
        if tick != self.tick:
            if tick == self.tick - 1:
                for row in rows.tolist():
                    self.answers.repeat(row, tick)
            return
        waited = self.waiting_for[rows]
        rows, values = rows[waited], values[waited]
        had = self.signals.has[rows]
        if self._signed:
            for row in rows[had & ~self._compared[rows] & ~self._in_process[rows]].tolist():
                if stencil_data(self._raw_signals[row], self._dims) != self._trusted[row]:
                    self.nodes[row].refuse(Refusal.BAD_SIGNATURE)
        self._samples[rows] = values
        self._in_process[rows] = True
        self.signals.add_all(rows[~had])
        self.missing -= int(np.count_nonzero(~had))
        if self.missing == 0:
            self._signals_in()

    def _other_stamp(self, row: int, raw: bytes) -> bytes | None:
        """A signal not stamped as the world stamps the tick: the world's
        repeat of the tick before (answered again), one of this tick
        stamped otherwise (taken), or refused (None). Cheap first: a flood
        of stale signals must not hold up the ones the tick waits for."""
        stamp = stencil_stamp(raw, self._dims)
        tick = None if stamp is None else nanoseconds_tick(stamp, self.freq)
        if tick == self.tick:
            return raw
        if tick is not None and tick > self.tick:
            return None
        if self._signed and tick is not None and tick < self.tick - 1:
            self.nodes[row].refuse(Refusal.REPLAYED)  # the world is never two ticks behind
            return None
        decoded = None if tick is None else decode_stencil(raw, self._dims)
        if decoded is None:
            self.nodes[row].reject()
        elif self._signed and not self._is_shards(row, decoded[1], before=True):
            self.nodes[row].refuse(Refusal.BAD_SIGNATURE)
        else:
            self.answers.repeat(row, tick)  # asked again
        return None

    def _is_shards(self, row: int, values: np.ndarray, before: bool = False) -> bool:
        """Whether a drone's signal values are bit for bit those the shard
        computed for the tick (or for the tick before)."""
        trusted = self._trusted_before if before else self._trusted
        return trusted is not None and trusted[row] != b"" and values.tobytes() == trusted[row]

    def trust(self, tick: int, data: StencilData) -> None:
        """The shard's signal values of a tick: kept if it is the tick in progress."""
        if self._trusted is not None or tick != self.tick:
            return
        self._trusted = data
        if not self.missing and self.waiting_for.any():
            self._signals_in()

    def _as_signed(self, rows: np.ndarray, samples: np.ndarray, well: np.ndarray) -> np.ndarray:
        """Which of the tick's signals of `rows` (decoded: samples, well) are
        the shard's, bit for bit; a drone's later signal stands in for a
        first that is not (in `samples`)."""
        genuine = well & self._compared[rows]  # as they came: the shard's
        for k in np.flatnonzero(well & ~genuine):  # taken before the shard's values came
            genuine[k] = self._is_shards(int(rows[k]), samples[k])
            if not genuine[k]:
                self.nodes[rows[k]].refuse(Refusal.BAD_SIGNATURE)
        # The later ones: a stand-in for a first that is not the shard's;
        # the others are counted if they are not the shard's either.
        position = {row: k for k, row in enumerate(rows.tolist())} if self._later_rows else {}
        for row in sorted(self._later_rows & position.keys()):
            k = position[row]
            for later in self._later[row]:
                decoded = decode_stencil(later, self._dims)
                if decoded is None:
                    self.nodes[row].reject()
                elif not self._is_shards(row, decoded[1]):
                    self.nodes[row].refuse(Refusal.BAD_SIGNATURE)
                elif not genuine[k]:
                    samples[k], genuine[k] = decoded[1], True
        return genuine

    def _signals_in(self) -> None:
        """Every signal the tick waits for has come: checks and decodes them
        together (one numpy pass, not one per message) and advances; a
        malformed one, or signed one that is not the shard's, is waited for
        again (the world asks again). Signed, it waits for the shard's
        values too."""
        if self._signed and self._trusted is None:
            return
        rows = np.flatnonzero(self.waiting_for & ~self._in_process)  # through DDS
        if len(rows):
            samples, well = decode_stencils([self._raw_signals[row] for row in rows], self._dims)
            for row in rows[~well]:
                self.nodes[row].reject()
            if self._signed:
                well = self._as_signed(rows, samples, well)
            if not well.all():
                self.signals.discard(rows[~well])
                self.missing += int(np.count_nonzero(~well))
                return
            self._samples[rows] = samples
        self.taken = True
        self.advance()

    def advance(self) -> None:
        """Steps the tick once it has every input it waits for."""
        raise NotImplementedError

    def poll(self) -> None:
        """Between spins: the readiness announcement; dropping drones that
        hold a tick up."""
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
        self.taken = False
        self._trusted_before, self._trusted = self._trusted, None
        for row in self._later_rows:
            self._later[row].clear()
        self._later_rows.clear()
        self._compared[:] = False
        self._in_process[:] = False
        self._plan()


class DroneHost(Host):
    """A crossing's drone host: its airborne drones fly to their goals."""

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
