"""The whole graph as a user starts it: scripts/spawn_swarm.py with separate
world, drone host, and (on the mission) supervisor and fire processes. Every
process started here is reaped, also when a test fails."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_mission import SMALL

from stig_mission.inprocess import run_inprocess
from stig_mission.scenario import load_config
from stig_mission.spawner import split_drones

ROS_DOMAIN = 72
SPAWN = Path(__file__).resolve().parents[1] / "scripts" / "spawn_swarm.py"
RUN_KEYS = ("collisions", "mission_duration_s", "trajectory_digest")


def environment():
    return dict(os.environ, ROS_DOMAIN_ID=str(ROS_DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def start(output: Path, *args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(SPAWN), "--output", str(output), *args], env=environment(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture
def spawn():
    """Starts spawn_swarm.py; kills whatever is left of it at teardown."""
    started = []

    def _start(output, *args):
        proc = start(output, *args)
        started.append(proc)
        return proc

    try:
        yield _start
    finally:
        for proc in started:
            if proc.poll() is None:
                proc.kill()
            proc.communicate()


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


def child_running(proc, text: str, timeout_s=30.0) -> int:
    """The pid of the child whose command line contains `text`, once it has
    one (a child just forked still shows the spawner's command line)."""
    deadline = time.monotonic() + timeout_s
    while True:
        for pid in children(proc.pid):
            try:
                if text in cmdline(pid):
                    return pid
            except FileNotFoundError:
                pass
        assert time.monotonic() < deadline and proc.poll() is None, f"no child runs {text!r}"
        time.sleep(0.1)


def wait_for_children(proc, count, timeout_s=30.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while len(kids := children(proc.pid)) < count:
        if proc.poll() is not None:
            pytest.fail(f"spawn_swarm.py exited with status {proc.returncode}: {proc.communicate()[1]}")
        assert time.monotonic() < deadline, "children did not start"
        time.sleep(0.1)
    return kids


def test_process_split_changes_nothing_and_matches_the_inprocess_engine(spawn, tmp_path):
    args = ("--scenario", "crossing", "-n", "12", "--speed", "10", "--freq", "30", "--max-sim-time", "40")
    runs = {}
    for name, extra in (("p1", ("--processes", "1")), ("p4", ("--processes", "4")), ("inprocess", ("--engine", "inprocess"))):
        proc = spawn(tmp_path / name, *args, *extra)
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        runs[name] = results(tmp_path / name)
    assert runs["p1"]["completed"] and runs["p1"]["processes"] == 1 and runs["p4"]["processes"] == 4
    for key in RUN_KEYS:
        assert runs["p1"][key] == runs["p4"][key] == runs["inprocess"][key], key


def test_a_killed_drone_host_loses_its_drones_and_the_run_still_ends(spawn, tmp_path):
    proc = spawn(tmp_path, "--scenario", "crossing", "-n", "10", "--processes", "2", "--speed", "2", "--max-sim-time",
                 "6", "--real-time")
    kids = wait_for_children(proc, 3)
    victim = child_running(proc, "--drones 5-9")
    time.sleep(2.0)  # mid-run: the run lasts 6 s of wall time
    os.kill(victim, signal.SIGKILL)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    run = results(tmp_path)
    assert run["lost_drones"] == [5, 6, 7, 8, 9]
    assert run["sim_time_s"] == pytest.approx(6.0) and not run["interrupted"]
    assert not any(alive(pid) for pid in kids)


@pytest.fixture(scope="module")
def small_mission(tmp_path_factory):
    path = tmp_path_factory.mktemp("mission") / "small.yaml"
    path.write_text(SMALL)
    return path


def test_the_small_mission_in_processes_reaches_landed_and_matches_the_inprocess_engine(spawn, tmp_path,
                                                                                       small_mission):
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "2")
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err
    run, reference = results(tmp_path), run_inprocess(load_config(str(small_mission)))
    assert run["completed"] and run["fire_extinguished"] and run["phases"][-1]["phase"] == "landed"
    for key in (*RUN_KEYS, "phases", "water_drops", "per_drone", "burning_area_m2"):
        assert run[key] == reference[key], key
    assert "collisions C = " in out and "phases: initialisation 0.0 s, firefighting 3.0 s" in out
    assert (tmp_path / "mission.png").stat().st_size > 0 and not (tmp_path / "snapshots.npz").exists()
    assert {"world.log", "supervisor.log", "fire.log", "host_0.log", "host_1.log"} <= \
        {p.name for p in (tmp_path / "logs").iterdir()}


def test_a_drone_host_killed_mid_mission_loses_its_drones_and_the_mission_still_ends(spawn, tmp_path,
                                                                                    small_mission):
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "2")
    kids = wait_for_children(proc, 5)
    victim = child_running(proc, "--drones 5-9")
    time.sleep(3.0)  # the mission lasts about 10 s of wall time
    os.kill(victim, signal.SIGKILL)
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err
    run = results(tmp_path)
    assert run["lost_drones"] == [5, 6, 7, 8, 9]
    assert run["completed"] and run["landed"] == 5 and run["phases"][-1]["phase"] == "landed"
    assert not any(alive(pid) for pid in kids)


