"""The firefighting mission through real rclpy nodes in one process: world,
supervisor, fire and mission drone hosts on a private context. The graph
must reproduce the in-process engine bit for bit, survive a host that dies,
and reject bad reports and commands."""

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray

from ros_graph import graph  # noqa: F401 (a fixture)
from scenarios import SMALL, UNCERTAIN
from stig_bringup.engine.inprocess import run_inprocess
from stig_fire_sim.fire_node import FireNode
from stig_fire_sim.model import FireModel, FireParameters
from stig_interfaces_py.model.config import load_config
from stig_interfaces_py.model.records import COMMAND, REPORT, Mode, Phase
from stig_interfaces_py.runtime.readiness import FIRE, HOST, WORLD, Announcement
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import (
    POSE_POINT,
    cloud_message,
    read_field,
    read_poses,
    readings_message,
)
from stig_interfaces_py.wire.diagnostics import phase_message
from stig_interfaces_py.wire.images import encode_stencil
from stig_interfaces_py.wire.stamps import nanoseconds_tick, tick_nanoseconds, tick_stamp
from stig_interfaces_py.wire.tables import command_message, read_command, table_message
from stig_mission.supervisor_node import SupervisorNode
from stig_signal_world.world_node import WorldNode

UNSIGNED = Signing(None, 30.0)  # the graph's nodes in these tests run unsigned


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    path = tmp_path_factory.mktemp("mission") / "small.yaml"
    path.write_text(SMALL)
    return load_config(str(path))


def with_lockstep(config, **settings):
    return {**config, "lockstep": {**config["lockstep"], **settings}}


def mission_graph(graph, config, hosts):
    world = graph.add(WorldNode(config, context=graph.context))
    supervisor = graph.add(SupervisorNode(config, context=graph.context))
    fire = graph.add(FireNode(config, context=graph.context))
    graph.pollers.append(fire.ready.poll)
    return world, supervisor, fire, [graph.host(config, ids) for ids in hosts]


def test_small_mission_through_the_graph_reaches_landed_and_matches_the_inprocess_engine(
    graph, small
):
    world, supervisor, fire, _ = mission_graph(graph, small, [range(0, 4), range(4, 10)])
    graph.spin_until(lambda: world.done and supervisor.done and fire.done, 120.0)
    distributed = {**world.summary(), **supervisor.results(), **fire.results()}
    reference = run_inprocess(small)
    assert (
        distributed["completed"]
        and distributed["fire_extinguished"]
        and distributed["landed"] == 10
    )
    assert [p["phase"] for p in distributed["phases"]] == [
        "initialisation",
        "firefighting",
        "check",
        "landing",
        "landed",
    ]
    for key in (
        "collisions",
        "ticks",
        "mission_duration_s",
        "trajectory_digest",
        "phases",
        "water_drops",
        "recharges",
        "centroid_distance_m",
        "area_covered",
        "per_drone",
        "fire_extinguished",
        "burning_area_m2",
    ):
        assert distributed[key] == reference[key], key
    assert (
        distributed["resends"] == distributed["supervisor_resends"] == 0
    )  # the handshake lost no first message


def test_a_mission_with_uncertain_readings_and_point_mass_flight_matches_the_inprocess_engine(
    graph, small
):
    config = {**small, **{key: {**small[key], **value} for key, value in UNCERTAIN.items()}}
    world, supervisor, fire, _ = mission_graph(graph, config, [range(0, 4), range(4, 10)])
    graph.spin_until(lambda: world.done and supervisor.done and fire.done, 120.0)
    distributed = {**world.summary(), **supervisor.results(), **fire.results()}
    reference = run_inprocess(config)
    assert distributed["completed"]
    for key in ("collisions", "ticks", "trajectory_digest", "phases", "water_drops"):
        assert distributed[key] == reference[key], key


def test_a_3d_mission_through_the_graph_matches_the_inprocess_engine(graph, small):
    config = {**small, "dimensions": 3}
    world, supervisor, fire, _ = mission_graph(graph, config, [range(0, 4), range(4, 10)])
    graph.spin_until(lambda: world.done and supervisor.done and fire.done, 120.0)
    distributed = {**world.summary(), **supervisor.results(), **fire.results()}
    reference = run_inprocess(config)
    assert distributed["completed"] and distributed["rejected"] == 0
    for key in ("collisions", "ticks", "trajectory_digest", "phases", "water_drops"):
        assert distributed[key] == reference[key], key
    assert reference["trajectory_digest"] != run_inprocess(small)["trajectory_digest"]


