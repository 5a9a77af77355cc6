"""The lockstep through real rclpy nodes in one process: world and drone
nodes on a private context, driven by an EventsExecutor with bounded waits."""

import numpy as np
import pytest
from sensor_msgs.msg import Image, PointCloud2

from ros_graph import graph  # noqa: F401 (a fixture)
from scenarios import UNCERTAIN, tight_crossing
from stig_bringup.engine.inprocess import run_inprocess
from stig_interfaces_py.model.config import load_config
from stig_interfaces_py.runtime.readiness import HOST, Announcement
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import POSE_POINT, cloud_message, read_field, read_poses
from stig_interfaces_py.wire.images import StencilData, encode_stencil, stencil_stamp
from stig_interfaces_py.wire.signatures import Refusal
from stig_interfaces_py.wire.stamps import nanoseconds_tick, tick_nanoseconds, tick_stamp
from stig_signal_world.world_node import WorldNode
from stig_swarm_drone.drones import DroneGroup
from stig_swarm_drone.host import host_nodes, process_nodes

UNSIGNED = Signing(None, 30.0)  # the graph's nodes in these tests run unsigned


def small_config(**overrides):
    return load_config("crossing", {"drones": 6, "max_sim_time": 40.0, **overrides})


def probe_host(graph, drone_ids):
    """A test node in the world's place for a host: publishers of its drones'
    signals and the answers it sends (stamp, ids, x y z), after discovery both ways."""
    probe = graph.node("probe")
    signals = [
        probe.create_publisher(Image, topics.drone_topic(i, topics.SIGNAL), qos.LOCKSTEP)
        for i in drone_ids
    ]
    answers = []
    poses = probe.create_subscription(
        PointCloud2,
        topics.DRONE_POSES,
        lambda msg: answers.append(read_poses(msg, 1000, 1e3)),
        qos.lockstep_gather(10),
    )
    graph.spin_until(
        lambda: (
            all(s.get_subscription_count() == 1 for s in signals)
            and poses.get_publisher_count() == 1
        ),
        10.0,
    )
    return signals, answers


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


def test_a_listener_on_a_drones_signal_topic_hears_every_tick_and_changes_nothing(graph):
    """As `ros2 topic echo /drone_001/signal` would: the shard publishes
    drone 1's signals through DDS while something outside its process
    listens, and hands the others over in the process; the run is the
    in-process engine's all the same."""
    config = small_config()
    listener = graph.node("listener")
    heard = []
    subscription = listener.create_subscription(
        Image, topics.drone_topic(1, topics.SIGNAL), heard.append, qos.LOCKSTEP, raw=True
    )
    graph.host(config, range(config["drones"]))
    shard = graph.shards[0]
    graph.spin_until(lambda: shard.signals.outside[1], 10.0)
    assert shard.signals.outside.tolist() == [False, True] + [False] * (config["drones"] - 2)
    world = graph.add(WorldNode(config, context=graph.context))
    graph.spin_until(lambda: world.done, 60.0)
    distributed = world.summary()
    reference = run_inprocess(config)
    for key in ("collisions", "ticks", "mission_duration_s", "trajectory_digest"):
        assert distributed[key] == reference[key], key
    ticks = sorted({nanoseconds_tick(stencil_stamp(raw, 2), config["freq"]) for raw in heard})
    assert ticks == list(range(len(ticks))) and len(ticks) > 100  # drone 1 until it landed
    listener.destroy_subscription(subscription)
    graph.spin_until(lambda: not shard.signals.outside.any(), 10.0)


# Every reading and flight setting off its default at once (issue 13).
def test_uncertain_readings_and_point_mass_flight_through_the_graph_match_the_inprocess_engine(
    graph,
):
    config = small_config(**UNCERTAIN)
    world = graph.add(WorldNode(config, context=graph.context))
    graph.host(config, [0, 1, 2])
    graph.host(config, range(3, config["drones"]))
    graph.spin_until(lambda: world.done, 60.0)
    distributed = world.summary()
    reference = run_inprocess(config)
    assert distributed["completed"]
    for key in ("collisions", "ticks", "mission_duration_s", "trajectory_digest"):
        assert distributed[key] == reference[key], key
    assert reference["trajectory_digest"] != run_inprocess(small_config())["trajectory_digest"]


