"""Attacks on the signed lockstep, through the whole graph as a user starts
it: a node of the graph's domain that is not the graph's forges, replays
and floods lockstep messages, and the run still gives the in-process
engine's numbers; a key file that cannot be used stops the spawner and a
drone host before any process starts. Every process is reaped, also when
a test fails; every wait is for an event, bounded only to fail a hang."""

import json
import secrets
import sys
import threading
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray

from scenarios import SMALL
from scripts_run import SPAWN, ros_environment
from stig_bringup.engine.inprocess import run_inprocess
from stig_interfaces_py.model.config import load_config
from stig_interfaces_py.model.records import COMMAND, REPORT, Phase
from stig_interfaces_py.runtime.signing import type_name
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import (
    POSE_POINT,
    cloud_message,
    drops_message,
    encode_field,
    readings_message,
)
from stig_interfaces_py.wire.diagnostics import phase_message
from stig_interfaces_py.wire.images import stencil_message
from stig_interfaces_py.wire.signatures import TopicSignature
from stig_interfaces_py.wire.stamps import (
    NANOSECONDS,
    nanoseconds_tick,
    tick_nanoseconds,
    tick_stamp,
)
from stig_interfaces_py.wire.tables import command_message, table_message

BOUND_S = 300.0  # fails a test whose run hangs; a healthy one ends long before
RUN_KEYS = ("collisions", "mission_duration_s", "trajectory_digest", "phases", "water_drops")
VICTIM = 7  # the drone the forged messages are about
FLOOD_S = 10.0
FLOOD_RATE = 10_000  # messages a second on the two topics together, at least
FLOOD_BURST = 10  # messages on each topic back to back

# Every lockstep topic of the mission: its type and the QoS the graph uses.
LOCKSTEP = {
    topics.drone_topic(VICTIM, topics.SIGNAL): (Image, qos.LOCKSTEP),
    topics.DRONE_POSES: (PointCloud2, qos.LOCKSTEP),
    topics.DRONE_REPORTS: (Float64MultiArray, qos.LOCKSTEP),
    topics.MISSION_COMMAND: (Float64MultiArray, qos.LOCKSTEP),
    topics.FIRE_PROBES: (PointCloud2, qos.LOCKSTEP),
    topics.FIRE_READINGS: (PointCloud2, qos.LOCKSTEP),
    topics.FIRE_WATER_DROPS: (PointCloud2, qos.LOCKSTEP),
    topics.MISSION_PHASE: (DiagnosticArray, qos.PHASE),
    topics.LOCKSTEP_READY: (DiagnosticStatus, qos.ready(1)),
    topics.LOCKSTEP_FIELD: (PointCloud2, qos.LOCKSTEP),
}
# The signals carry no signature of their own: a host checks them against
# what its field shard computed from the world's signed tick.
SIGNED = [topic for topic, (msg_type, _) in LOCKSTEP.items() if msg_type is not Image]


@pytest.fixture(scope="module")
def small_mission(tmp_path_factory):
    path = tmp_path_factory.mktemp("mission") / "small.yaml"
    path.write_text(SMALL)
    return path


@pytest.fixture(scope="module")
def reference(small_mission) -> dict:
    return run_inprocess(load_config(str(small_mission)))


@pytest.fixture
def spawn(reaped, ros_domain):
    def _start(output, *args):
        return reaped(
            [sys.executable, str(SPAWN), "--output", str(output), *args],
            ros_environment(ros_domain),
        )

    return _start


class Intruder:
    """A node on the graph's domain, not the graph's: each /clock tick
    (once the run has begun) calls `on_tick(tick)` in a thread of its own."""

    def __init__(self, context, freq: float, on_tick):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.freq, self.on_tick = freq, on_tick
        self.node = rclpy.create_node("intruder", context=context)
        self.publishers = {
            topic: self.node.create_publisher(msg_type, topic, profile)
            for topic, (msg_type, profile) in LOCKSTEP.items()
        }
        self.node.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.ticks = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin)

    def _on_clock(self, msg: Clock) -> None:
        self.ticks += 1
        ns = msg.clock.sec * NANOSECONDS + msg.clock.nanosec
        self.on_tick(nanoseconds_tick(ns, self.freq))

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *_):
        self._stop.set()
        self._thread.join()
        self.executor.shutdown()
        self.node.destroy_node()


