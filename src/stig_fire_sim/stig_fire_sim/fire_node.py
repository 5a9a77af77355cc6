"""ROS 2 node `fire`: the wildfire, stepped in the mission's lockstep.

Run by the spawner as ``python -m stig_fire_sim --config RUN/scenario.yaml``
(installed as ``stig-fire``; ``ros2 run stig_fire_sim fire``).

Topic contract
--------------
Subscribed
    ``/fire/water_drops`` (sensor_msgs/PointCloud2, from the mission
    supervisor): the water drops poured in one tick, one message per tick,
    empty if none, stamped with the end of that tick; float64 fields x, y (m,
    world frame) and mass_kg (see wire.clouds.drops_message). The water falls
    on the cells within ``mission.drop_radius_m`` at
    ``mission.water_temperature_k`` (FireModel.pour_water). A message of
    other point fields, a non-finite value, a negative mass or a point outside
    the domain is logged and dropped whole.
    ``/mission/phase`` (diagnostic_msgs/DiagnosticArray): the fire stops
    after the tick at which the mission finished.
    ``/fire/probes`` (sensor_msgs/PointCloud2, from each drone host, each
    tick): where the host's drones are after their move, stamped with the
    sim time they are there (wire.clouds.POSE_POINT: x, y, z, drone).
Published
    ``/fire/readings`` (sensor_msgs/PointCloud2), one per probe, stamped as
    the probe: the temperature under each of its drones (float64
    temperature_k, uint32 drone; wire.clouds.READING_POINT), sampled from the
    field at that time (FireModel.temperature_at): what each drone's sensor
    reads. A probe ahead of the fire's field is answered after its next step;
    a probe asked again is answered again.
    ``/fire/temperature`` (sensor_msgs/Image), at 10 Hz of sim time (every
    third tick at f = 30 Hz; the first field too): the field in K,
    encoding ``64FC1`` (the float64 values drones read, bit for bit), height =
    ny rows, width = nx columns, step = 8 nx, little endian, frame "world",
    stamped with the sim time it is valid at. Row 0 is the southern edge
    (y = 0): pixel (row i, column j) is the cell centred at x = (j + 0.5) cell,
    y = (i + 0.5) cell. Reliable and transient local, so a viewer that
    joins late gets the newest field. It is for viewers and the supervisor's
    pictures, outside the lockstep: no tick waits for it, so its size (1.3 MB
    on a 200 m domain) never slows the mission.
    ``/lockstep/ready`` (readiness): once every drone's host has announced
    itself, and its readers of the drops and probes and its writer of the
    readings have matched the supervisor's and every host's ends.
    ``/fire/status`` (diagnostic_msgs/DiagnosticStatus), 2 Hz of sim time:
    name "fire", message "burning" or "extinguished", values
    burning_area_m2, fuel_left (fraction of the full fuel load), hottest_x,
    hottest_y (m), hottest_k (K), extinguished ("true"/"false").

Lockstep
--------
The fire holds the field at t_k = k/f. The drops of tick k - 1 (stamped
t_k) are poured on it, then one model step of 1/f gives t_{k+1}, which the
drones read at tick k (their probes stamped t_{k+1}). The fire is at t_1 at
start. This is the in-process engine's order exactly, so both give the same
fields and the same readings.
"""

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from sensor_msgs.msg import Image, PointCloud2

from stig_fire_sim.model import FireModel, FireParameters, fire_results
from stig_interfaces_py.model.config import max_ticks
from stig_interfaces_py.runtime.readiness import FIRE, Announcement, Roster
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import encode_readings, read_drops, read_poses
from stig_interfaces_py.wire.diagnostics import fire_status_texts, read_phase
from stig_interfaces_py.wire.images import ImageCodec
from stig_interfaces_py.wire.stamps import nanoseconds_tick, tick_nanoseconds

STATUS_RATE_HZ = 2.0
# The field is for viewers and the supervisor's pictures (which sample it at
# 2 Hz): every tick, a 200 m domain's 1.3 MB took a third of the fire's time
# (docs/performance.md).
FIELD_RATE_HZ = 10.0


