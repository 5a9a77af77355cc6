"""The whole graph as a user starts it: scripts/spawn_swarm.py with separate
world, drone host, and (on the mission) supervisor and fire processes, and
what happens when they fail. Every process started here is reaped, also when
a test fails; every wait is for an event (a child started, the graph's
/clock reached a time), bounded only to fail a test that hangs."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from scenarios import SMALL
from scripts_run import SPAWN, ros_environment
from stig_bringup.engine.inprocess import run_inprocess
from stig_bringup.spawner.deployment import split_drones
from stig_bringup.spawner.shared_memory import shm_files
from stig_interfaces_py.model.config import load_config
from stig_interfaces_py.runtime.graph_lock import lock_path
from stig_interfaces_py.wire import qos, topics

RUN_KEYS = ("collisions", "mission_duration_s", "trajectory_digest")
BOUND_S = 300.0  # fails a test whose run hangs; a healthy one ends long before


@pytest.fixture
def spawn(reaped, ros_domain):
    """Starts spawn_swarm.py on the module's domain (or `domain`); kills
    whatever is left of it at teardown. The process knows its domain."""

    def _start(output, *args, domain=ros_domain):
        proc = reaped(
            [sys.executable, str(SPAWN), "--output", str(output), *args], ros_environment(domain)
        )
        proc.ros_domain = domain
        return proc

    return _start


@pytest.fixture(scope="module")
def other_domain(domains) -> int:
    """A second domain of the module's, for a second graph beside the first."""
    return domains.take()


def results(output: Path) -> dict:
    return json.loads((output / "results.json").read_text())


def children(pid: int) -> list[int]:
    return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


def cmdline(pid: int) -> str:
    return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def child_running(proc, text: str) -> int:
    """The pid of the child whose command line contains `text`, once it has
    one (a child just forked still shows the spawner's command line)."""
    deadline = time.monotonic() + BOUND_S
    while True:
        for pid in children(proc.pid):
            try:
                if text in cmdline(pid):
                    return pid
            except FileNotFoundError:
                pass
        assert time.monotonic() < deadline and proc.poll() is None, f"no child runs {text!r}"
        time.sleep(0.05)


def wait_for_children(proc, count) -> list[int]:
    deadline = time.monotonic() + BOUND_S
    while len(kids := children(proc.pid)) < count:
        if proc.poll() is not None:
            pytest.fail(
                f"spawn_swarm.py exited with status {proc.returncode}: {proc.communicate()[1]}"
            )
        assert time.monotonic() < deadline, "children did not start"
        time.sleep(0.05)
    return kids


# Waits in a process of its own, which has left the domain by the time the
# test goes on: a participant in the test process would hold the graph's
# shared-memory files while the spawner cleans them up.
CLOCK_WAITER = """
import sys
import rclpy
from rosgraph_msgs.msg import Clock
from stig_interfaces_py.wire import qos, topics
target = float(sys.argv[1])
rclpy.init()
node = rclpy.create_node("clock_waiter")
reached = []
node.create_subscription(
    Clock, topics.CLOCK, lambda m: reached.append(m.clock.sec + 1e-9 * m.clock.nanosec >= target),
    qos.CLOCK,
)
while not any(reached):
    rclpy.spin_once(node, timeout_sec=0.1)
node.destroy_node()
rclpy.shutdown()
"""


def clock(proc, sim_time_s: float) -> None:
    """Returns once the graph of spawn_swarm.py `proc` has reached sim_time_s
    of sim time on its /clock."""
    waiter = subprocess.Popen(
        [sys.executable, "-c", CLOCK_WAITER, str(sim_time_s)],
        env=ros_environment(proc.ros_domain),
    )
    try:
        deadline = time.monotonic() + BOUND_S
        while waiter.poll() is None:
            assert proc.poll() is None, (
                f"the run ended before {sim_time_s} s of sim time: {proc.communicate()[1]}"
            )
            assert time.monotonic() < deadline, f"the clock did not reach {sim_time_s} s"
            time.sleep(0.05)
        assert waiter.returncode == 0
    finally:
        if waiter.poll() is None:
            waiter.kill()
        waiter.wait()


