"""Drone nodes: each hears only its own sampled field and answers with its
next pose.

A drone node never receives another drone's position: its only input is
/drone_NNN/signal. Each signal is one lockstep tick; the answer, on
/drone_NNN/pose, is the drone's pose one control period later. A repeated
signal (the world asks again when an answer is late) gets the same answer.

The drone nodes of one process belong to a DroneHost, which runs their
control steps for a tick in one vectorised call of the same core the
in-process engine uses (each drone's row computes to the same bits alone or
in a batch). That takes a third off a host's CPU per drone; every drone is
still its own node with its own topics.
"""

import time

import numpy as np
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from stig_interfaces_py import qos, topics
from stig_interfaces_py.conversions import decode_stencil, encode_pose, nanoseconds_tick, tick_nanoseconds
from stig_mission.factory import drone_group

# Per-drone nodes are lean: no rosout, parameter or type-description services
# (about 1 MB and 0.7 s less per 100 nodes).
LEAN_NODE = dict(enable_rosout=False, start_parameter_services=False,
                 parameter_overrides=[Parameter("start_type_description_service", value=False)])


class DroneNode(Node):
    """One drone's messaging: its signal in, its pose out."""

    def __init__(self, host: "DroneHost", row: int, drone_id: int, freq: float, **node_kwargs):
        super().__init__("drone", namespace=topics.drone_namespace(drone_id), **LEAN_NODE, **node_kwargs)
        self.drone_id = drone_id
        self._host = host
        self._row = row
        self._freq = freq
        self.answered_tick = -1
        self._answer = None
        self._pose_pub = self.create_publisher(PointStamped, topics.POSE, qos.LOCKSTEP)
        self.create_subscription(Image, topics.SIGNAL, self._on_signal, qos.LOCKSTEP, raw=True)

    def _on_signal(self, raw: bytes) -> None:
        decoded = decode_stencil(raw)
        if decoded is None:
            self.get_logger().error("rejected malformed signal (non-finite, negative, or not a 3x3 64FC1 Image)")
            return
        stamp, samples = decoded
        tick = nanoseconds_tick(stamp, self._freq)
        if tick == self.answered_tick:
            self._pose_pub.publish(self._answer)
        elif tick == self.answered_tick + 1:
            self._host.submit(self._row, tick, samples)
        # else: a stale tick

    def answer(self, tick: int, x: float, y: float, altitude: float) -> None:
        self._answer = encode_pose(x, y, altitude, tick_nanoseconds(tick + 1, self._freq))
        self.answered_tick = tick
        self._pose_pub.publish(self._answer)


class DroneHost:
    """The drone nodes of one process and their control state.

    Signals for a tick are collected until every airborne drone of the host
    has one, then stepped together. If the batch stalls for FLUSH_AFTER_S
    (a drone the world has declared lost gets no more signals), the drones
    that have their signal are stepped without it: batching changes when a
    drone answers, never what it answers.
    """

    FLUSH_AFTER_S = 0.02

    def __init__(self, config: dict, ids, **node_kwargs):
        ids = np.asarray(list(ids), dtype=np.int64)
        self.drones = drone_group(config, ids)
        self._altitude = config["swarm"]["altitude"]
        self.nodes = [DroneNode(self, row, int(i), config["freq"], **node_kwargs) for row, i in enumerate(ids)]
        self._answered = np.full(len(ids), -1)  # each drone's last answered tick
        self._tick = None
        self._rows, self._samples = [], []
        self._expected = 0  # signals the current batch waits for
        self._last_arrival = 0.0

    @property
    def all_nodes(self) -> list[Node]:
        return self.nodes

    def submit(self, row: int, tick: int, samples: np.ndarray) -> None:
        if not self.drones.airborne[row]:
            return  # landed: it no longer flies
        if tick != self._tick or not self._rows:
            self.flush()
            self._tick = tick
            self._expected = int(np.count_nonzero(self.drones.airborne & (self._answered < tick)))
        self._rows.append(row)
        self._samples.append(samples)
        self._last_arrival = time.monotonic()
        if len(self._rows) == self._expected:
            self.flush()

    def flush(self) -> None:
        if not self._rows:
            return
        rows = np.array(self._rows)
        self.drones.step(np.stack(self._samples), rows)
        self._answered[rows] = self._tick
        altitude = np.where(self.drones.airborne[rows], self._altitude, 0.0).tolist()
        for row, (x, y), z in zip(self._rows, self.drones.position[rows].tolist(), altitude):
            self.nodes[row].answer(self._tick, x, y, z)
        self._rows, self._samples = [], []

    def flush_if_stalled(self) -> None:
        if self._rows and time.monotonic() - self._last_arrival > self.FLUSH_AFTER_S:
            self.flush()