class FireNode(Node):
    """Owns a FireModel and steps it once per tick of the mission."""

    def __init__(self, config: dict, signing: Signing | None = None, **node_kwargs) -> None:
        super().__init__("fire", **node_kwargs)
        self.freq = config["freq"]
        signing = self.signing = signing or Signing(None, self.freq)
        self.period_s = 1.0 / self.freq
        mission = config["mission"]
        self.drop_radius_m = mission["drop_radius_m"]
        self.water_temperature_k = mission["water_temperature_k"]
        self.model = FireModel(FireParameters.from_config(config))
        self.tick = 0  # the model is at t_tick
        self.last_tick = max_ticks(config)
        self.done = False
        self.final_tick = None  # the mission's end, once the supervisor tells it
        self.poured_tick = None  # the tick whose drops were poured last
        self._status_every = max(1, round(self.freq / STATUS_RATE_HZ))
        self._field_every = max(1, round(self.freq / FIELD_RATE_HZ))
        self._codec = ImageCodec(self.model.ny, self.model.nx)
        self._temperature_pub = self.create_publisher(Image, topics.FIRE_TEMPERATURE, qos.FIELD)
        self._status_pub = self.create_publisher(DiagnosticStatus, topics.FIRE_STATUS, qos.METRICS)
        self._drones, self._bound = config["drones"], 3.0 * config["domain_size"]
        self._held = []  # probes of the tick after the fire's: answered after its next step
        self._drops_sub = signing.subscription(
            self, PointCloud2, topics.FIRE_WATER_DROPS, self._on_drops, qos.LOCKSTEP
        )
        self._probes_sub = signing.subscription(
            self,
            PointCloud2,
            topics.FIRE_PROBES,
            self._on_probe,
            qos.lockstep_gather(self._drones),
        )
        self._readings_pub = signing.publisher(
            self, PointCloud2, topics.FIRE_READINGS, qos.LOCKSTEP
        )
        signing.subscription(
            self,
            DiagnosticArray,
            topics.MISSION_PHASE,
            self._on_phase,
            qos.PHASE_READER,
            raw=False,
        )
        self.roster = Roster(self, self._drones, signing)
        self.ready = Announcement(self, FIRE, self._matched, signing)
        self._step_and_publish()

    def _matched(self) -> bool:
        hosts = len(self.roster.hosts)
        return (
            self.roster.drones.all()
            and self._drops_sub.get_publisher_count() > 0
            and self._probes_sub.get_publisher_count() >= hosts
            and self._readings_pub.get_subscription_count() >= hosts
        )

    def _step_and_publish(self) -> None:
        self.model.step(self.period_s)
        self.tick += 1
        held, self._held = self._held, []
        for probe in held:  # first: the hosts wait for these, no one for the field
            self._answer(*probe)
        if self.tick == 1 or self.tick % self._field_every == 0:  # the first, then at its rate
            self._temperature_pub.publish(
                self._codec.encode(self.model.temperature, tick_nanoseconds(self.tick, self.freq))
            )
        if self.tick % self._status_every == 0:
            self.publish_status()

    def _on_probe(self, msg: bytes) -> None:
        decoded = read_poses(msg, self._drones, self._bound)
        if decoded is None:
            self.get_logger().error(
                f"rejected a {topics.FIRE_PROBES} message: not x, y, z, drone points, a "
                "drone not in the graph, or out of the domain's reach",
                throttle_duration_sec=1.0,
            )
            return
        tick, ids, xyz = nanoseconds_tick(decoded[0], self.freq), decoded[1], decoded[2]
        if tick == self.tick:
            self._answer(tick, ids, xyz)
        elif tick == self.tick + 1:
            self._held.append((tick, ids, xyz))  # the host moved before the fire stepped
        # an older probe: its host has its readings (a repeat), or it was dropped

    def _answer(self, tick: int, ids: np.ndarray, xyz: np.ndarray) -> None:
        temperature = self.model.temperature_at(xyz[:, 0], xyz[:, 1])
        self._readings_pub.publish(
            encode_readings(ids, temperature, tick_nanoseconds(tick, self.freq))
        )

    def _on_drops(self, msg: bytes) -> None:
        decoded = read_drops(msg)
        if decoded is None:
            self.get_logger().error(
                "rejected water drops: not x, y, mass_kg float64 points, or non-finite",
                throttle_duration_sec=1.0,
            )
            return
        stamp, drops = decoded
        tick = nanoseconds_tick(stamp, self.freq)
        if tick < self.tick:
            return  # asked again: poured already
        if tick > self.tick or self.done:
            self.get_logger().error(
                f"ignored water drops stamped for tick {tick}: the fire is at tick {self.tick}"
            )
            return
        x, y, mass = drops.T
        size = self.model.params.domain_width_m, self.model.params.domain_height_m
        if np.any(mass < 0.0) or np.any((x < 0) | (x > size[0]) | (y < 0) | (y > size[1])):
            self.get_logger().error(
                f"rejected water drops of tick {tick}: negative mass or outside the domain"
            )
            return
        if len(drops):
            self.model.pour_water(x, y, mass, self.drop_radius_m, self.water_temperature_k)
        self.poured_tick = tick
        if self._is_over():
            return
        self._step_and_publish()

    def _on_phase(self, msg: DiagnosticArray) -> None:
        phase = read_phase(msg)
        if phase is not None and phase[2]:
            self.final_tick = nanoseconds_tick(phase[0], self.freq)
            self._is_over()

    def _is_over(self) -> bool:
        """Over once the drops of the mission's last tick are poured."""
        last = self.final_tick if self.final_tick is not None else self.last_tick
        self.done = self.done or (self.poured_tick is not None and self.poured_tick >= last)
        return self.done

    def results(self) -> dict:
        """The fire's entries in the mission's results, as it stands: once
        the mission is over, as the mission's last drops left it (it steps
        no more)."""
        return fire_results(self.model)

    def publish_status(self) -> None:
        values = self.model.status()
        burning = not values["extinguished"]
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name="fire",
            message="burning" if burning else "extinguished",
            hardware_id="stig_fire_sim",
        )
        status.values = [KeyValue(key=k, value=v) for k, v in fire_status_texts(values)]
        self._status_pub.publish(status)