def stale_shm(before: set[str]) -> set[str]:
    """Fast DDS files made since `before` that no live process holds."""
    held = set()
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            held.update(os.readlink(fd).rsplit("/", 1)[-1] for fd in (proc / "fd").iterdir())
            held.update(
                Path(line.split(maxsplit=5)[-1]).name
                for line in (proc / "maps").read_text().splitlines()
                if "fastrtps_" in line
            )
        except OSError:
            continue
    return shm_files() - before - held


def test_a_3d_crossing_through_the_spawned_graph_matches_the_inprocess_engine(spawn, tmp_path):
    args = ("--scenario", "crossing", "-n", "12", "--dimensions", "3", "--max-sim-time", "40")
    runs = {}
    for name, extra in (("ros", ("--processes", "2")), ("inprocess", ("--engine", "inprocess"))):
        proc = spawn(tmp_path / name, *args, *extra)
        out, err = proc.communicate(timeout=BOUND_S)
        assert proc.returncode == 0, err
        runs[name] = results(tmp_path / name)
        assert np.load(tmp_path / name / "trajectory.npy").shape == (
            runs[name]["ticks"] + 1,
            12,
            3,
        )
    assert runs["ros"]["completed"] and runs["ros"]["dimensions"] == 3
    for key in RUN_KEYS:
        assert runs["ros"][key] == runs["inprocess"][key], key


@pytest.fixture(scope="module")
def small_mission(tmp_path_factory):
    path = tmp_path_factory.mktemp("mission") / "small.yaml"
    path.write_text(SMALL)
    return path


# ---- healthy runs
# -------------------------------------------------------------------------------------------


def test_process_split_changes_nothing_and_matches_the_inprocess_engine(spawn, tmp_path):
    args = (
        "--scenario",
        "crossing",
        "-n",
        "12",
        "--speed",
        "10",
        "--freq",
        "30",
        "--max-sim-time",
        "40",
    )
    runs = {}
    for name, extra in (
        ("p1", ("--processes", "1")),
        ("p4", ("--processes", "4")),
        ("inprocess", ("--engine", "inprocess")),
    ):
        proc = spawn(tmp_path / name, *args, *extra)
        out, err = proc.communicate(timeout=BOUND_S)
        assert proc.returncode == 0, err
        runs[name] = results(tmp_path / name)
    assert (
        runs["p1"]["completed"] and runs["p1"]["processes"] == 1 and runs["p4"]["processes"] == 4
    )
    for key in RUN_KEYS:
        assert runs["p1"][key] == runs["p4"][key] == runs["inprocess"][key], key
    assert (
        runs["p1"]["resends"] == runs["p4"]["resends"] == 0
    )  # the handshake: no first message lost
    assert runs["p4"]["peak_rss_mb"]["world"] > 0 and all(
        m > 0 for m in runs["p4"]["peak_rss_mb"]["hosts"]
    )


def test_the_small_mission_in_processes_reaches_landed_and_matches_the_inprocess_engine(
    spawn, tmp_path, small_mission
):
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "2")
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 0, err
    run, reference = results(tmp_path), run_inprocess(load_config(str(small_mission)))
    assert run["completed"] and run["fire_extinguished"] and run["phases"][-1]["phase"] == "landed"
    for key in (*RUN_KEYS, "phases", "water_drops", "per_drone", "burning_area_m2"):
        assert run[key] == reference[key], key
    assert run["resends"] == run["supervisor_resends"] == 0
    assert not {"dropped", "field_ticks", "field_rejected"} & run.keys()  # host 0's, not the run's
    peak = run["peak_rss_mb"]
    # The fire runs in the world's process, the supervisor in the first host's.
    assert "fire" not in peak and len(peak["hosts"]) == 1
    peaks = [peak["world"], peak["supervisor"], *peak["hosts"]]
    assert all(p > 0 for p in peaks) and len(set(peaks)) > 1  # its own, not the spawner's
    assert "collisions C = " in out and "phases: initialisation 0.0 s, firefighting 3.0 s" in out
    assert (tmp_path / "mission.png").stat().st_size > 0 and not (
        tmp_path / "snapshots.npz"
    ).exists()
    assert {p.name for p in (tmp_path / "logs").iterdir()} == {
        "world.log",
        "supervisor.log",
        "host_1.log",
    }