def test_a_host_that_hangs_mid_mission_loses_its_drones_and_the_mission_still_ends(graph, small):
    config = with_lockstep(small, drone_timeout_s=1.0)
    world, supervisor, fire, hosts = mission_graph(graph, config, [range(0, 7), range(7, 10)])
    graph.spin_until(lambda: world.world.tick >= 300 and world.phase == "firefighting", 60.0)
    hosts[1].dropped[:] = (
        True  # it takes no more input, so it answers nothing (test_spawner kills one for real)
    )
    graph.spin_until(lambda: world.done and supervisor.done and fire.done, 120.0)
    summary, results = world.summary(), supervisor.results()
    assert (
        summary["lost_drones"] == [7, 8, 9]
        and supervisor.core.lost.tolist() == [False] * 7 + [True] * 3
    )
    assert summary["completed"] and summary["landed"] == 7
    assert [p["phase"] for p in results["phases"]][-1] == "landed"


class HostsProbe:
    """A probe in the place of the drone hosts and the fire, for the
    supervisor: it announces itself ready and keeps the commands it gets."""

    def __init__(self, graph, config):
        probe = graph.node("probe")
        self.config = config
        self.commands = []
        command = probe.create_subscription(
            Float64MultiArray, topics.MISSION_COMMAND, self.commands.append, qos.LOCKSTEP
        )
        self.reports = probe.create_publisher(
            Float64MultiArray, topics.DRONE_REPORTS, qos.LOCKSTEP
        )
        drops = probe.create_subscription(
            PointCloud2, topics.FIRE_WATER_DROPS, lambda _: None, qos.LOCKSTEP
        )
        ids = np.arange(config["drones"])
        self._ready = [
            Announcement(
                probe,
                HOST,
                lambda: (
                    command.get_publisher_count() > 0 and self.reports.get_subscription_count() > 0
                ),
                UNSIGNED,
                drones=ids,
            ),
            Announcement(probe, FIRE, lambda: drops.get_publisher_count() > 0, UNSIGNED),
            Announcement(probe, WORLD, lambda: True, UNSIGNED),
        ]
        graph.pollers += [ready.poll for ready in self._ready]

    def command(self, index=-1):
        return read_command(self.commands[index], self.config["drones"])[0]

    def send(self, **values):
        """A report of tick 0 by drone 0, but for `values`."""
        self.reports.publish(table_message(report_rows(**values)))


def report_rows(drones=(0,), **values):
    rows = np.zeros(len(drones), dtype=REPORT)
    rows["drone"], rows["battery"], rows["x"], rows["y"], rows["best_k"] = (
        drones,
        1.0,
        2.0,
        2.0,
        300.0,
    )
    rows["mode"] = float(Mode.DOCKED)
    for name, value in values.items():
        rows[name] = value
    return rows


def test_the_world_goes_on_with_the_answers_and_stops_where_the_supervisor_says(graph, small):
    """The world starts on the supervisor's first phase, completes each tick
    on its answers alone (the phase is published only when it changes), and
    stops where a phase says the mission ended: the tick after it is asked
    and never completes."""
    config = {**small, "drones": 1}
    world = graph.add(WorldNode(config, context=graph.context))
    host = graph.node("impostor_host")
    supervisor = graph.node("impostor_supervisor")
    poses = host.create_publisher(PointCloud2, topics.DRONE_POSES, qos.LOCKSTEP)
    phase = supervisor.create_publisher(DiagnosticArray, topics.MISSION_PHASE, qos.PHASE)
    asked = []  # the ticks that asked drone 0
    last_answered = 2  # as a host would without the supervisor's command of tick 3

    def on_field(raw):
        tick = nanoseconds_tick(read_field(raw, 1, 2, 1e3)[0], config["freq"])
        asked.append(tick)
        if tick <= last_answered:
            pose = np.zeros(1, dtype=POSE_POINT)  # docked: where the world has it, on the ground
            pose["x"], pose["y"] = world.world.position[0]
            poses.publish(cloud_message(pose, tick_stamp(tick + 1, config["freq"])))

    field = host.create_subscription(
        PointCloud2, topics.LOCKSTEP_FIELD, on_field, qos.LOCKSTEP, raw=True
    )
    ready = Announcement(
        host,
        HOST,
        lambda: field.get_publisher_count() > 0 and poses.get_subscription_count() > 0,
        UNSIGNED,
        drones=[0],
    )
    graph.pollers.append(ready.poll)
    graph.spin_until(lambda: phase.get_subscription_count() > 0, 10.0)

    def say(tick, finished):
        phase.publish(
            phase_message(tick_stamp(tick, config["freq"]), "firefighting", 0.0, finished)
        )

    graph.spin_for(0.5)
    assert not asked  # no tick before the first phase
    say(0, False)  # the phase the mission starts with
    graph.spin_until(lambda: asked and asked[-1] == 3, 20.0)
    assert asked == [0, 1, 2, 3] and world.world.tick == 3 and not world.done
    say(3, finished=True)  # the supervisor's decision on the reports of tick 2
    graph.spin_until(lambda: world.done, 10.0)
    assert world.world.tick == 3 and asked == [0, 1, 2, 3]  # tick 3 was asked, never completed
    assert world.summary()["completed"] and world.summary()["ticks"] == 3


