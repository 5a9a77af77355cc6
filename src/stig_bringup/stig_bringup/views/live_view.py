"""The live view: a node process that watches the graph's public topics and
serves the recording's streams (stig_bringup.views.streams) while the run goes,
over the Foxglove WebSocket protocol (the foxglove-sdk server) and, for
RViz, as ROS topics (/swarm/markers, /swarm/poses, /fire/grid).

    python -m stig_bringup.views.live_view --config RUN/scenario.yaml
        [--port 8765] [--host 127.0.0.1]
    (spawn_swarm.py --foxglove [PORT] starts it)

It is a listener, never part of the lockstep: no tick waits for it and it
writes on no lockstep topic. It keeps the newest message of each topic it
hears and sends what it has VIEW_RATE_HZ times a wall-clock second (the
fire field FIELD_RATE_HZ times), so its work does not grow with the tick
rate:

- on the mission /drone_reports (each host's table of its drones'
  reports, best effort) gives the drones' positions, modes, water and
  battery, on a crossing /drone_poses (each host's pose cloud) their
  positions: /swarm/markers and /swarm/poses;
- /fire/temperature (the fire's field, 64FC1) gives /fire/grid;
- /clock, /mission/phase, /world/metrics and /fire/status go on as they
  came, their serialized bytes unchanged.

Foxglove channels carry ros2msg schemas and CDR messages, logged at sim
time; the server binds 127.0.0.1 unless --host says otherwise.
"""

import resource
import sys
import time

import foxglove
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import OccupancyGrid
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from stig_bringup.views.streams import CROSSING_TOPICS, TYPES, Streams, message_definition
from stig_interfaces_py.model.choices import ScenarioKind
from stig_interfaces_py.model.places import FieldGrid
from stig_interfaces_py.model.records import REPORT
from stig_interfaces_py.runtime.process import run_node_process
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import read_poses
from stig_interfaces_py.wire.images import ImageCodec, decode_temperature
from stig_interfaces_py.wire.stamps import nanoseconds_tick, tick_nanoseconds
from stig_interfaces_py.wire.tables import read_reports, reports_tick

VIEW_RATE_HZ = 10.0
FIELD_RATE_HZ = 2.0
FOXGLOVE_PORT = 8765  # the Foxglove WebSocket protocol's usual port
# The raw streams forwarded as they came.
_FORWARDED = {
    topics.CLOCK: (ClockMsg, qos.CLOCK),
    topics.MISSION_PHASE: (DiagnosticArray, qos.PHASE),
    topics.WORLD_METRICS: (DiagnosticStatus, qos.METRICS),
    topics.FIRE_STATUS: (DiagnosticStatus, qos.METRICS),
}
# The streams it makes, also published on ROS for RViz (not /tf_static: tf2_msgs is not
# on PyPI; RViz's fixed frame is "world", docs/rviz/stig_swarm.rviz).
_MADE = {
    topics.SWARM_MARKERS: MarkerArray,
    topics.SWARM_POSES: PoseArray,
    topics.FIRE_GRID: OccupancyGrid,
}