def test_two_graphs_on_two_domains_run_at_once_and_each_equals_its_inprocess_run(
    spawn, other_domain, tmp_path
):
    args = ("--scenario", "crossing", "-n", "10", "--speed", "10", "--max-sim-time", "40")
    first = spawn(tmp_path / "a", *args, "--seed", "1")
    second = spawn(tmp_path / "b", *args, "--seed", "2", domain=other_domain)
    for proc in (first, second):
        assert proc.wait(timeout=BOUND_S) == 0, proc.communicate()[1]
    for name, seed in (("a", 1), ("b", 2)):
        reference = run_inprocess(
            load_config(
                "crossing", {"drones": 10, "speed": 10.0, "max_sim_time": 40.0, "seed": seed}
            )
        )
        assert results(tmp_path / name)["trajectory_digest"] == reference["trajectory_digest"]
    assert (
        results(tmp_path / "a")["trajectory_digest"]
        != results(tmp_path / "b")["trajectory_digest"]
    )


def test_the_graph_shows_plain_ros_topics_and_one_node_per_drone(spawn, tmp_path, ros_context):
    """What `ros2 topic list -t` and `ros2 node list` would show, seen by a probe node."""
    import rclpy

    proc = spawn(tmp_path, "-n", "5", "--processes", "2", "--max-sim-time", "30", "--real-time")
    probe = rclpy.create_node("graph_probe", context=ros_context)
    try:
        expected = {
            "/clock": "rosgraph_msgs/msg/Clock",
            "/world/metrics": "diagnostic_msgs/msg/DiagnosticStatus",
            "/mission/phase": "diagnostic_msgs/msg/DiagnosticArray",
            "/mission/command": "std_msgs/msg/Float64MultiArray",
            "/drone_reports": "std_msgs/msg/Float64MultiArray",
            "/lockstep/ready": "diagnostic_msgs/msg/DiagnosticStatus",
            "/fire/temperature": "sensor_msgs/msg/Image",
            "/fire/status": "diagnostic_msgs/msg/DiagnosticStatus",
            "/fire/water_drops": "sensor_msgs/msg/PointCloud2",
            "/fire/probes": "sensor_msgs/msg/PointCloud2",
            "/fire/readings": "sensor_msgs/msg/PointCloud2",
            "/drone_poses": "sensor_msgs/msg/PointCloud2",
            "/lockstep/field": "sensor_msgs/msg/PointCloud2",
        }
        for i in range(5):
            expected[f"/drone_{i:03d}/signal"] = "sensor_msgs/msg/Image"
        expected_nodes = (
            {"/world", "/supervisor", "/fire"}
            | {f"/drone_{i:03d}/drone" for i in range(5)}
            | {f"/drone_host_{ids[0]:03d}_{ids[-1]:03d}" for ids in split_drones(5, 2)}
            | {f"/field_shard_{ids[0]:03d}_{ids[-1]:03d}" for ids in split_drones(5, 2)}
        )
        deadline = time.monotonic() + BOUND_S
        while True:
            found = dict(probe.get_topic_names_and_types())
            nodes = {
                f"{ns.rstrip('/')}/{name}" for name, ns in probe.get_node_names_and_namespaces()
            }
            if all(t in found for t in expected) and expected_nodes <= nodes:
                break
            assert time.monotonic() < deadline and proc.poll() is None, (
                f"graph incomplete: {sorted(found)} {nodes}"
            )
            time.sleep(0.2)
        assert {t: found[t] for t in expected} == {t: [kind] for t, kind in expected.items()}
        # Each drone node hears its own signal and nothing else: the world's
        # tick, every drone's pose, goes to the field shards only.
        for i in range(5):
            namespace = f"/drone_{i:03d}"
            assert probe.get_subscriber_names_and_types_by_node("drone", namespace) == [
                (f"{namespace}/signal", ["sensor_msgs/msg/Image"])
            ]
        for ids in split_drones(5, 2):
            shard = f"field_shard_{ids[0]:03d}_{ids[-1]:03d}"
            assert probe.get_subscriber_names_and_types_by_node(shard, "/") == [
                ("/lockstep/field", ["sensor_msgs/msg/PointCloud2"])
            ]
            written = {t for t, _ in probe.get_publisher_names_and_types_by_node(shard, "/")}
            assert written - {"/parameter_events"} == {f"/drone_{i:03d}/signal" for i in ids}
        # What `ros2 param get /world freq` and `ros2 param get /drone_host_002_004 drone_range`
        # answer.
        assert parameters(probe, "/world", ["freq", "drones", "scenario"]) == [
            30.0,
            5,
            "firefighting",
        ]
        assert parameters(probe, "/drone_host_002_004", ["drone_range"]) == ["2-4"]
    finally:
        probe.destroy_node()
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=BOUND_S)