def test_the_supervisor_starts_only_once_the_hosts_the_fire_and_the_world_are_ready(graph, small):
    config = {**small, "drones": 2}
    supervisor = graph.add(SupervisorNode(config, context=graph.context))
    graph.spin_for(1.0)
    assert not supervisor.started
    probe = HostsProbe(graph, config)
    graph.spin_until(lambda: probe.commands, 20.0)  # started: the command of tick 0
    assert probe.command()["tick"] == 0 and supervisor.resends == 0


def test_supervisor_rejects_and_logs_bad_reports(graph, small, capfd):
    config = {**small, "drones": 2}
    supervisor = graph.add(SupervisorNode(config, context=graph.context))
    probe = HostsProbe(graph, config)
    graph.spin_until(lambda: probe.commands, 20.0)
    for bad in (
        {"mode": 9.0},
        {"drone": 42.0},
        {"water_kg": np.nan},
        {"tick": 0.5},
        {"x": 1e6},
        {"tick": 3.0},
    ):
        probe.send(**bad)
        graph.spin_for(0.1)  # one at a time: the supervisor's reader keeps one message per host
    assert supervisor.round.pending.tolist() == [True, True] and supervisor.rejected == 6
    assert capfd.readouterr().err.count(f"rejected a {topics.DRONE_REPORTS} message") >= 1
    probe.reports.publish(table_message(report_rows(drones=(0, 1))))
    graph.spin_until(lambda: probe.command()["tick"] == 1, 10.0)  # the command of tick 1
    assert probe.command()["phase"] == Phase.INITIALISATION


def test_the_supervisor_loses_no_drone_before_the_world_starts_the_tick(graph, small):
    config = with_lockstep({**small, "drones": 2}, drone_timeout_s=0.5)
    supervisor = graph.add(SupervisorNode(config, context=graph.context))
    probe = HostsProbe(graph, config)
    graph.spin_until(lambda: probe.commands, 20.0)
    graph.spin_for(1.5)  # no report at all: the tick has not started
    assert not supervisor.core.lost.any()
    probe.send()
    graph.spin_until(
        lambda: supervisor.tick == 1, 10.0
    )  # drone 1 stays silent once drone 0 reported
    assert supervisor.core.lost.tolist() == [False, True]


