"""The firefighting mission through real rclpy nodes in one process: world,
supervisor, fire and mission drone hosts on a private context. The graph
must reproduce the in-process engine bit for bit, survive a host that dies,
and reject bad reports and commands."""

import numpy as np
import pytest
from ros_graph import graph  # noqa: F401 (a fixture)
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray
from test_mission import SMALL

from stig_fire_sim.fire_node import FireNode
from stig_interfaces_py import qos, topics
from stig_interfaces_py.conversions import (COMMAND, COMMAND_FIELDS, REPORT, REPORT_FIELDS, ImageCodec,
                                            encode_stencil, read_poses, tick_nanoseconds)
from stig_mission.factory import fire_model
from stig_mission.inprocess import run_inprocess
from stig_mission.scenario import load_config
from stig_mission.supervisor_node import SupervisorNode
from stig_signal_world.world_node import WorldNode
from stig_swarm_drone.mission import Mode, Phase

ROS_DOMAIN = 73


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    path = tmp_path_factory.mktemp("mission") / "small.yaml"
    path.write_text(SMALL)
    return load_config(str(path))


def mission_graph(graph, config, hosts, timeout_s=3.0):
    world = graph.add(WorldNode(config, drone_timeout_s=timeout_s, context=graph.context))
    supervisor = graph.add(SupervisorNode(config, drone_timeout_s=timeout_s, context=graph.context))
    fire = graph.add(FireNode(config, context=graph.context))
    return world, supervisor, fire, [graph.host(config, ids) for ids in hosts]


def test_small_mission_through_the_graph_reaches_landed_and_matches_the_inprocess_engine(graph, small):
    world, supervisor, fire, _ = mission_graph(graph, small, [range(0, 4), range(4, 10)])
    graph.spin_until(lambda: world.done and supervisor.done and fire.done, 120.0)
    distributed = {**world.summary(), **supervisor.results(), **fire.results}
    reference = run_inprocess(small)
    assert distributed["completed"] and distributed["fire_extinguished"] and distributed["landed"] == 10
    assert [p["phase"] for p in distributed["phases"]] == ["initialisation", "firefighting", "check", "landing",
                                                           "landed"]
    for key in ("collisions", "ticks", "mission_duration_s", "trajectory_digest", "phases", "water_drops",
                "recharges", "centroid_distance_m", "area_covered", "per_drone", "fire_extinguished",
                "burning_area_m2"):
        assert distributed[key] == reference[key], key


def test_a_host_that_hangs_mid_mission_loses_its_drones_and_the_mission_still_ends(graph, small):
    world, supervisor, fire, hosts = mission_graph(graph, small, [range(0, 7), range(7, 10)], timeout_s=1.0)
    graph.spin_until(lambda: world.world.tick >= 300 and world.phase == "firefighting", 60.0)
    hosts[1].dropped[:] = True  # it takes no more input, so it answers nothing (test_spawner kills one for real)
    graph.spin_until(lambda: world.done and supervisor.done and fire.done, 120.0)
    summary, results = world.summary(), supervisor.results()
    assert summary["lost_drones"] == [7, 8, 9] and supervisor.core.lost.tolist() == [False] * 7 + [True] * 3
    assert summary["completed"] and summary["landed"] == 7
    assert [p["phase"] for p in results["phases"]][-1] == "landed"


def wired_probe(graph, config):
    """A probe in the drones' and the fire's place, discovered by the supervisor."""
    probe = graph.node("probe")
    commands = {i: [] for i in range(config["drones"])}
    reports = {}
    for i in range(config["drones"]):
        probe.create_subscription(Float64MultiArray, topics.drone_topic(i, topics.COMMAND), commands[i].append,
                                  qos.LOCKSTEP, raw=True)
        reports[i] = probe.create_publisher(Float64MultiArray, topics.drone_topic(i, topics.REPORT), qos.LOCKSTEP)
    probe.create_subscription(PointCloud2, topics.FIRE_WATER_DROPS, lambda _: None, qos.LOCKSTEP)
    return commands, reports


def report(**values):
    """A report of tick 0 by drone 0, but for `values`."""
    row = dict.fromkeys(REPORT_FIELDS, 0.0)
    row.update({"battery": 1.0, "x": 2.0, "y": 2.0, "best_k": 300.0, **values})
    return REPORT.encode([row[name] for name in REPORT_FIELDS])


def test_supervisor_rejects_and_logs_bad_reports(graph, small, capfd):
    config = {**small, "drones": 2}
    supervisor = graph.add(SupervisorNode(config, context=graph.context))
    commands, reports = wired_probe(graph, config)
    graph.spin_until(lambda: commands[0] and commands[1], 20.0)  # started: the commands of tick 0
    bad = [report(mode=9.0), report(drone=42.0), report(water_kg=np.nan), report(tick=0.5),
           report(x=1e6), b"\x00\x01\x00\x00garbage"]
    for raw in bad:
        reports[0].publish(raw)
    graph.spin_for(0.5)
    assert not supervisor._have[0]
    assert capfd.readouterr().err.count("rejected report on /drone_000/report") >= 1
    reports[0].publish(report(mode=float(Mode.DOCKED)))
    reports[1].publish(report(drone=1.0, mode=float(Mode.DOCKED)))
    graph.spin_until(lambda: COMMAND.decode(commands[0][-1])[0] == 1, 10.0)  # the commands of tick 1
    tick, phase, land = COMMAND.decode(commands[0][-1])[:3]
    assert (tick, phase, land) == (1, Phase.INITIALISATION, 0.0)