class LiveView(Node):
    def __init__(self, config: dict, signing: Signing | None = None, **node_kwargs):
        super().__init__("live_view", **node_kwargs)
        self.config = config
        self.signing = signing or Signing(None, config["freq"])
        self.freq = config["freq"]
        self.drones = config["drones"]
        self.mission = ScenarioKind.of(config).mission
        self.streams = Streams(config)
        self.channels = self._channels()
        self.ros_publishers = {
            topic: self.create_publisher(
                kind, topic, qos.FIELD if topic == topics.FIRE_GRID else 1
            )
            for topic, kind in _MADE.items()
            if topic in self.channels
        }
        self._rows = np.zeros(self.drones, dtype=REPORT)  # each drone's newest state
        self._rows["tick"] = -1
        # In 3D each drone's height, from the world's poses (the reports are (x, y)).
        self._height = np.zeros(self.drones) if config["dimensions"] == 3 else None
        self._reports_tick = -1  # the newest tick the rows hold
        self._bound = 3.0 * config["domain_size"]
        self._sent_tick = -1
        self._heard = {}  # forwarded topic -> newest serialized message
        self._field = None
        self._field_sent = None
        self._codec = ImageCodec(*FieldGrid.from_config(config).shape) if self.mission else None
        self._tf = self.streams.tf_static()
        self._listen()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / VIEW_RATE_HZ, self._send, clock=steady)
        self.create_timer(1.0 / FIELD_RATE_HZ, self._send_field, clock=steady)
        self._last_tf = 0.0
        self.sent = 0  # messages served

    def _channels(self) -> dict:
        """The Foxglove channel of each stream the scenario has."""
        return {
            topic: foxglove.Channel(
                topic,
                schema=foxglove.Schema(
                    name=msgtype,
                    encoding="ros2msg",
                    data=message_definition(msgtype).encode(),
                ),
                message_encoding="cdr",
            )
            for topic, msgtype in TYPES.items()
            if self.mission or topic in CROSSING_TOPICS
        }

    def _listen(self) -> None:
        """Subscribes to what the streams are made from: on the mission the
        reports (and in 3D the poses, for the heights), on a crossing the
        poses; the forwarded topics; the fire's field."""
        signing = self.signing
        if self.mission:
            signing.subscription(
                self,
                Float64MultiArray,
                topics.DRONE_REPORTS,
                lambda raw: self._take(read_reports(raw)),
                qos.lockstep_gather(self.drones),
                tick_of=reports_tick,
            )
        if not self.mission or self._height is not None:
            signing.subscription(
                self,
                PointCloud2,
                topics.DRONE_POSES,
                self._on_poses,
                qos.lockstep_gather(self.drones),
            )
        for topic, (kind, profile) in _FORWARDED.items():
            if topic not in self.channels:
                continue
            keep = lambda raw, t=topic: self._heard.__setitem__(t, raw)  # noqa: E731
            if topic == topics.MISSION_PHASE:  # a lockstep message: forwarded as checked
                signing.subscription(self, kind, topic, keep, profile)
            else:
                self.create_subscription(kind, topic, keep, profile, raw=True)
        if self.mission:
            self.create_subscription(
                Image, topics.FIRE_TEMPERATURE, self._on_field, qos.FIELD, raw=True
            )

    def _on_poses(self, msg: PointCloud2) -> None:
        poses = read_poses(msg, self.drones, self._bound)
        if poses is None:
            return
        stamp, ids, xyz = poses
        if self._height is not None:
            self._height[ids] = xyz[:, 2]
        if self.mission:
            return  # the reports say the rest
        rows = np.zeros(len(ids), dtype=REPORT)
        rows["drone"], rows["x"], rows["y"] = ids, xyz[:, 0], xyz[:, 1]
        rows["airborne"] = xyz[:, 2] > 0.0
        rows["tick"] = nanoseconds_tick(stamp, self.freq) - 1  # a pose is of a tick's end
        self._take(rows)

    def _take(self, rows: np.ndarray | None) -> None:
        """Keeps each drone's newest row (REPORT fields)."""
        if rows is None or len(rows) == 0:
            return
        ids = rows["drone"].astype(np.int64)
        if ids.min() < 0 or ids.max() >= self.drones:
            return
        newer = rows["tick"] > self._rows["tick"][ids]
        self._rows[ids[newer]] = rows[newer]
        self._reports_tick = max(self._reports_tick, int(rows["tick"].max()))

    def _on_field(self, raw: bytes) -> None:
        self._field = raw

    def _log(self, topic: str, data: bytes, nanoseconds: int) -> None:
        self.sent += 1
        self.channels[topic].log(data, log_time=nanoseconds)
        if topic in self.ros_publishers:
            self.ros_publishers[topic].publish(data)

    def _send(self) -> None:
        now = time.monotonic()
        sim_ns = tick_nanoseconds(self._reports_tick + 1, self.freq)
        if now - self._last_tf >= 1.0:  # a viewer that connects later still gets the frame
            self._last_tf = now
            self.channels[topics.TF_STATIC].log(self._tf, log_time=sim_ns)
        heard, self._heard = self._heard, {}
        for topic, raw in heard.items():
            self._log(topic, raw, sim_ns)
        if self._reports_tick == self._sent_tick:
            return
        self._sent_tick = self._reports_tick
        rows, capacity = self._rows, self.config["mission"]["water_capacity_kg"]
        position = np.column_stack(
            [rows["x"], rows["y"]] + ([] if self._height is None else [self._height])
        )
        airborne = rows["airborne"] > 0.5
        self._log(topics.SWARM_POSES, self.streams.poses(sim_ns, position), sim_ns)
        markers = (
            self.streams.markers.serialize(
                sim_ns,
                position,
                airborne,
                rows["mode"].astype(np.int64),
                rows["water_kg"] / capacity,
                rows["battery"],
                np.zeros(self.drones, dtype=bool),
            )
            if self.mission
            else self.streams.markers.serialize(sim_ns, position, airborne)
        )
        self._log(topics.SWARM_MARKERS, markers, sim_ns)

    def _send_field(self) -> None:
        raw = self._field
        if raw is None or raw is self._field_sent:
            return
        self._field_sent = raw
        decoded = decode_temperature(raw, self._codec)
        if decoded is not None:
            stamp, field = decoded
            self._log(topics.FIRE_GRID, self.streams.fire_grid(stamp, field), stamp)


def add_arguments(parser) -> None:
    parser.add_argument("--port", type=int, default=FOXGLOVE_PORT, help="the WebSocket port")
    parser.add_argument("--host", default="127.0.0.1", help="the address to bind")


def run(process, args, config) -> dict:
    # Every channel exists before a client can connect: a client that came
    # while they were being made was told of the newest before the server
    # could take its subscription ("unknown channel"), and waited forever.
    node = process.add(LiveView(config, signing=process.signing))
    server = foxglove.start_server(name="stig-swarm", host=args.host, port=args.port)
    started = time.monotonic()
    try:
        process.spin()
    finally:
        server.stop()
    cpu = resource.getrusage(resource.RUSAGE_SELF)
    node.get_logger().info(
        f"served {node.sent} messages in {time.monotonic() - started:.1f} s, using "
        f"{cpu.ru_utime + cpu.ru_stime:.1f} s of CPU"
    )
    return {}


def main(argv=None) -> int:
    return run_node_process(
        "stig_bringup.views.live_view", __doc__.splitlines()[0], run, argv, add_arguments
    )


if __name__ == "__main__":
    sys.exit(main())