class SupervisorProbe:
    """A probe in the world's, the supervisor's and the fire's place for a
    two-drone host, after discovery; it keeps the poses the drones answer and
    answers every probe of the fire with the unburnt field's temperature."""

    def __init__(self, graph, config):
        probe = graph.node("probe")
        self.config = config
        self.fire = FireModel(FireParameters.from_config(config))
        self.answering = True
        self.signals = [
            probe.create_publisher(Image, topics.drone_topic(i, topics.SIGNAL), qos.LOCKSTEP)
            for i in (0, 1)
        ]
        self.command = probe.create_publisher(
            Float64MultiArray, topics.MISSION_COMMAND, qos.LOCKSTEP
        )
        self.readings = probe.create_publisher(PointCloud2, topics.FIRE_READINGS, qos.LOCKSTEP)
        self.probes = []
        probes = probe.create_subscription(
            PointCloud2, topics.FIRE_PROBES, self._on_probe, qos.lockstep_gather(2)
        )
        self.reports = []
        reports = probe.create_subscription(
            Float64MultiArray, topics.DRONE_REPORTS, self.reports.append, qos.LOCKSTEP
        )
        self.poses = {0: [], 1: []}  # each drone's answers: (stamp, x y z)
        answers = probe.create_subscription(
            PointCloud2, topics.DRONE_POSES, self._on_poses, qos.lockstep_gather(2)
        )
        endpoints = [*self.signals, self.command, self.readings]
        graph.spin_until(
            lambda: (
                all(p.get_subscription_count() == 1 for p in endpoints)
                and answers.get_publisher_count() == 1
                and reports.get_publisher_count() == 1
                and probes.get_publisher_count() == 1
            ),
            10.0,
        )

    def _on_poses(self, msg):
        stamp, ids, xyz = read_poses(msg, 2, 1e3)
        for i, pose in zip(ids.tolist(), xyz):
            self.poses[i].append((stamp, pose))

    def send_command(self, phase=Phase.INITIALISATION, land=(0.0, 0.0), **values):
        command = np.zeros(1, dtype=COMMAND)
        command["phase"] = phase
        for name, value in values.items():
            command[name] = value
        self.command.publish(command_message(command, np.array(land)))

    def _on_probe(self, msg):
        stamp, ids, xyz = read_poses(msg, 2, 1e3)
        self.probes.append(stamp)
        if self.answering:
            self.readings.publish(
                readings_message(
                    ids,
                    self.fire.temperature_at(xyz[:, 0], xyz[:, 1]),
                    tick_stamp(nanoseconds_tick(stamp, self.config["freq"]), self.config["freq"]),
                )
            )

    def send_signal(self, drone):
        self.signals[drone].publish(encode_stencil(np.zeros((3, 3)), 0))


def test_a_host_drops_a_drone_whose_signals_stopped_and_serves_the_others(graph, small):
    config = with_lockstep({**small, "drones": 2}, hold_up_s=0.5)
    host = graph.host(config, [0, 1])
    probe = SupervisorProbe(graph, config)
    probe.send_command()
    probe.send_signal(0)  # drone 1 gets none, as if the world had lost it
    graph.spin_until(lambda: probe.poses[0], 10.0)
    assert host.dropped.tolist() == [False, True] and probe.poses[1] == []
    assert probe.poses[0][0][0] == tick_nanoseconds(1, config["freq"])


def test_a_host_whose_command_came_long_before_the_signals_drops_no_drone(graph, small):
    """At start-up the supervisor's first command can precede the world's signals by seconds."""
    config = with_lockstep({**small, "drones": 2}, hold_up_s=0.5)
    host = graph.host(config, [0, 1])
    probe = SupervisorProbe(graph, config)
    probe.send_command()
    graph.spin_for(1.0)  # longer than the hold-up
    probe.send_signal(0)
    probe.send_signal(1)
    graph.spin_until(lambda: probe.poses[0] and probe.poses[1] and probe.reports, 10.0)
    assert not host.dropped.any() and len(probe.reports) == 1


def test_a_host_rejects_and_logs_bad_commands_and_repeats_its_reports_when_asked_again(
    graph, small, capfd
):
    config = {**small, "drones": 2}
    host = graph.host(config, [0, 1])
    probe = SupervisorProbe(graph, config)
    for spoilt in ({"phase": 7.0}, {"land": (0.5, 0.0)}, {"swarm_best_k": np.inf}, {"tick": 0.25}):
        probe.send_command(**spoilt)
        graph.spin_for(0.1)
    assert host._command is None
    assert f"rejected a {topics.MISSION_COMMAND} message" in capfd.readouterr().err
    probe.send_command(phase=Phase.FIREFIGHTING)
    probe.send_signal(0)
    probe.send_signal(1)
    graph.spin_until(lambda: probe.reports, 10.0)
    probe.send_command(phase=Phase.FIREFIGHTING)  # the supervisor asking again for tick 0
    graph.spin_until(lambda: len(probe.reports) == 2, 10.0)
    first, again = probe.reports
    assert list(first.data) == list(again.data) and host.tick == 1


def test_a_host_asked_again_before_the_fire_answered_asks_the_fire_again(graph, small):
    config = {**small, "drones": 2}
    host = graph.host(config, [0, 1])
    probe = SupervisorProbe(graph, config)
    probe.answering = False  # the fire's answer to the first probe is lost
    probe.send_command()
    probe.send_signal(0)
    probe.send_signal(1)
    graph.spin_until(lambda: probe.probes, 10.0)
    probe.answering = True
    probe.send_command()  # the supervisor asking again
    graph.spin_until(lambda: probe.reports, 10.0)
    assert probe.probes[1:] == probe.probes[:1]  # the same probe, once more
    assert probe.probes[0] == tick_nanoseconds(1, config["freq"]) and host.tick == 1