def plausible_messages(tick: int, freq: float, drones: int) -> dict:
    """Well-formed messages that the graph's validators take, stamped for
    the tick in progress: drone VICTIM at (25, 25) with a steep false
    gradient, a hot reading and a report of its own, a command that lands
    everyone, water on the fire, a phase that ends the mission and a ready
    host that does not exist."""
    now, end = tick_stamp(tick, freq), tick_stamp(tick + 1, freq)
    pose = np.zeros(1, dtype=POSE_POINT)
    pose["drone"], pose["x"], pose["y"], pose["z"] = VICTIM, 25.0, 25.0, 10.0
    report = np.zeros(1, dtype=REPORT)
    report["drone"], report["tick"], report["x"], report["y"] = VICTIM, tick, 25.0, 25.0
    report["airborne"], report["best_k"], report["sees_fire"] = 1.0, 1200.0, 1.0
    command = np.zeros(1, dtype=COMMAND)
    command["tick"], command["phase"] = tick, int(Phase.LANDING)
    ready = DiagnosticStatus(
        name="/drone_host_900_909",
        message="ready",
        values=[KeyValue(key="role", value="host"), KeyValue(key="drones", value="0-9")],
    )
    gradient = np.array([[100.0, 100.0, 100.0], [0.0, 0.0, 0.0], [-100.0, -100.0, -100.0]])
    stencil = np.exp(gradient / 50)
    field = deserialize_message(
        encode_field(
            np.array([3, VICTIM]),
            np.array([[25.5, 25.0], [25.0, 25.0]]),  # drone 3 beside the victim
            np.ones(2, dtype=bool),
            np.ones(2, dtype=bool),
            10.0,
            tick_nanoseconds(tick, freq),
        ),
        PointCloud2,
    )
    return {
        topics.drone_topic(VICTIM, topics.SIGNAL): stencil_message(stencil, now),
        topics.LOCKSTEP_FIELD: field,  # as the world's: the shards would compute a false field
        topics.DRONE_POSES: cloud_message(pose, end),
        topics.DRONE_REPORTS: table_message(report),
        topics.MISSION_COMMAND: command_message(command, np.ones(drones)),
        topics.FIRE_PROBES: cloud_message(pose, end),
        topics.FIRE_READINGS: readings_message(np.array([VICTIM]), np.array([1200.0]), end),
        topics.FIRE_WATER_DROPS: drops_message(np.array([[30.0, 30.0, 500.0]]), end),
        topics.MISSION_PHASE: phase_message(end, "landed", 0.0, True),
        topics.LOCKSTEP_READY: ready,
    }


def _spawned_run(spawn, output, small_mission) -> dict:
    proc = spawn(output, "--scenario", str(small_mission), "--processes", "2")
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 0, err
    return json.loads((output / "results.json").read_text())


def _assert_as_inprocess(run: dict, reference: dict) -> None:
    for key in RUN_KEYS:
        assert run[key] == reference[key], key
    assert run["completed"]


def test_forged_messages_on_every_lockstep_topic_change_nothing_and_are_counted(
    spawn, tmp_path, small_mission, reference, ros_context
):
    config = load_config(str(small_mission))
    wrong_keys = {
        topic: TopicSignature(secrets.token_bytes(32), topic, type_name(LOCKSTEP[topic][0]))
        for topic in SIGNED
    }

    def forge(tick: int) -> None:
        for topic, msg in plausible_messages(tick, config["freq"], config["drones"]).items():
            raw = serialize_message(msg)
            intruder.publishers[topic].publish(raw)  # unsigned
            if topic in wrong_keys:
                intruder.publishers[topic].publish(wrong_keys[topic].sign(raw))

    with Intruder(ros_context, config["freq"], forge) as intruder:
        run = _spawned_run(spawn, tmp_path, small_mission)
    _assert_as_inprocess(run, reference)
    refused = run["rejected_by_reason"]
    assert intruder.ticks > 0
    assert refused["unsigned"] > 0 and refused["bad_signature"] > 0, refused