def parameters(node, remote: str, names: list[str]) -> list:
    """The values of a remote node's parameters, through its parameter services."""
    import rclpy
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(node, remote)
    assert client.wait_for_services(timeout_sec=60.0), f"{remote} has no parameter services"
    executor = rclpy.executors.SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        future = client.get_parameters(names)
        executor.spin_until_future_complete(future, timeout_sec=BOUND_S)
    finally:
        executor.remove_node(node)
        executor.shutdown()
    return [parameter_value_to_python(value) for value in future.result().values]


@pytest.mark.parametrize("value, status", [("30.0", 0), ("40.0", 2)])
def test_a_node_process_takes_ros_arguments_and_refuses_a_parameter_that_contradicts_its_scenario(
    ros_domain, tmp_path, value, status
):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(
        "scenario: crossing\ndrones: 1\nlockstep:\n  startup_timeout_s: 0.5\n"
    )  # no host: over at once
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "stig_signal_world",
            "--config",
            str(scenario),
            "--ros-args",
            "--log-level",
            "warn",
            "-r",
            "__ns:=/elsewhere",
            "-p",
            f"freq:={value}",
        ],
        env=ros_environment(ros_domain),
        capture_output=True,
        text=True,
        timeout=BOUND_S,
    )
    assert proc.returncode == status, proc.stderr
    if status == 0:
        assert json.loads(proc.stdout.splitlines()[-1])["result"]["lost_drones"] == [0]
    else:
        assert (
            "stig_signal_world: error: parameter 'freq' comes from the scenario file (30.0)"
            in proc.stderr
        )


def test_the_world_and_the_fire_share_a_cpu_apart_from_the_hosts_and_the_supervisor(
    spawn, tmp_path, small_mission
):
    """In a real mission the world's process, which runs the fire too, is
    pinned to one CPU, and the drone hosts' (the first runs the supervisor
    too) to the others: the nodes that share a CPU share a process."""
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("needs two CPUs")
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--real-time")
    try:
        pids = {
            "world": child_running(proc, "--parts world,fire"),
            "supervisor": child_running(proc, "--parts supervisor,host"),
        }
        assert len(children(proc.pid)) == 2  # one host: the supervisor's process
        deadline = time.monotonic() + BOUND_S  # each pins itself once set up
        while True:
            cpus = {name: os.sched_getaffinity(pid) for name, pid in pids.items()}
            if len(cpus["world"]) == 1 and not cpus["world"] & cpus["supervisor"]:
                break
            assert time.monotonic() < deadline, f"not pinned apart: {cpus}"
            time.sleep(0.1)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=BOUND_S)  # past that, the spawn fixture kills it


# ---- faults
# -------------------------------------------------------------------------------------------------


def slow_crossing(spawn, output, max_sim_time, scenario="crossing"):
    """Ten drones on two hosts at 2 m/s in real time: a run long enough to
    harm one of its processes mid-flight."""
    return spawn(
        output,
        "--scenario",
        scenario,
        "-n",
        "10",
        "--processes",
        "2",
        "--speed",
        "2",
        "--max-sim-time",
        str(max_sim_time),
        "--real-time",
    )