def test_a_3d_crossing_with_uncertain_readings_through_the_graph_matches_the_inprocess_engine(
    graph,
):
    """Drones in a volume: 27-sample signals, poses with their height, a
    landing to the ground; with every reading and flight setting off its default."""
    config = tight_crossing(**UNCERTAIN)
    world = graph.add(WorldNode(config, context=graph.context))
    graph.host(config, [0, 1, 2, 3, 4])
    graph.host(config, range(5, config["drones"]))
    graph.spin_until(lambda: world.done, 60.0)
    distributed = world.summary()
    reference = run_inprocess(config)
    assert distributed["completed"] and distributed["rejected"] == 0
    for key in ("collisions", "ticks", "mission_duration_s", "trajectory_digest"):
        assert distributed[key] == reference[key], key
    assert world.world.position.shape == (config["drones"], 3)


def test_a_signal_that_comes_twice_within_a_tick_steps_its_drone_once(graph):
    """A signal asked again arrives before the host has the tick's others:
    the drone steps once and its random stream (swarm.stochastic) is drawn once."""
    config = small_config(swarm={"stochastic": True})
    host = graph.host(config, [0, 1])
    samples = np.random.default_rng(3).uniform(0.0, 1.0, (2, 3, 3))
    signals = [encode_stencil(drone, 0) for drone in samples]
    host.submit(0, signals[0])
    host.submit(0, signals[0])  # the same signal again
    assert host.tick == 0  # still waiting for drone 1
    host.submit(1, signals[1])
    reference = DroneGroup.from_config(config, [0, 1])
    reference.step(samples)
    assert host.tick == 1
    np.testing.assert_array_equal(host.drones.position, reference.position)
    for row in (0, 1):  # the next tick: both random streams where the reference's are
        host.submit(row, encode_stencil(samples[row], tick_nanoseconds(1, config["freq"])))
    reference.step(samples)
    np.testing.assert_array_equal(host.drones.position, reference.position)


def test_signed_a_signal_through_dds_that_is_not_the_shards_is_refused_when_the_shards_come(
    graph,
):
    """Signed: another writer's signal for drone 0 comes before the shard
    has computed the tick (so it is taken unchecked); the shard's values,
    handed over in the process, replace it, it is counted as refused, and
    the drones step on the shard's values."""
    config = small_config()
    signing = Signing(bytes(32), config["freq"])
    host, shard = host_nodes(config, [0, 1], signing, context=graph.context)
    for node in process_nodes(host, shard):
        graph.add(node)
    genuine = np.random.default_rng(4).uniform(0.0, 1.0, (2, 3, 3))
    host.submit(0, encode_stencil(genuine[0] + 1.0, 0))  # not the shard's
    assert signing.refused[Refusal.BAD_SIGNATURE] == 0
    host.trust(0, StencilData(genuine, [True, True]))
    host.take_in_process(0, np.array([0, 1]), genuine)
    assert signing.refused[Refusal.BAD_SIGNATURE] == 1
    reference = DroneGroup.from_config(config, [0, 1])
    reference.step(genuine)
    assert host.tick == 1
    np.testing.assert_array_equal(host.drones.position, reference.position)


def test_a_drone_that_never_appears_is_lost_and_the_run_goes_on(graph):
    config = small_config(lockstep={"startup_timeout_s": 1.0})
    world = graph.add(WorldNode(config, context=graph.context))
    graph.host(config, range(1, config["drones"]))
    graph.spin_until(lambda: world.done, 60.0)
    summary = world.summary()
    assert summary["lost_drones"] == [0]
    assert summary["completed"] and summary["landed"] == config["drones"] - 1


def impostor_host(graph, drone, answer):
    """A node that says it hosts `drone` and answers each tick that asks it
    with answer() (a pose point)."""
    impostor = graph.node("impostor")
    poses = impostor.create_publisher(PointCloud2, topics.DRONE_POSES, qos.LOCKSTEP)

    def on_field(raw):
        stamp, ids, _, _, asked = read_field(raw, 1000, 2, 1e3)
        if drone in ids[asked]:
            tick = nanoseconds_tick(stamp, 30.0)
            poses.publish(cloud_message(answer(), tick_stamp(tick + 1, 30.0)))

    field = impostor.create_subscription(
        PointCloud2, topics.LOCKSTEP_FIELD, on_field, qos.LOCKSTEP, raw=True
    )
    ready = Announcement(
        impostor,
        HOST,
        lambda: field.get_publisher_count() > 0 and poses.get_subscription_count() > 0,
        UNSIGNED,
        drones=[drone],
    )
    return ready


