"""The lockstep through real rclpy nodes in one process: world and drone
nodes on a private context, driven by an EventsExecutor with bounded waits."""

import numpy as np
from geometry_msgs.msg import PointStamped
from ros_graph import graph  # noqa: F401 (a fixture)
from sensor_msgs.msg import Image

from stig_interfaces_py import qos, topics
from stig_interfaces_py.conversions import decode_pose, encode_pose, encode_stencil, tick_nanoseconds
from stig_mission.factory import drone_group
from stig_mission.inprocess import run_inprocess
from stig_mission.scenario import load_config
from stig_signal_world.world_node import WorldNode

ROS_DOMAIN = 71


def small_config(**overrides):
    return load_config("crossing", {"drones": 6, "max_sim_time": 40.0, **overrides})


def probe_drone(graph, drone_id):
    """A test node in the world's place for one drone: a publisher of its
    signal and the raw poses it answers with, after discovery both ways."""
    probe = graph.node("probe")
    signal = probe.create_publisher(Image, topics.drone_topic(drone_id, topics.SIGNAL), qos.LOCKSTEP)
    answers = []
    poses = probe.create_subscription(PointStamped, topics.drone_topic(drone_id, topics.POSE), answers.append,
                                      qos.LOCKSTEP, raw=True)
    graph.spin_until(lambda: signal.get_subscription_count() == 1 and poses.get_publisher_count() == 1, 10.0)
    return signal, answers


def test_distributed_run_matches_inprocess_engine(graph):
    config = small_config()
    world = graph.add(WorldNode(config, context=graph.context))
    graph.host(config, [0, 1])  # two hosts: batches of different sizes
    graph.host(config, range(2, config["drones"]))
    graph.spin_until(lambda: world.done, 60.0)
    distributed = world.summary()
    reference = run_inprocess(config)
    assert distributed["completed"] and distributed["landed"] == config["drones"]
    for key in ("collisions", "ticks", "mission_duration_s", "trajectory_digest"):
        assert distributed[key] == reference[key], key


def test_a_drone_that_never_appears_is_lost_and_the_run_goes_on(graph):
    config = small_config()
    world = graph.add(WorldNode(config, startup_timeout_s=1.0, context=graph.context))
    graph.host(config, range(1, config["drones"]))
    graph.spin_until(lambda: world.done, 60.0)
    summary = world.summary()
    assert summary["lost_drones"] == [0]
    assert summary["completed"] and summary["landed"] == config["drones"] - 1


def test_world_rejects_invalid_poses_and_loses_a_drone_that_sends_only_those(graph):
    config = small_config(drones=2)
    world = graph.add(WorldNode(config, drone_timeout_s=1.0, context=graph.context))
    graph.host(config, [1])
    impostor = graph.node("impostor")
    bad_pose = impostor.create_publisher(PointStamped, topics.drone_topic(0, topics.POSE), qos.LOCKSTEP)

    def answer_with_nan(_raw):
        stamp = tick_nanoseconds(world.world.tick + 1, config["freq"])
        bad_pose.publish(encode_pose(float("nan"), 1.0, 10.0, stamp))

    impostor.create_subscription(Image, topics.drone_topic(0, topics.SIGNAL), answer_with_nan, qos.LOCKSTEP, raw=True)
    graph.spin_until(lambda: world.world.tick >= 1, 20.0)
    assert world.world.lost.tolist() == [True, False]
    assert np.all(np.isfinite(world.world.position))


def test_drone_ignores_malformed_signals_and_answers_a_repeat_with_the_same_pose(graph):
    config = small_config(drones=1)
    graph.host(config, [0])
    signal, answers = probe_drone(graph, 0)
    good = np.full((3, 3), 0.01)
    for bad in (np.full((3, 3), np.nan), np.full((3, 3), np.inf), -good):
        signal.publish(encode_stencil(bad, 0))
    signal.publish(b"\x00\x01\x00\x00garbage")
    graph.spin_for(0.5)
    assert answers == []
    signal.publish(encode_stencil(good, 0))
    graph.spin_until(lambda: len(answers) == 1, 10.0)
    signal.publish(encode_stencil(good, 0))  # the world asking again for tick 0
    graph.spin_until(lambda: len(answers) == 2, 10.0)
    assert answers[0] == answers[1]
    stamp, _, _, altitude = decode_pose(answers[0], 1e3)
    assert stamp == tick_nanoseconds(1, config["freq"]) and altitude == config["swarm"]["altitude"]


def test_a_host_whose_batch_stalls_answers_the_drones_it_has_signals_for(graph):
    config = small_config(drones=2)
    graph.host(config, [0, 1])
    signal, answers = probe_drone(graph, 0)
    signal.publish(encode_stencil(np.full((3, 3), 0.01), 0))  # drone 1 gets no signal, as if lost
    graph.spin_until(lambda: answers, 10.0)
    alone = drone_group(config, [0])
    alone.step(np.full((1, 3, 3), 0.01))
    _, x, y, _ = decode_pose(answers[0], 1e3)
    assert (x, y) == tuple(alone.position[0])