def test_a_dead_supervisor_ends_the_run_with_the_results_so_far_and_status_1(spawn, tmp_path, small_mission):
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--processes", "1")
    kids = wait_for_children(proc, 4)
    supervisor = child_running(proc, "stig_mission.supervisor_node")
    time.sleep(3.0)
    os.kill(supervisor, signal.SIGKILL)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "error: the supervisor process exited with status -9 before reporting a result" in err
    assert "Traceback" not in err
    run = results(tmp_path)
    assert not run["completed"] and run["ticks"] > 0 and run["failure"].startswith("the supervisor process")
    assert not any(alive(pid) for pid in kids)


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_every_process_and_keeps_the_results_so_far(spawn, tmp_path, sig, status):
    proc = spawn(tmp_path, "-n", "10", "--processes", "2", "--max-sim-time", "60", "--real-time")
    kids = wait_for_children(proc, 5)
    time.sleep(6.0)  # start-up (a few seconds on a cold machine), then a few seconds of the mission
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    run = results(tmp_path)
    assert run["interrupted"] and not run["completed"]
    assert 0 < run["ticks"] < 60 * 30
    assert run["phases"][0]["phase"] == "initialisation" and "fire_extinguished" in run  # the mission's so far
    assert "Traceback" not in err
    assert not any(alive(pid) for pid in kids)


def test_a_signal_during_start_up_still_writes_results_and_stops_every_process(spawn, tmp_path):
    proc = spawn(tmp_path, "-n", "10", "--processes", "2")
    kids = wait_for_children(proc, 5)
    proc.send_signal(signal.SIGINT)  # before the first tick
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    run = results(tmp_path)
    assert run["interrupted"] and not run["completed"]
    assert not any(alive(pid) for pid in kids)


def test_a_second_graph_on_the_same_domain_is_refused_before_it_starts(spawn, tmp_path):
    first = spawn(tmp_path / "first", "-n", "4", "--processes", "1", "--max-sim-time", "60", "--real-time")
    wait_for_children(first, 4)
    time.sleep(3.0)  # the first graph's world is up
    second = spawn(tmp_path / "second", "-n", "4")
    out, err = second.communicate(timeout=60)
    assert second.returncode == 2
    assert err.strip().splitlines() == [f"spawn_swarm.py: error: another graph is running on ROS_DOMAIN_ID={ROS_DOMAIN} "
                                        "(a /clock publisher was found); stop it, or give this run its own "
                                        "ROS_DOMAIN_ID"]
    assert not (tmp_path / "second").exists()
    first.send_signal(signal.SIGINT)
    first.communicate(timeout=60)
    assert first.returncode == 130


def test_the_graph_shows_plain_ros_topics_and_one_node_per_drone(spawn, tmp_path, ros_context):
    """What `ros2 topic list -t` and `ros2 node list` would show, seen by a probe node."""
    import rclpy

    proc = spawn(tmp_path, "-n", "5", "--processes", "2", "--max-sim-time", "30", "--real-time")
    probe = rclpy.create_node("graph_probe", context=ros_context)
    try:
        expected = {"/clock": "rosgraph_msgs/msg/Clock", "/world/metrics": "diagnostic_msgs/msg/DiagnosticStatus",
                    "/mission/phase": "diagnostic_msgs/msg/DiagnosticArray",
                    "/fire/temperature": "sensor_msgs/msg/Image", "/fire/status": "diagnostic_msgs/msg/DiagnosticStatus",
                    "/fire/water_drops": "sensor_msgs/msg/PointCloud2", "/drone_poses": "sensor_msgs/msg/PointCloud2"}
        for i in range(5):
            expected[f"/drone_{i:03d}/signal"] = "sensor_msgs/msg/Image"
            expected[f"/drone_{i:03d}/report"] = "std_msgs/msg/Float64MultiArray"
            expected[f"/drone_{i:03d}/command"] = "std_msgs/msg/Float64MultiArray"
        expected_nodes = ({"/world", "/supervisor", "/fire"} | {f"/drone_{i:03d}/drone" for i in range(5)}
                          | {f"/drone_host_{ids[0]:03d}_{ids[-1]:03d}" for ids in split_drones(5, 2)})
        deadline = time.monotonic() + 30.0
        while True:
            topics = dict(probe.get_topic_names_and_types())
            nodes = {f"{ns.rstrip('/')}/{name}" for name, ns in probe.get_node_names_and_namespaces()}
            if all(t in topics for t in expected) and expected_nodes <= nodes:
                break
            assert time.monotonic() < deadline and proc.poll() is None, f"graph incomplete: {sorted(topics)} {nodes}"
            time.sleep(0.2)
        assert {t: topics[t] for t in expected} == {t: [kind] for t, kind in expected.items()}
    finally:
        probe.destroy_node()
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)


def test_the_world_gets_a_cpu_of_its_own_when_there_are_two(monkeypatch):
    from stig_mission.spawner import cpu_split

    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0, 2, 5})
    assert cpu_split() == ({5}, {0, 2})
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {3})
    assert cpu_split() is None


def test_the_world_and_the_supervisor_share_a_cpu_apart_from_the_drone_hosts(spawn, tmp_path, small_mission):
    """In a real mission the world's and the supervisor's processes are
    pinned to one CPU, and the drone hosts and the fire to the others."""
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("needs two CPUs")
    proc = spawn(tmp_path, "--scenario", str(small_mission), "--real-time")
    try:
        pids = {name: child_running(proc, module) for name, module in (
            ("world", "stig_signal_world"), ("supervisor", "stig_mission.supervisor_node"),
            ("fire", "stig_fire_sim"), ("host", "stig_swarm_drone.host"))}
        deadline = time.monotonic() + 30.0  # each pins itself once set up
        while True:
            cpus = {name: os.sched_getaffinity(pid) for name, pid in pids.items()}
            if (len(cpus["world"]) == 1 and cpus["supervisor"] == cpus["world"]
                    and not cpus["world"] & (cpus["host"] | cpus["fire"])):
                break
            assert time.monotonic() < deadline, f"not pinned apart: {cpus}"
            time.sleep(0.1)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)  # past that, the spawn fixture kills it
