"""Drone nodes: each hears only its own sampled field; its host answers for
it with its next pose.

A drone node never receives another drone's position: its only input is
/drone_NNN/signal. Each signal is one lockstep tick; the answer is the
drone's pose one control period later. A repeated signal (the world asks
again when an answer is late) gets the same answer.

The drone nodes of one process belong to a DroneHost, which runs their
control steps for a tick in one vectorised call of the same core the
in-process engine uses (each drone's row computes to the same bits alone or
in a batch), and answers for all of them in one message on /drone_poses. Per
message, rclpy and Fast DDS cost more CPU than a drone's whole control step,
and the world, which receives every answer, is the lockstep's serial part:
one answer per host instead of one per drone halves a tick's CPU. Every
drone is still its own node with its own signal topic.
"""

import time

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image, PointCloud2

from stig_interfaces_py import qos, topics
from stig_interfaces_py.conversions import POSE_POINT, cloud_message, decode_stencil, nanoseconds_tick, tick_stamp
from stig_mission.factory import drone_group

# Per-drone nodes are lean: no rosout, parameter or type-description services
# (about 1 MB and 0.7 s less per 100 nodes).
LEAN_NODE = dict(enable_rosout=False, start_parameter_services=False,
                 parameter_overrides=[Parameter("start_type_description_service", value=False)])


class DroneNode(Node):
    """One drone's messaging: its signal in; its host answers."""

    def __init__(self, host, row: int, drone_id: int, freq: float, **node_kwargs):
        super().__init__("drone", namespace=topics.drone_namespace(drone_id), **LEAN_NODE, **node_kwargs)
        self._host = host
        self._row = row
        self._freq = freq
        self.create_subscription(Image, topics.SIGNAL, self._on_signal, qos.LOCKSTEP, raw=True)

    def _on_signal(self, raw: bytes) -> None:
        decoded = decode_stencil(raw)
        if decoded is None:
            self.get_logger().error("rejected malformed signal (non-finite, negative, or not a 3x3 64FC1 Image)")
            return
        stamp, samples = decoded
        tick = nanoseconds_tick(stamp, self._freq)
        answered = self._host.answers.tick[self._row]
        if tick == answered:
            self._host.answers.repeat(self._row)
        elif tick == answered + 1:
            self._host.submit(self._row, tick, samples)
        # else: a stale tick


def host_node(ids: np.ndarray, **node_kwargs) -> Node:
    """The node of a drone host process itself, /drone_host_AAA_BBB."""
    return Node(f"drone_host_{ids[0]:03d}_{ids[-1]:03d}", **LEAN_NODE, **node_kwargs)


class PoseAnswers:
    """A host's answers to the world on /drone_poses: a PointCloud2 per batch
    of its drones stepped together, one point (x, y, z, drone) per drone, its
    pose one period later. A drone asked again gets its answer again, alone."""

    def __init__(self, node: Node, ids: np.ndarray, freq: float):
        self._publisher = node.create_publisher(PointCloud2, topics.DRONE_POSES, qos.LOCKSTEP)
        self._freq = freq
        self.tick = np.full(len(ids), -1)  # each drone's last answered tick
        self._poses = np.zeros(len(ids), dtype=POSE_POINT)
        self._poses["drone"] = ids

    def publish(self, tick: int, rows: np.ndarray, position: np.ndarray, altitude: np.ndarray) -> None:
        """Answers tick `tick` for the drones at `rows`: (k, 2) positions, (k,) altitudes."""
        poses = self._poses
        poses["x"][rows], poses["y"][rows], poses["z"][rows] = position[:, 0], position[:, 1], altitude
        self.tick[rows] = tick
        self._publisher.publish(cloud_message(poses[rows], tick_stamp(tick + 1, self._freq)))

    def repeat(self, row: int) -> None:
        self._publisher.publish(cloud_message(self._poses[row:row + 1], tick_stamp(self.tick[row] + 1, self._freq)))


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
        self.host_node = host_node(ids, **node_kwargs)
        self.answers = PoseAnswers(self.host_node, ids, config["freq"])
        self._tick = None
        self._rows, self._samples = [], []
        self._expected = 0  # signals the current batch waits for
        self._last_arrival = 0.0

    @property
    def all_nodes(self) -> list[Node]:
        return [*self.nodes, self.host_node]

    def submit(self, row: int, tick: int, samples: np.ndarray) -> None:
        if not self.drones.airborne[row]:
            return  # landed: it no longer flies
        if tick != self._tick or not self._rows:
            self.flush()
            self._tick = tick
            self._expected = int(np.count_nonzero(self.drones.airborne & (self.answers.tick < tick)))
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
        self.answers.publish(self._tick, rows, self.drones.position[rows],
                             np.where(self.drones.airborne[rows], self._altitude, 0.0))
        self._rows, self._samples = [], []

    def flush_if_stalled(self) -> None:
        if self._rows and time.monotonic() - self._last_arrival > self.FLUSH_AFTER_S:
            self.flush()
