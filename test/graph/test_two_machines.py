"""Drone hosts on a second machine: two Linux network namespaces joined by a
veth pair that this test makes, one for the spawner's graph and one for a
drone host started by hand, as a user would on another machine. Shared
memory is off (Fast DDS over UDP only), traffic stays on the pair's own
addresses, and the run must equal the in-process engine's. Skipped where
namespaces cannot be made (it needs root and `ip`)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid

import pytest

from scripts_run import SPAWN
from stig_bringup.engine.inprocess import run_inprocess
from stig_interfaces_py.model.config import load_config
from stig_interfaces_py.runtime.signing import write_key

ADDRESSES = ("10.231.77.1", "10.231.77.2")  # only inside the two namespaces
BOUND_S = 300.0  # fails a run that hangs; a healthy one ends long before


def ip(*args: str) -> str:
    return subprocess.run(["ip", *args], check=True, capture_output=True, text=True).stdout


@pytest.fixture
def machines():
    """Two namespaces ("machines") a and b, a veth pair between them; removed at teardown."""
    if shutil.which("ip") is None or os.geteuid() != 0:
        pytest.skip("needs root and iproute2's `ip` to make network namespaces")
    tag = uuid.uuid4().hex[:6]
    names = (f"stig_a_{tag}", f"stig_b_{tag}")
    veth = (f"sva{tag}", f"svb{tag}")
    made = []
    try:
        for name in names:
            try:
                ip("netns", "add", name)
            except subprocess.CalledProcessError as err:
                pytest.skip(f"cannot make a network namespace here: {err.stderr.strip()}")
            made.append(name)
        ip(
            "link",
            "add",
            veth[0],
            "netns",
            names[0],
            "type",
            "veth",
            "peer",
            veth[1],
            "netns",
            names[1],
        )
        for name, end, address in zip(names, veth, ADDRESSES):
            ip("-n", name, "link", "set", "lo", "up")
            ip("-n", name, "addr", "add", f"{address}/24", "dev", end)
            ip("-n", name, "link", "set", end, "up")
        # Fast DDS takes the interfaces that are up when a participant starts:
        # wait until both ends have carrier.
        deadline = time.monotonic() + BOUND_S
        while not all(
            "state UP" in ip("-n", name, "-o", "link", "show", "dev", end)
            for name, end in zip(names, veth)
        ):
            assert time.monotonic() < deadline, "the veth pair never came up"
            time.sleep(0.05)
        yield names
    finally:
        for name in made:
            subprocess.run(["ip", "netns", "del", name], capture_output=True)


def machine_environment(domain: int) -> dict:
    """Discovery over the namespace's subnet (multicast on the veth pair), with
    UDP only: no shared memory between the two "machines"."""
    return dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
        FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
    )


def test_a_host_on_a_second_machine_joins_the_graph_and_the_run_equals_the_inprocess_one(
    machines, reaped, ros_domain, tmp_path
):
    scenario = tmp_path / "crossing.yaml"
    scenario.write_text("scenario: crossing\ndrones: 6\nspeed: 10.0\nmax_sim_time: 40.0\n")
    output = tmp_path / "run"
    # One key for both machines, the second's a copy (as docs/deployment.md says).
    key, copy = tmp_path / "lockstep.key", tmp_path / "second" / "lockstep.key"
    write_key(key)
    copy.parent.mkdir()
    shutil.copy(key, copy)

    def start(machine, *cmd):
        return reaped(
            ["ip", "netns", "exec", machine, sys.executable, *cmd], machine_environment(ros_domain)
        )

    graph = start(
        machines[0],
        str(SPAWN),
        "--scenario",
        str(scenario),
        "--remote-drones",
        "3-5",
        "--processes",
        "1",
        "--output",
        str(output),
        "--key-file",
        str(key),
    )
    remote = start(
        machines[1],
        "-m",
        "stig_swarm_drone.host",
        "--config",
        str(scenario),
        "--drones",
        "3-5",
        "--key-file",
        str(copy),
    )
    out, err = graph.communicate(timeout=BOUND_S)
    assert graph.returncode == 0, err
    assert "drones 3-5 wait for their host on another machine" in err
    remote.send_signal(signal.SIGTERM)  # a host runs until it is stopped
    remote_out, remote_err = remote.communicate(timeout=BOUND_S)
    run = json.loads((output / "results.json").read_text())
    reference = run_inprocess(load_config(str(scenario)))
    assert run["completed"] and run["landed"] == 6 and run["lost_drones"] == []
    for key in ("collisions", "mission_duration_s", "trajectory_digest"):
        assert run[key] == reference[key], key
    assert run["resends"] == 0 and run["processes"] == 1
    remote_result = json.loads(remote_out.strip().splitlines()[-1])["result"]
    assert remote_result["drones"] == "3-5" and remote_result["dropped"] == [], remote_err
    # Its shard computed its drones' field: the world sends no signal.
    assert 0 < remote_result["field_ticks"] <= run["ticks"]
    assert remote_result["field_rejected"] == 0
    assert set(run["rejected_by_reason"].values()) == {0}
