"""How the spawner places a graph on a machine (which CPUs, which Fast DDS
profile, how many hosts) and writes its results."""

import json
import os
import xml.etree.ElementTree as ElementTree

import pytest

from stig_bringup.spawner.deployment import host_ranges
from stig_bringup.spawner.outputs import write_results


def test_the_world_gets_a_cpu_of_its_own_when_the_hosts_leave_one(monkeypatch):
    from stig_bringup.spawner.deployment import child_cpus, cpu_split

    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0, 2, 5})
    assert cpu_split(1) == cpu_split(2) == ({5}, {0, 2})
    assert child_cpus("world", 2) == {5} and child_cpus("host_1", 2) == {0, 2}
    assert child_cpus("supervisor", 2) == {0, 2}  # with the first host, in its process
    assert cpu_split(3) is None and child_cpus("world", 3) is None
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {3})
    assert cpu_split(1) is None


def test_a_graph_on_one_machine_gets_shared_memory_ports_larger_than_fast_ddss(monkeypatch):
    """The LOCALHOST range (the default) gets the profile with larger ports;
    another range Fast DDS's built-in transports; both the same writers."""
    from stig_bringup.spawner.deployment import graph_environment
    from stig_interfaces_py.runtime.fastdds import LOCALHOST_PROFILE, PROFILE

    def profile():
        return graph_environment()["FASTRTPS_DEFAULT_PROFILES_FILE"]

    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    assert profile() == str(LOCALHOST_PROFILE)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    assert profile() == str(LOCALHOST_PROFILE)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    assert profile() == str(PROFILE)

    ns = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    local, plain = (ElementTree.parse(path).getroot() for path in (LOCALHOST_PROFILE, PROFILE))
    assert ElementTree.tostring(local.find("p:data_writer", ns)) == ElementTree.tostring(
        plain.find("p:data_writer", ns)
    )
    assert plain.find("p:participant", ns) is None  # the built-in transports
    assert int(local.find(".//p:port_queue_capacity", ns).text) > 512  # Fast DDS's default


def test_the_default_hosts_are_one_per_200_drones_and_no_more_than_the_cpus(monkeypatch):
    from stig_bringup.spawner.deployment import default_processes

    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0, 1})
    assert [default_processes(n) for n in (10, 100, 200, 201, 3000)] == [1, 1, 1, 2, 2]
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: set(range(8)))
    assert [default_processes(n) for n in (10, 100, 300, 500, 3000)] == [1, 1, 2, 3, 4]
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {3})
    assert default_processes(3000) == 1


def test_results_are_written_whole_or_not_at_all(tmp_path):
    path = tmp_path / "results.json"
    write_results(path, {"collisions": 3})
    with pytest.raises(TypeError):
        write_results(path, {"collisions": object()})  # fails while writing
    assert json.loads(path.read_text()) == {"collisions": 3}
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


@pytest.mark.parametrize(
    "n, processes, elsewhere",
    [
        (10, 2, range(0)),
        (10, 2, range(3, 6)),
        (10, 3, range(0, 4)),
        (6, 1, range(3, 6)),
        (7, 4, range(6, 7)),
    ],
)
def test_this_machines_hosts_take_every_drone_not_hosted_elsewhere_once(n, processes, elsewhere):
    ranges = host_ranges(n, processes, elsewhere)
    hosted = [i for ids in ranges for i in ids]
    assert sorted(hosted) == [i for i in range(n) if i not in elsewhere]
    assert len(hosted) == len(set(hosted)) and all(len(ids) for ids in ranges)
    assert processes <= len(ranges) <= processes + 1  # a part across the gap is split in two