def test_a_killed_drone_host_loses_its_drones_and_the_run_still_ends(spawn, tmp_path):
    proc = slow_crossing(spawn, tmp_path, 6)
    kids = wait_for_children(proc, 3)
    victim = child_running(proc, "--drones 5-9")
    clock(proc, 2.0)  # mid-run: the run lasts 6 s of sim time, paced to wall time
    os.kill(victim, signal.SIGKILL)
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 0, err
    run = results(tmp_path)
    assert run["lost_drones"] == [5, 6, 7, 8, 9]
    assert run["sim_time_s"] == pytest.approx(6.0) and not run["interrupted"]
    assert not any(alive(pid) for pid in kids)


def test_a_frozen_drone_host_loses_its_drones_and_its_late_answers_change_nothing(spawn, tmp_path):
    timeout = tmp_path / "timeout.yaml"
    timeout.write_text("scenario: crossing\nlockstep:\n  drone_timeout_s: 1.0\n  hold_up_s: 0.5\n")
    proc = slow_crossing(spawn, tmp_path / "run", 8, scenario=str(timeout))
    victim = child_running(proc, "--drones 5-9")
    clock(proc, 2.0)
    os.kill(victim, signal.SIGSTOP)
    try:
        clock(
            proc, 4.0
        )  # its drones were declared lost 1 s after they went silent, and the run went on
    finally:
        os.kill(victim, signal.SIGCONT)  # it answers the ticks it missed, late
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 0, err
    run = results(tmp_path / "run")
    assert (
        run["lost_drones"] == [5, 6, 7, 8, 9]
        and run["sim_time_s"] == pytest.approx(8.0)
        and not run["interrupted"]
    )
    trajectory = np.load(tmp_path / "run" / "trajectory.npy")
    frozen_from = round(4.0 * 30)
    assert np.all(
        trajectory[frozen_from:, 5:] == trajectory[frozen_from, 5:]
    )  # lost drones left the field
    assert np.any(trajectory[-1, :5] != trajectory[frozen_from, :5])


def test_a_child_that_does_not_stop_when_asked_is_killed_and_the_run_still_ends(
    spawn, tmp_path, small_mission
):
    """A reporting child frozen at Ctrl-C, as one stuck in its middleware's
    shutdown would be, is killed CHILD_STOP_TIMEOUT_S after its SIGTERM: the
    spawner ends with the others' results instead of waiting for it."""
    proc = spawn(tmp_path / "run", "--scenario", str(small_mission), "--real-time")
    world = child_running(proc, "--parts world,fire")
    clock(proc, 1.0)
    os.kill(world, signal.SIGSTOP)
    try:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=BOUND_S)
        outlived = alive(world)
    finally:
        if alive(world):  # a stopped process would not act on the SIGTERM of its parent's death
            os.kill(world, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "the world process did not stop within 10 s of SIGTERM; killed it" in err
    assert results(tmp_path / "run")["interrupted"]
    assert not outlived


def test_a_killed_world_ends_the_run_with_status_1_the_results_so_far_and_nothing_left(
    spawn, tmp_path
):
    before = shm_files()
    proc = slow_crossing(spawn, tmp_path, 20)
    kids = wait_for_children(proc, 3)
    world = child_running(proc, "stig_signal_world")
    clock(proc, 2.0)
    os.kill(world, signal.SIGKILL)
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 1, err
    assert "error: the world process exited with status -9 before reporting a result" in err
    assert "Traceback" not in err
    run = results(tmp_path)
    assert (
        run["failure"].startswith("the world process")
        and not run["completed"]
        and run["ticks"] >= 2 * 30 - 30
    )
    assert not any(alive(pid) for pid in kids)
    assert stale_shm(before) == set()
    assert _lock_is_free(proc.ros_domain)


def _lock_is_free(domain: int) -> bool:
    from stig_interfaces_py.runtime.graph_lock import DomainBusy, take_domain_lock

    try:
        take_domain_lock(domain).close()
    except DomainBusy:
        return False
    return True


def test_a_drone_host_killed_mid_mission_loses_its_drones_and_the_mission_still_ends(
    spawn, tmp_path, small_mission
):
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "2")
    kids = wait_for_children(proc, 3)  # the world and the fire, the supervisor and host 0, host 1
    victim = child_running(proc, "--drones 5-9")
    clock(proc, 10.0)  # in the firefighting phase
    os.kill(victim, signal.SIGKILL)
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 0, err
    run = results(tmp_path)
    assert run["lost_drones"] == [5, 6, 7, 8, 9]
    assert run["completed"] and run["landed"] == 5 and run["phases"][-1]["phase"] == "landed"
    assert not any(alive(pid) for pid in kids)