@pytest.mark.parametrize(
    "x, why", [(float("nan"), "non-finite"), (25.0, "out of reach in one tick")]
)
def test_world_rejects_invalid_poses_and_loses_a_drone_that_sends_only_those(graph, x, why):
    config = small_config(drones=2, lockstep={"drone_timeout_s": 1.0})
    world = graph.add(WorldNode(config, context=graph.context))
    graph.host(config, [1])

    def bad_pose():
        pose = np.zeros(1, dtype=POSE_POINT)
        pose["x"], pose["y"], pose["z"] = (
            x,
            world.world.position[0, 1],
            config["swarm"]["altitude"],
        )
        return pose

    ready = impostor_host(graph, 0, bad_pose)
    graph.spin_until(lambda: ready.poll() or world.world.tick >= 1, 20.0)
    assert world.world.lost.tolist() == [True, False], why
    assert np.all(np.isfinite(world.world.position)) and world.rejected >= 1


def test_drone_ignores_malformed_signals_and_answers_a_repeat_with_the_same_pose(graph):
    config = small_config(drones=1)
    graph.host(config, [0])
    (signal,), answers = probe_host(graph, [0])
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
    (stamp, ids, xyz), repeated = answers
    assert (
        stamp == repeated[0]
        and np.array_equal(ids, repeated[1])
        and np.array_equal(xyz, repeated[2])
    )
    assert stamp == tick_nanoseconds(1, config["freq"]) and ids.tolist() == [0]
    assert xyz[0, 2] == config["swarm"]["altitude"]


def test_a_host_answers_for_its_drones_in_one_message_and_a_repeat_for_the_drone_asked(graph):
    config = small_config(drones=3)
    graph.host(config, [0, 1, 2])
    signals, answers = probe_host(graph, [0, 1, 2])
    for signal in signals:
        signal.publish(encode_stencil(np.full((3, 3), 0.01), 0))
    graph.spin_until(lambda: answers, 10.0)
    graph.spin_for(0.2)
    ((_, ids, xyz),) = answers  # one message, its drones in the order their signals came
    assert sorted(ids.tolist()) == [0, 1, 2]
    together = DroneGroup.from_config(config, [0, 1, 2])
    together.step(np.full((3, 3, 3), 0.01))
    assert np.array_equal(xyz[:, :2], together.position[ids])
    signals[1].publish(encode_stencil(np.full((3, 3), 0.01), 0))
    graph.spin_until(lambda: len(answers) == 2, 10.0)
    assert answers[1][1].tolist() == [1] and np.array_equal(answers[1][2], xyz[ids == 1])


def test_a_host_drops_a_drone_whose_signal_never_comes_and_answers_the_others(graph):
    config = small_config(drones=2, lockstep={"hold_up_s": 0.5})
    host = graph.host(config, [0, 1])
    signals, answers = probe_host(graph, [0, 1])
    signals[0].publish(encode_stencil(np.full((3, 3), 0.01), 0))  # drone 1 gets none, as if lost
    graph.spin_until(lambda: answers, 10.0)
    alone = DroneGroup.from_config(config, [0])
    alone.step(np.full((1, 3, 3), 0.01))
    _, ids, xyz = answers[0]
    assert ids.tolist() == [0] and tuple(xyz[0, :2]) == tuple(alone.position[0])
    assert host.dropped.tolist() == [False, True]


def test_a_signal_that_comes_twice_steps_its_drone_once_and_draws_its_random_stream_once(graph):
    config = small_config(drones=2, swarm={"stochastic": True})
    graph.host(config, [0, 1])
    signals, answers = probe_host(graph, [0, 1])
    for drone in (0, 0, 1):  # drone 0's signal asked again before drone 1's came
        signals[drone].publish(encode_stencil(np.full((3, 3), 0.01), 0))
        graph.spin_for(0.05)
    graph.spin_until(lambda: answers, 10.0)
    graph.spin_for(0.2)
    together = DroneGroup.from_config(config, [0, 1])
    together.step(np.full((2, 3, 3), 0.01))
    answered = {i: pose for _, ids, xyz in answers for i, pose in zip(ids.tolist(), xyz)}
    assert np.array_equal(np.array([answered[0][:2], answered[1][:2]]), together.position)