def test_genuine_messages_replayed_later_or_on_another_topic_change_nothing(
    spawn, tmp_path, small_mission, reference, ros_context
):
    """A recorder keeps the run's own signed messages and sends them again:
    those of ticks long done on their own topics, and drone 3's newest
    signal on drone VICTIM's topic."""
    config = load_config(str(small_mission))
    recorded: dict[str, list[bytes]] = {topic: [] for topic in LOCKSTEP}
    recorded[topics.drone_topic(3, topics.SIGNAL)] = []
    lock = threading.Lock()

    def replay(tick: int) -> None:
        if tick < 30:
            return
        with lock:
            for topic, messages in recorded.items():
                if len(messages) > 20 and topic in LOCKSTEP:
                    intruder.publishers[topic].publish(messages.pop(0))  # a tick long done
            if recorded[topics.drone_topic(3, topics.SIGNAL)]:
                newest = recorded[topics.drone_topic(3, topics.SIGNAL)][-1]
                intruder.publishers[topics.drone_topic(VICTIM, topics.SIGNAL)].publish(newest)

    with Intruder(ros_context, config["freq"], replay) as intruder:
        for topic in recorded:
            msg_type, profile = LOCKSTEP.get(topic, (Image, qos.LOCKSTEP))

            def keep(raw, topic=topic):
                with lock:
                    recorded[topic].append(raw)

            intruder.node.create_subscription(msg_type, topic, keep, profile, raw=True)
        run = _spawned_run(spawn, tmp_path, small_mission)
    _assert_as_inprocess(run, reference)
    refused = run["rejected_by_reason"]
    assert refused["replayed"] > 0 and refused["bad_signature"] > 0, refused
    assert refused["unsigned"] == 0


def test_a_flood_on_a_signal_and_the_poses_is_survived(
    spawn, tmp_path, small_mission, reference, ros_context
):
    """As fast as one Python thread can publish (at least FLOOD_RATE
    messages a second), for FLOOD_S seconds from the run's first tick or
    until it ends; the run's own speed beside it is printed (pytest -s)."""
    config = load_config(str(small_mission))
    started = threading.Event()
    with Intruder(ros_context, config["freq"], lambda tick: started.set()) as intruder:
        signal = intruder.publishers[topics.drone_topic(VICTIM, topics.SIGNAL)]
        poses = intruder.publishers[topics.DRONE_POSES]
        forged = plausible_messages(0, config["freq"], config["drones"])
        signal_raw = serialize_message(forged[topics.drone_topic(VICTIM, topics.SIGNAL)])
        poses_raw = serialize_message(forged[topics.DRONE_POSES])
        proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "2")
        sent, flood_s = 0, 0.0
        deadline = time.monotonic() + BOUND_S
        while not started.is_set():
            assert proc.poll() is None and time.monotonic() < deadline, "the run never began"
            started.wait(0.05)
        begun = time.monotonic()
        while proc.poll() is None and (flood_s := time.monotonic() - begun) < FLOOD_S:
            for _ in range(FLOOD_BURST):
                signal.publish(signal_raw)
                poses.publish(poses_raw)
            sent += 2 * FLOOD_BURST
        out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 0, err
    run = json.loads((tmp_path / "results.json").read_text())
    _assert_as_inprocess(run, reference)
    rate = sent / flood_s
    assert rate >= FLOOD_RATE, f"the flood reached only {rate:.0f} messages a second"
    assert run["rejected_by_reason"]["unsigned"] > 0
    print(
        f"flood: {sent} messages in {flood_s:.1f} s ({rate:.0f}/s); the run: {run['ticks']} "
        f"ticks in {run['wall_time_s']:.1f} s"
    )


@pytest.mark.parametrize(
    "make, named",
    [
        (lambda p: None, "does not exist"),
        (lambda p: p.mkdir(), "cannot be read"),
        (lambda p: p.write_bytes(bytes(16)), "holds 16 bytes"),
    ],
    ids=["missing", "a folder", "wrong size"],
)
def test_a_key_file_that_cannot_be_used_stops_before_any_process_starts(
    spawn, tmp_path, make, named
):
    key = tmp_path / "given.key"
    make(key)
    proc = spawn(tmp_path / "run", "-n", "4", "--key-file", str(key))
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 2
    assert err.count("\n") == 1 and named in err and str(key) in err, err
    assert not (tmp_path / "run").exists()  # nothing started, nothing written


def test_a_drone_host_with_a_key_file_that_cannot_be_used_exits_2_with_one_line(
    reaped, tmp_path, small_mission, ros_domain
):
    key = tmp_path / "short.key"
    key.write_bytes(bytes(31))
    proc = reaped(
        [
            sys.executable,
            "-m",
            "stig_swarm_drone.host",
            "--config",
            str(small_mission),
            "--drones",
            "0-4",
            "--key-file",
            str(key),
        ],
        ros_environment(ros_domain),
    )
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 2 and out == ""
    assert err == (
        f"stig_swarm_drone.host: error: key file {key} holds 31 bytes; a lockstep key is "
        "32 bytes\n"
    )