def test_a_dead_supervisor_ends_the_run_with_the_results_so_far_and_status_1(
    spawn, tmp_path, small_mission
):
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "2")
    kids = wait_for_children(proc, 3)
    supervisor = child_running(proc, "--parts supervisor,host")  # and drones 0-4
    clock(proc, 5.0)
    os.kill(supervisor, signal.SIGKILL)
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 1, err
    assert "error: the supervisor process exited with status -9 before reporting a result" in err
    assert "Traceback" not in err
    run = results(tmp_path)
    assert (
        not run["completed"]
        and run["ticks"] > 0
        and run["failure"].startswith("the supervisor process")
    )
    assert not any(alive(pid) for pid in kids)


def foreign_messages(stop: threading.Event, ros_context, freq: float, drones: int) -> None:
    """Publishes, until `stop`, on every lockstep topic messages that the graph
    must reject or ignore: malformed, non-finite, for other ticks, and poses
    no drone can reach in a tick; each kind about 20 times a second (a flood
    faster than a reader's callbacks would push its own messages out)."""
    import rclpy
    from sensor_msgs.msg import Image, PointCloud2
    from std_msgs.msg import Float64MultiArray

    from stig_interfaces_py.model.records import COMMAND, REPORT
    from stig_interfaces_py.wire.clouds import POSE_POINT, cloud_message, drops_message
    from stig_interfaces_py.wire.images import encode_stencil
    from stig_interfaces_py.wire.stamps import tick_nanoseconds, tick_stamp
    from stig_interfaces_py.wire.tables import command_message, table_message

    node = rclpy.create_node("intruder", context=ros_context)
    signal_pub = node.create_publisher(Image, topics.drone_topic(0, topics.SIGNAL), qos.LOCKSTEP)
    poses_pub = node.create_publisher(PointCloud2, topics.DRONE_POSES, qos.LOCKSTEP)
    reports_pub = node.create_publisher(Float64MultiArray, topics.DRONE_REPORTS, qos.LOCKSTEP)
    command_pub = node.create_publisher(Float64MultiArray, topics.MISSION_COMMAND, qos.LOCKSTEP)
    drops_pub = node.create_publisher(PointCloud2, topics.FIRE_WATER_DROPS, qos.LOCKSTEP)
    far = np.zeros(1, dtype=POSE_POINT)
    far["x"], far["y"], far["z"] = 1.0e3, -1.0e3, 10.0
    report, command = np.zeros(1, dtype=REPORT), np.zeros(1, dtype=COMMAND)
    report["tick"] = command["tick"] = 10**6  # far ahead
    nan_report = report.copy()
    nan_report["x"] = np.nan
    try:
        k = 0
        while not stop.is_set():
            k += 1
            for tick in (k, 10**6):
                signal_pub.publish(
                    encode_stencil(np.full((3, 3), np.nan), tick_nanoseconds(tick, freq))
                )
                signal_pub.publish(encode_stencil(np.ones((3, 3)), tick_nanoseconds(10**6, freq)))
                signal_pub.publish(b"\x00\x01\x00\x00garbage")
                poses_pub.publish(cloud_message(far, tick_stamp(tick, freq)))
                reports_pub.publish(table_message(report))
                reports_pub.publish(table_message(nan_report))
                command_pub.publish(command_message(command, np.zeros(drones)))
                drops_pub.publish(
                    drops_message(np.array([[np.nan, 1.0, 1.0]]), tick_stamp(tick, freq))
                )
                drops_pub.publish(
                    drops_message(np.array([[1.0, 1.0, 1.0]]), tick_stamp(10**6, freq))
                )
                time.sleep(0.025)
    finally:
        node.destroy_node()


