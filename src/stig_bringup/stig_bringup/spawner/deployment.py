"""How a graph spreads over a machine: which host process runs which
drones, which CPUs each process keeps to, and the environment its processes
get. Shared by the spawner and the launch file; no plotting or study imports."""

import os

from stig_interfaces_py.runtime import fastdds
from stig_interfaces_py.runtime.process import PARENT_VARIABLE


def split_drones(n: int, processes: int) -> list[range]:
    """Contiguous, near-equal ranges of drone ids, one per host process."""
    bounds = [round(k * n / processes) for k in range(processes + 1)]
    return [range(a, b) for a, b in zip(bounds, bounds[1:])]


def host_ranges(n: int, processes: int, elsewhere: range = range(0)) -> list[range]:
    """The drone ranges of this machine's host processes: the drones not in
    `elsewhere` (hosted on another machine) in `processes` near-equal parts,
    a part that would span `elsewhere` split in two."""
    local = [i for i in range(n) if i not in elsewhere]
    ranges = []
    for part in split_drones(len(local), processes):
        ids = local[part.start : part.stop]
        first = 0
        for k in range(1, len(ids) + 1):
            if k == len(ids) or ids[k] != ids[k - 1] + 1:
                ranges.append(range(ids[first], ids[k - 1] + 1))
                first = k
    return ranges


# Drones a host process takes before the graph gets another (docs/performance.md).
DRONES_PER_HOST = 200


def default_processes(n: int) -> int:
    """One host per DRONES_PER_HOST drones, and no more than the CPUs or 4.

    Each host computes its drones' field and publishes their signals, so
    the hosts carry most of a tick and the world little: a host a CPU
    (crossing_scaled at N = 300 to 3000 on 2 cores 1.2-1.7x as fast with
    two hosts as with one), but at N = 100 one host beats two, which only
    add a hop and a process to wait for."""
    return max(1, min(4, len(os.sched_getaffinity(0)), -(-n // DRONES_PER_HOST)))


def cpu_split(hosts: int) -> tuple[set[int], set[int]] | None:
    """(the world's and the fire's CPU, everyone else's) out of the CPUs
    this process may use, or None if `hosts` host processes leave no CPU
    over (then none keeps to any). The world's part of a tick is short, and
    on a CPU that no drone host preempts it comes at once: on 2 cores the
    100-drone crossing ran 1.2x and the mission 1.4x as fast with one host
    and the world on a CPU of its own as with two hosts and no CPU kept
    (docs/performance.md). On the mission the fire joins the world (in its
    process) and the supervisor the hosts (in the first host's process),
    which balances a tick's CPU between the two sets."""
    cpus = sorted(os.sched_getaffinity(0))
    return ({cpus[-1]}, set(cpus[:-1])) if len(cpus) > hosts else None


# The world's process, which on the mission also runs the fire.
LOCKSTEP_CPU_CHILDREN = ("world",)


def child_cpus(name: str, hosts: int) -> set[int] | None:
    """The CPUs the spawner's child `name` keeps to (cpu_split), or None for all."""
    split = cpu_split(hosts)
    if split is None:
        return None
    return split[0] if name in LOCKSTEP_CPU_CHILDREN else split[1]


def graph_environment() -> dict:
    """What every process of a graph adds to the environment, unless the user
    set it: loopback unless the user chose another discovery range, and the
    Fast DDS profile for that range."""
    localhost = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST") == "LOCALHOST"
    return {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "FASTRTPS_DEFAULT_PROFILES_FILE": str(
            fastdds.LOCALHOST_PROFILE if localhost else fastdds.PROFILE
        ),
    }


def child_environment() -> dict:
    """A spawner's child's environment: the graph's, unbuffered, the spawner's pid to die with."""
    return {
        **graph_environment(),
        **os.environ,
        "PYTHONUNBUFFERED": "1",
        PARENT_VARIABLE: str(os.getpid()),
    }