def test_drone_rejects_and_logs_bad_commands(graph, small, capfd):
    config = {**small, "drones": 1}
    host = graph.host(config, [0])
    probe = graph.node("probe")
    command = probe.create_publisher(Float64MultiArray, topics.drone_topic(0, topics.COMMAND), qos.LOCKSTEP)
    graph.spin_until(lambda: command.get_subscription_count() == 1, 10.0)
    good = dict(zip(COMMAND_FIELDS, [0.0, float(Phase.FIREFIGHTING), 0.0, 10.0, 10.0, 300.0]))
    for spoilt in ({"phase": 7.0}, {"land": 0.5}, {"swarm_best_k": np.inf}, {"tick": 0.25}):
        command.publish(COMMAND.encode(list({**good, **spoilt}.values())))
    graph.spin_for(0.5)
    assert not host._commanded[0]
    assert "rejected command" in capfd.readouterr().err
    command.publish(COMMAND.encode(list(good.values())))
    graph.spin_until(lambda: host._commanded[0], 10.0)


class HostProbe:
    """A probe in the world's, the supervisor's and the fire's place for a
    two-drone host, after discovery; it keeps the poses the drones answer."""

    def __init__(self, graph, config):
        probe = graph.node("probe")
        self.config = config
        self.signals = [probe.create_publisher(Image, topics.drone_topic(i, topics.SIGNAL), qos.LOCKSTEP)
                        for i in (0, 1)]
        self.commands = [probe.create_publisher(Float64MultiArray, topics.drone_topic(i, topics.COMMAND),
                                                qos.LOCKSTEP) for i in (0, 1)]
        self.field = probe.create_publisher(Image, topics.FIRE_TEMPERATURE, qos.FIELD)
        self.poses = {0: [], 1: []}  # each drone's answers: (stamp, x y z)
        answers = probe.create_subscription(PointCloud2, topics.DRONE_POSES, self._on_poses, qos.lockstep_gather(2))
        endpoints = [*self.signals, *self.commands, self.field]
        graph.spin_until(lambda: all(p.get_subscription_count() == 1 for p in endpoints)
                         and answers.get_publisher_count() == 1, 10.0)

    def _on_poses(self, msg):
        stamp, ids, xyz = read_poses(msg, 2, 1e3)
        for i, pose in zip(ids.tolist(), xyz):
            self.poses[i].append((stamp, pose))

    def send_commands(self):
        for command in self.commands:
            command.publish(COMMAND.encode([0.0, float(Phase.INITIALISATION), 0.0, 0.0, 0.0, 0.0]))

    def send_field(self):
        fire = fire_model(self.config)
        self.field.publish(ImageCodec(fire.ny, fire.nx).encode(fire.temperature,
                                                               tick_nanoseconds(1, self.config["freq"])))

    def send_signal(self, drone):
        self.signals[drone].publish(encode_stencil(np.zeros((3, 3)), 0))


def test_a_host_drops_a_drone_whose_signals_stopped_and_serves_the_others(graph, small):
    config = {**small, "drones": 2}
    host = graph.host(config, [0, 1])
    probe = HostProbe(graph, config)
    probe.send_field()
    probe.send_commands()
    probe.send_signal(0)  # drone 1 gets none, as if the world had lost it
    graph.spin_until(lambda: probe.poses[0], 10.0)
    assert host.dropped.tolist() == [False, True] and probe.poses[1] == []
    assert probe.poses[0][0][0] == tick_nanoseconds(1, config["freq"])


def test_a_host_whose_commands_came_long_before_the_signals_drops_no_drone(graph, small):
    """At start-up the supervisor's first commands can precede the world's first signals by seconds."""
    config = {**small, "drones": 2}
    host = graph.host(config, [0, 1])
    probe = HostProbe(graph, config)
    probe.send_commands()
    graph.spin_for(2.0)  # longer than the hold-up
    probe.send_field()
    probe.send_signal(0)
    probe.send_signal(1)
    graph.spin_until(lambda: probe.poses[0] and probe.poses[1], 10.0)
    assert not host.dropped.any()


def test_the_supervisor_loses_no_drone_before_the_world_starts_the_tick(graph, small):
    config = {**small, "drones": 2}
    supervisor = graph.add(SupervisorNode(config, drone_timeout_s=0.5, context=graph.context))
    commands, reports = wired_probe(graph, config)
    graph.spin_until(lambda: commands[0] and commands[1], 20.0)
    graph.spin_for(1.5)  # no report at all: the tick has not started
    assert not supervisor.core.lost.any()
    reports[0].publish(report(mode=float(Mode.DOCKED)))
    graph.spin_until(lambda: supervisor.tick == 1, 10.0)  # drone 1 stays silent once drone 0 reported
    assert supervisor.core.lost.tolist() == [False, True]