def test_foreign_messages_on_the_lockstep_topics_change_nothing(
    spawn, tmp_path, small_mission, ros_context
):
    stop = threading.Event()
    config = load_config(str(small_mission))
    intruder = threading.Thread(
        target=foreign_messages, args=(stop, ros_context, config["freq"], config["drones"])
    )
    intruder.start()
    try:
        # Unsigned, so the messages reach the checks behind the signature's
        # (which a holder of the key meets too); test_signing attacks the signed graph.
        proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "2", "--unsigned")
        out, err = proc.communicate(timeout=BOUND_S)
    finally:
        stop.set()
        intruder.join()
    assert proc.returncode == 0, err
    run, reference = results(tmp_path), run_inprocess(config)
    for key in (*RUN_KEYS, "phases", "water_drops", "per_drone"):
        assert run[key] == reference[key], key
    assert run["rejected"] > 0 and run["supervisor_rejected"] > 0
    # Its writers are seen and named: a well-formed message of theirs could not be told from the
    # graph's own.
    assert run["foreign_writers"] == ["/intruder"] and run["supervisor_foreign_writers"] == [
        "/intruder"
    ]


# ---- signals, start-up and refusals
# -------------------------------------------------------------------------


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_every_process_and_keeps_the_results_so_far(spawn, tmp_path, sig, status):
    proc = spawn(tmp_path, "-n", "10", "--processes", "2", "--max-sim-time", "60", "--real-time")
    kids = wait_for_children(proc, 3)  # the world and the fire, the supervisor and host 0, host 1
    clock(proc, 1.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == status, err
    run = results(tmp_path)
    assert run["interrupted"] and not run["completed"]
    assert 0 < run["ticks"] < 60 * 30
    assert (
        run["phases"][0]["phase"] == "initialisation" and "fire_extinguished" in run
    )  # the mission's so far
    assert "Traceback" not in err
    assert not any(alive(pid) for pid in kids)


def test_a_signal_during_start_up_still_writes_results_and_stops_every_process(spawn, tmp_path):
    proc = spawn(tmp_path, "-n", "10", "--processes", "2")
    kids = wait_for_children(proc, 3)
    proc.send_signal(signal.SIGINT)  # the children are importing: before the first tick
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    run = results(tmp_path)
    assert run["interrupted"] and not run["completed"]
    assert not any(alive(pid) for pid in kids)


def test_a_second_graph_on_the_same_domain_is_refused_before_it_starts(spawn, tmp_path):
    first = spawn(
        tmp_path / "first", "-n", "4", "--processes", "1", "--max-sim-time", "60", "--real-time"
    )
    wait_for_children(first, 2)  # it holds the domain's lock before it starts any child
    second = spawn(tmp_path / "second", "-n", "4")
    out, err = second.communicate(timeout=BOUND_S)
    assert second.returncode == 2
    assert err.strip().splitlines() == [
        f"spawn_swarm.py: error: another graph is running on ROS_DOMAIN_ID={first.ros_domain} "
        f"on this machine (it holds {lock_path(first.ros_domain)}); stop it, or give this run "
        "its own ROS_DOMAIN_ID"
    ]
    assert not (tmp_path / "second").exists()
    first.send_signal(signal.SIGINT)
    first.communicate(timeout=BOUND_S)
    assert first.returncode == 130


def test_an_output_folder_that_cannot_be_written_is_refused_before_any_process_starts(
    spawn, tmp_path
):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    proc = spawn(blocker / "run", "-n", "4")
    out, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 2 and err.strip().splitlines() == [
        f"spawn_swarm.py: error: cannot write to output folder {blocker / 'run'}: Not a directory"
    ]
    assert _lock_is_free(proc.ros_domain)  # it let the domain go
