"""Throughput of both engines and of the fire model, as figures.

    python scripts/benchmark.py [--drones 100 300 1000] [--sim-time 6] [--mission-sim-time 30]
                                [--repeats 3] [--processes P]
                                [--scaling-drones 100 300 1000 3000] [--plot scaling.png]

Runs the crossing scenario at f = 30 Hz for a fixed simulated time with each
engine (each run a fresh spawn_swarm.py process) and prints ticks per second,
real-time factor and peak memory, and the in-process / distributed ratio;
then the same for the first seconds of the 100-drone firefighting mission
(take-off, water, the fight), and that mission through the graph on a 200 m
domain, whose fire field is four times the size, against the 100 m one;
then the scaled crossing (side-by-side crossings of 100 drones each, so
the density stays that of N = 100) at N = 100 to 3000 in both engines,
with startup and peak memory per process and the most the graph can run
there on its transport, drawn in a plot.
It also measures the transport's own ceiling: the same lockstep with no
computation at all, on the same topics and QoS (unsigned), and the CPU time
that costs a tick: the graph's (the world's tick to a field shard in each
host, which hands each of its drones a fixed signal within the process as
the shards do; an answer per host), and the one before the shards (a
signal from the world to every drone), for comparison; from the ceiling and the in-process engine,
the most the graph can run on that transport (graph_bound); and times the
world's kernels and the fire model's step alone.
`--codecs` measures the hand-written codecs instead (performance.codecs);
`--signing` the signed lockstep's cost instead: the crossing through the
graph signed and `--unsigned` at each N of --drones, interleaved, and what
signing and checking one message costs.

The runs behind a ratio (the crossings, their ceilings and the missions)
are repeated in interleaved rounds, and each row is its fastest run, with
its slowest beside it: a machine of this kind changes speed by 1.5x within
minutes, a slowdown is all such noise can add, and one run of each would
make a ratio of two moments.
"""

import argparse
import json
import math
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from sensor_msgs.msg import PointCloud2
from tqdm import tqdm

from stig_bringup.performance.codecs import measure as measure_codecs
from stig_bringup.views.figure import plt
from stig_bringup.views.render_fire import default_fire
from stig_fire_sim.model import FireModel
from stig_interfaces_py.wire.clouds import POSE_POINT, encode_cloud, encode_field, read_poses
from stig_interfaces_py.wire.images import encode_stencil
from stig_signal_world.collisions import contact_pairs
from stig_signal_world.field import sample_stencil, sample_stencil_numpy


def run(
    scenario: str,
    engine: str,
    drones: int,
    sim_time: float,
    processes: int | None,
    folder: Path,
    domain_m: float | None = None,
    unsigned: bool = False,
) -> dict:
    """A spawn_swarm.py run's results; `domain_m`: another domain size than
    the scenario's (a scenario file beside the run)."""
    output = folder / f"{scenario}-{engine}-{drones}-{domain_m or 0:g}m{'-unsigned' * unsigned}"
    if domain_m is not None:
        scenario_file = folder / f"{scenario}-{domain_m:g}m.yaml"
        scenario_file.write_text(
            yaml.safe_dump({**SCENARIO_FILES[scenario], "domain_size": domain_m})
        )
        scenario = str(scenario_file)
    cmd = [
        sys.executable,
        "-m",
        "stig_bringup.spawner",
        "--scenario",
        scenario,
        "-n",
        str(drones),
        "--speed",
        "10",
        "--freq",
        "30",
        "--max-sim-time",
        str(sim_time),
        "--engine",
        engine,
        "--output",
        str(output),
    ]
    if processes and engine == "ros":
        cmd += ["--processes", str(processes)]
    if unsigned:
        cmd.append("--unsigned")
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    done = subprocess.run(
        cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"{engine} N={drones} failed: {done.stderr.strip().splitlines()[-1]}")
    return json.loads((output / "results.json").read_text())


# What a scenario file holds to be a shipped scenario (with another domain).
SCENARIO_FILES = {
    "firefighting": {"scenario": "firefighting"},
    "crossing_scaled": {"scenario": "crossing", "crossing": {"disc_drones": 100}},
}


def scaled_domain(drones: int) -> float | None:
    """The domain the scaled crossing needs for `drones` (its discs 100 m
    apart in a square), if its own 600 m is too small."""
    side = math.ceil(math.sqrt(math.ceil(drones / 100)))
    return 100.0 * side if side > 6 else None


def echo_host(ids: range, shard: bool) -> None:
    """Drone-like nodes whose host answers with fixed poses once each of
    them has a signal; with `shard`, and a shard-like node that gives each
    of them a fixed signal within the process whenever the world's tick
    comes (through DDS to a topic that something outside the process
    subscribes to), as the graph's shards do."""
    import rclpy
    from sensor_msgs.msg import Image

    from stig_interfaces_py.runtime.process import LEAN_NODE, node_process
    from stig_interfaces_py.runtime.publishing import InProcessWriters
    from stig_interfaces_py.wire import qos, topics

    poses = np.zeros(len(ids), dtype=POSE_POINT)
    poses["drone"] = ids
    answer = encode_cloud(poses, 0)  # as a drone host sends it
    signalled = set()  # the rows with a signal this tick
    with node_process() as process:
        host = process.add(rclpy.create_node(topics.host_node_name(ids[0], ids[-1]), **LEAN_NODE))
        publisher = host.create_publisher(PointCloud2, topics.DRONE_POSES, qos.LOCKSTEP)

        def answer_if_all() -> None:
            if len(signalled) == len(ids):
                signalled.clear()
                publisher.publish(answer)

        def on_signal(row) -> None:
            signalled.add(row)
            answer_if_all()

        for row, i in enumerate(ids):
            node = process.add(
                rclpy.create_node("drone", namespace=topics.drone_namespace(i), **LEAN_NODE)
            )
            node.create_subscription(
                Image, topics.SIGNAL, lambda _raw, row=row: on_signal(row), qos.LOCKSTEP, raw=True
            )
        if shard:
            node = process.add(
                rclpy.create_node(topics.field_shard_name(ids[0], ids[-1]), **LEAN_NODE)
            )
            signals = InProcessWriters(
                node, Image, [topics.drone_topic(i, topics.SIGNAL) for i in ids], qos.LOCKSTEP
            )
            signal = encode_stencil(np.ones((3, 3)), 0)

            def on_field(_raw):  # as a shard and its host: one hand-over a tick
                outside = signals.outside
                for row in np.flatnonzero(outside).tolist():
                    signals.writers[row](signal)
                signalled.update(np.flatnonzero(~outside).tolist())
                answer_if_all()

            node.create_subscription(
                PointCloud2, topics.LOCKSTEP_FIELD, on_field, qos.LOCKSTEP, raw=True
            )
        process.spin()


def cpu_seconds(pid: int) -> float:
    """User and system CPU time of a process so far, all its threads."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _in_graph_environment() -> None:
    """This process and its children get the graph's environment (loopback,
    the Fast DDS profile) unless the user set it."""
    from stig_bringup.spawner.deployment import graph_environment

    for name, value in graph_environment().items():
        os.environ.setdefault(name, value)


def _echo_hosts(drones: int, processes: int, shards: bool) -> list:
    """The echo hosts' processes, started (spawned: a fresh interpreter each)."""
    from stig_bringup.spawner.deployment import split_drones

    _in_graph_environment()
    spawn = multiprocessing.get_context("spawn")
    hosts = [
        spawn.Process(target=echo_host, args=(ids, shards))
        for ids in split_drones(drones, processes)
    ]
    for host in hosts:
        host.start()
    return hosts


class _CeilingWorld:
    """The transport ceiling's world: the tick to the shards (or, without
    them, a signal to every drone), then it waits for every answer, asking
    again as the world does (best effort)."""

    RESEND_S = 0.25

    def __init__(self, context, drones: int, shards: bool):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from sensor_msgs.msg import Image

        from stig_interfaces_py.runtime.publishing import raw_writer
        from stig_interfaces_py.wire import qos, topics

        self.node = rclpy.create_node("world", context=context)
        self.executor = EventsExecutor(context=context)
        self.executor.add_node(self.node)
        self.answered = np.zeros(drones, dtype=bool)
        self.node.create_subscription(
            PointCloud2, topics.DRONE_POSES, self._on_poses, qos.lockstep_gather(drones), raw=True
        )
        if shards:  # as the world writes: every drone's pose, one message
            topics_messages = [
                (
                    PointCloud2,
                    topics.LOCKSTEP_FIELD,
                    encode_field(
                        np.arange(drones),
                        np.zeros((drones, 2)),
                        np.ones(drones, dtype=bool),
                        np.ones(drones, dtype=bool),
                        10.0,
                        0,
                    ),
                )
            ]
        else:
            signal = encode_stencil(np.ones((3, 3)), 0)
            topics_messages = [
                (Image, topics.drone_topic(i, topics.SIGNAL), signal) for i in range(drones)
            ]
        self.publishers = [
            self.node.create_publisher(kind, topic, qos.LOCKSTEP)
            for kind, topic, _ in topics_messages
        ]
        self.writes = [
            (raw_writer(publisher), message)
            for publisher, (_, _, message) in zip(self.publishers, topics_messages, strict=True)
        ]

    def _on_poses(self, msg):
        self.answered[read_poses(msg, len(self.answered), 1e3)[1]] = True

    def warm_up(self, hosts: list) -> None:
        """Until every host has answered once: the first messages after
        discovery can be lost, so it asks again until they come. A host
        takes as long as making its nodes takes (minutes at N = 10000), but
        must not end."""
        while not self.answered.all():
            ended = [host.exitcode for host in hosts if not host.is_alive()]
            if ended:
                raise RuntimeError(f"an echo host ended before answering (exit code {ended[0]})")
            self._ask()
            asked = time.monotonic()
            while not self.answered.all() and time.monotonic() - asked < self.RESEND_S:
                self.executor.spin_once(timeout_sec=0.05)

    def _ask(self) -> None:
        for write, message in self.writes:
            write(message)

    def tick(self) -> None:
        self.answered[:] = False
        self._ask()
        asked = resent = time.monotonic()
        while not self.answered.all():
            now = time.monotonic()
            if now - asked > 5.0:
                raise RuntimeError("an echo host stopped answering")
            if now - resent > self.RESEND_S:
                resent = now
                self._ask()
            self.executor.spin_once(timeout_sec=0.05)

    def destroy(self) -> None:
        self.node.destroy_node()
        self.executor.shutdown()


def transport_ceiling(
    drones: int, processes: int, shards: bool = True, seconds: float = 4.0
) -> tuple[float, float]:
    """Lockstep ticks per second with no computation on either side, and the
    CPU time a tick costs (ms, this process and the echo hosts together);
    with `shards` as the graph is, else as it was before them."""
    import rclpy

    hosts = _echo_hosts(drones, processes, shards)
    context = rclpy.Context()
    rclpy.init(context=context)
    world = None
    try:
        world = _CeilingWorld(context, drones, shards)
        world.warm_up(hosts)
        pids = [os.getpid()] + [host.pid for host in hosts]
        cpu_before = sum(map(cpu_seconds, pids))
        ticks, started = 0, time.perf_counter()
        while time.perf_counter() - started < seconds:
            world.tick()
            ticks += 1
        rate = ticks / (time.perf_counter() - started)
        return rate, (sum(map(cpu_seconds, pids)) - cpu_before) / ticks * 1e3
    finally:
        for host in hosts:
            host.terminate()
            host.join()
        if world is not None:
            world.destroy()
        rclpy.try_shutdown(context=context)


def graph_bound(
    ceiling_rate: float, ceiling_cpu_ms: float, in_process_rate: float, hosts: int, cpus: int
) -> float:
    """The most ticks a second the graph can run on this transport: a tick
    costs it at least the ceiling's messaging and the in-process engine's
    computation, that shared out over the hosts (its wall time) and both
    over the CPUs (their CPU time). Optimistic: the world's serial work and
    the hosts' handling of each signal count for nothing."""
    wall_s = 1.0 / ceiling_rate + 1.0 / (in_process_rate * hosts)
    cpu_s = (ceiling_cpu_ms * 1e-3 + 1.0 / in_process_rate) / cpus
    return 1.0 / max(wall_s, cpu_s)


def mean_seconds(call, repeats: int) -> float:
    started = time.perf_counter()
    for _ in range(repeats):
        call()
    return (time.perf_counter() - started) / repeats


def in_host_signal_cost(drones: int = 500, ticks: int = 100) -> str:
    """What a signal published through DDS within a host costs, CPU
    microseconds: a shard-like node publishes each of `drones` drone nodes
    of the same process a signal, and the executor dispatches it. The
    graph's shards hand their signals over in the process instead (a call),
    unless something outside the process subscribes to the drone's topic."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import Image

    from stig_interfaces_py.runtime.process import LEAN_NODE
    from stig_interfaces_py.runtime.publishing import raw_writer
    from stig_interfaces_py.wire import qos, topics

    _in_graph_environment()
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = EventsExecutor(context=context)
    try:
        received = [0]

        def on_signal(_raw):
            received[0] += 1

        for i in range(drones):
            node = rclpy.create_node(
                "drone", namespace=topics.drone_namespace(i), context=context, **LEAN_NODE
            )
            node.create_subscription(Image, topics.SIGNAL, on_signal, qos.LOCKSTEP, raw=True)
            executor.add_node(node)
        shard = rclpy.create_node("field_shard", context=context, **LEAN_NODE)
        executor.add_node(shard)
        publishers = [
            shard.create_publisher(Image, topics.drone_topic(i, topics.SIGNAL), qos.LOCKSTEP)
            for i in range(drones)
        ]
        writers = [raw_writer(publisher) for publisher in publishers]
        signal = encode_stencil(np.ones((3, 3)), 0)
        deadline = time.monotonic() + 60.0
        while not all(publisher.get_subscription_count() for publisher in publishers):
            if time.monotonic() > deadline:
                raise RuntimeError("the drones' readers did not match within 60 s")
            executor.spin_once(timeout_sec=0.01)

        def tick() -> None:
            received[0] = 0
            for write in writers:
                write(signal)
            deadline = time.monotonic() + 10.0
            while received[0] < drones:
                if time.monotonic() > deadline:
                    raise RuntimeError("a signal within the process was lost")
                executor.spin_once(timeout_sec=0.1)

        best = math.inf
        for _ in range(2):
            started = time.process_time()
            for _ in range(ticks):
                tick()
            best = min(best, (time.process_time() - started) / ticks / drones * 1e6)
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=context)
    return (
        f"a signal within a host through DDS ({drones} drones, publish and the executor's "
        f"dispatch, CPU): {best:.1f} us; the shards hand theirs over in the process instead, "
        "unless something outside it subscribes to the drone's topic"
    )


def core_timings() -> list[str]:
    """The world's two kernels a tick (the field compiled and in numpy, the
    reference it equals bit for bit) and the per-message decoding, timed alone."""
    rng = np.random.default_rng(0)
    lines = []
    for n in (100, 1000, 3000):
        start = rng.uniform(0.0, 100.0, (n, 2))
        end = start + rng.normal(0.0, 0.2, (n, 2))
        repeats = {100: 200, 1000: 10, 3000: 3}[n]
        sample_stencil(start, start, 0.1, 0.1)  # compiled or loaded from numba's cache
        field = mean_seconds(lambda s=start: sample_stencil(s, s, 0.1, 0.1), repeats)
        numpy_field = mean_seconds(lambda s=start: sample_stencil_numpy(s, s, 0.1, 0.1), repeats)
        pairs = mean_seconds(
            lambda s=start, e=end, n=n: contact_pairs(s, e, np.ones(n, dtype=bool), 0.5, 0.34),
            repeats,
        )
        lines.append(
            f"world kernels at N = {n}: field {field * 1e3:.2f} ms (numpy "
            f"{numpy_field * 1e3:.2f} ms, {numpy_field / field:.1f}x), collision pairs "
            f"{pairs * 1e3:.2f} ms a tick"
        )
    return lines


# The paper's base sampling period (30 Hz); below the stability limit, so one
# call is one Euler step.
STEP_S = 1.0 / 30.0
# Let the three fires develop first so the timing covers a burning field.
WARM_UP_S = 60.0


def benchmark_fire_step(repeats: int) -> dict:
    """Mean wall time of ``FireModel.step(1/30 s)`` over ``repeats`` calls on a burning grid.

    Returns dict(ms_per_step=float, grid=(ny, nx), cells=int).
    """
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    model = FireModel(default_fire())
    model.step(WARM_UP_S)
    start = time.perf_counter()
    for _ in range(repeats):
        model.step(STEP_S)
    elapsed = time.perf_counter() - start
    return {
        "ms_per_step": elapsed / repeats * 1e3,
        "grid": (model.ny, model.nx),
        "cells": model.ny * model.nx,
    }


def total_memory(result: dict) -> float:
    """Peak resident memory of every process of the run, added up (MiB)."""
    peak = result["peak_rss_mb"]  # {"world": x, "hosts": [...]} or {"spawner": x}
    return sum(sum(v) if isinstance(v, list) else v for v in peak.values())


def ticks_per_second(result: dict) -> float:
    return result["ticks"] / result["wall_time_s"]


def fastest(results: list[dict]) -> dict:
    """The fastest of a row's repeated runs, noting the slowest's ticks/s."""
    best = max(results, key=ticks_per_second)
    return {**best, "slowest_ticks_s": min(map(ticks_per_second, results))}


def print_rows(rows) -> dict:
    """Prints one line per row (its fastest run, and its slowest's ticks/s);
    returns ticks per second by (N, engine)."""
    print(
        f"{'N':>5} {'engine':<11} {'procs':>5} {'ticks/s':>9} {'slowest':>9} "
        f"{'x real time':>11} {'peak MiB':>9} {'startup s':>9}"
    )
    rate = {}
    for n, engine, r in rows:
        rate[n, engine] = ticks_per_second(r)
        print(
            f"{n:>5} {engine:<11} {r['processes']:>5} {rate[n, engine]:>9.1f} "
            f"{r['slowest_ticks_s']:>9.1f} {r['real_time_factor']:>11.2f} "
            f"{total_memory(r):>9.0f} {r['startup_s']:>9.2f}"
        )
    return rate


def process_memory(result: dict) -> dict[str, float]:
    """Peak resident memory (MiB) of the run's biggest process of each kind."""
    return {
        kind: max(value) if isinstance(value, list) else value
        for kind, value in result["peak_rss_mb"].items()
    }


def print_scaling(rows, bounds) -> None:
    print(
        f"{'N':>5} {'engine':<11} {'ticks/s':>9} {'x real time':>11} {'startup s':>9}  "
        "peak MiB per process"
    )
    rate = {}
    for n, engine, r in rows:
        rate[n, engine] = ticks_per_second(r)
        memory = ", ".join(f"{kind} {mib:.0f}" for kind, mib in process_memory(r).items())
        print(
            f"{n:>5} {engine:<11} {rate[n, engine]:>9.1f} "
            f"{r['real_time_factor']:>11.2f} {r['startup_s']:>9.2f}  {memory}"
        )
    for n, (bound, ceiling) in bounds.items():
        print(
            f"N = {n}: the graph at {rate[n, 'ros'] / rate[n, 'inprocess']:.0%} of in-process; "
            f"on this transport (its ceiling {ceiling:.1f} ticks/s) it can run at most "
            f"{bound:.1f} ticks/s, {bound / rate[n, 'inprocess']:.0%} of in-process (the graph "
            f"at {rate[n, 'ros'] / bound:.0%} of it)"
        )


def plot_scaling(rows, bounds, path: Path) -> None:
    """Ticks per second, startup and peak memory per process against N, for
    each engine: rows of (N, engine, results); beside the graph's ticks per
    second, the most its transport allows ({N: (bound, ceiling)})."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), dpi=110)
    for engine, style in (("inprocess", "o-"), ("ros", "s-")):
        mine = sorted((n, r) for n, e, r in rows if e == engine)
        if not mine:
            continue
        n = [k for k, _ in mine]
        label = "in process" if engine == "inprocess" else "ROS graph"
        axes[0].plot(n, [r["ticks"] / r["wall_time_s"] for _, r in mine], style, label=label)
        axes[1].plot(n, [r["startup_s"] for _, r in mine], style, label=label)
        kinds = mine[0][1]["peak_rss_mb"].keys()
        for kind in kinds:
            peak = [r["peak_rss_mb"][kind] for _, r in mine]
            axes[2].plot(
                n,
                [max(p) if isinstance(p, list) else p for p in peak],
                style,
                label=f"{label}: {'a host' if kind == 'hosts' else kind}",
            )
    if bounds:
        n = sorted(bounds)
        axes[0].plot(
            n,
            [bounds[k][0] for k in n],
            "s:",
            color="C1",
            mfc="none",
            label="ROS graph: the most its transport allows",
        )
    axes[0].axhline(30.0, color="grey", lw=0.8, ls="--", label="real time at 30 Hz")
    for ax, title, unit in zip(
        axes,
        ("ticks per second", "startup (launch to first tick)", "peak memory per process"),
        ("ticks/s", "s", "MiB"),
        strict=True,
    ):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("drones N")
        ax.set_ylabel(unit)
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Scaled crossing (side-by-side crossings of 100 drones), f = 30 Hz, v = 10 m/s")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drones", type=int, nargs="+", default=[100, 300, 1000])
    parser.add_argument(
        "--sim-time",
        type=float,
        default=6.0,
        help="simulated seconds per crossing run (default 6)",
    )
    parser.add_argument(
        "--mission-sim-time",
        type=float,
        default=30.0,
        help="simulated seconds of each mission run (default 30; 0 skips the mission)",
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="interleaved rounds of the runs behind a ratio; each row is its fastest (default 3)",
    )
    parser.add_argument(
        "--processes", type=int, help="drone host processes for the ros engine (default: auto)"
    )
    parser.add_argument(
        "--scaling-drones",
        type=int,
        nargs="*",
        default=[100, 300, 1000, 3000],
        help="N of the scaled crossing (crossing_scaled: crossings of 100 drones side by "
        "side), in both engines; none skips it (default: 100 300 1000 3000)",
    )
    parser.add_argument(
        "--plot",
        type=Path,
        default=Path("scaling.png"),
        help="where to draw the scaled crossing's ticks/s, startup and memory against N "
        "(default: scaling.png)",
    )
    parser.add_argument(
        "--signing",
        action="store_true",
        help="instead: the crossing through the graph signed and unsigned at each N of "
        "--drones (--repeats interleaved rounds), and the cost of one signature",
    )
    parser.add_argument(
        "--codecs",
        action="store_true",
        help="instead: each hand-written codec against rclpy's and rosbags' serialization, "
        "as a share of the graph's tick (--repeats rounds; stig_bringup.performance.codecs)",
    )
    return parser.parse_args(argv)


def _problem(args) -> str | None:
    if (
        any(n <= 0 for n in args.drones + args.scaling_drones)
        or args.sim_time <= 0
        or args.mission_sim_time < 0
        or args.repeats < 1
    ):
        return (
            "--drones, --scaling-drones, --sim-time and --repeats must be > 0, "
            "--mission-sim-time >= 0"
        )
    return None


def _crossings(args, folder: Path, bar) -> tuple[list, dict]:
    """The crossing in both engines and the transport ceilings (with the
    shards, and without), at each N, in interleaved rounds: the rows (each
    its fastest run) and the ceilings, {(N, shards): (ticks/s, ms)}."""
    rows, ceiling = [], {}
    for n in args.drones:
        results, ceilings = {"inprocess": [], "ros": []}, {True: [], False: []}
        for _ in range(args.repeats):
            for engine, of_engine in results.items():
                bar.set_description(f"crossing {engine} N={n}")
                of_engine.append(run("crossing", engine, n, args.sim_time, args.processes, folder))
                bar.update()
            for shards, of_kind in ceilings.items():
                bar.set_description(f"transport ceiling N={n}{'' if shards else ' (no shards)'}")
                of_kind.append(transport_ceiling(n, results["ros"][0]["processes"], shards))
                bar.update()
        rows += [(n, engine, fastest(of_engine)) for engine, of_engine in results.items()]
        ceiling.update({(n, shards): max(of_kind) for shards, of_kind in ceilings.items()})
    return rows, ceiling


def _missions(args, folder: Path, bar) -> list:
    """The mission on the 100 m domain in both engines, then through the
    graph on a 200 m one (a field four times the size), interleaved."""
    if not args.mission_sim_time:
        return []
    missions = {("inprocess", 100.0): [], ("ros", 100.0): [], ("ros", 200.0): []}
    for _ in range(args.repeats):
        for (engine, domain_m), of_kind in missions.items():
            bar.set_description(f"mission {engine} N=100 {domain_m:g} m")
            of_kind.append(
                run(
                    "firefighting",
                    engine,
                    100,
                    args.mission_sim_time,
                    args.processes,
                    folder,
                    None if domain_m == 100.0 else domain_m,
                )
            )
            bar.update()
    return [
        (100, engine if domain_m == 100.0 else "ros 200 m", fastest(of_kind))
        for (engine, domain_m), of_kind in missions.items()
    ]


def _scaling(args, folder: Path, bar) -> tuple[list, dict]:
    """The scaled crossing in both engines at each N, and the most the graph
    can run there on its transport (its ceiling measured after the runs):
    the rows, and {N: (bound ticks/s, ceiling ticks/s)}."""
    scaling, bounds = [], {}
    for n in args.scaling_drones:
        results = {}
        for engine in ("inprocess", "ros"):
            bar.set_description(f"scaled crossing {engine} N={n}")
            results[engine] = run(
                "crossing_scaled",
                engine,
                n,
                args.sim_time,
                args.processes,
                folder,
                scaled_domain(n),
            )
            scaling.append((n, engine, results[engine]))
            bar.update()
        bar.set_description(f"transport ceiling N={n}")
        hosts = results["ros"]["processes"]
        ceiling = transport_ceiling(n, hosts)
        in_process = ticks_per_second(results["inprocess"])
        bounds[n] = (graph_bound(*ceiling, in_process, hosts, cpu_count()), ceiling[0])
        bar.update()
    return scaling, bounds


def cpu_count() -> int:
    """The CPUs this process and the runs it starts may use."""
    return len(os.sched_getaffinity(0))


def signature_costs(repeats: int = 2000) -> list[str]:
    """What signing and checking one message costs: a host's answer of 50
    poses, and the world's tick at N = 100 and 1000, timed alone."""
    from stig_interfaces_py.wire.signatures import TopicSignature

    messages = {
        "50 poses": ("/drone_poses", encode_cloud(np.zeros(50, dtype=POSE_POINT), 0)),
        **{
            f"the tick of {n} drones": (
                "/lockstep/field",
                encode_field(
                    np.arange(n), np.zeros((n, 2)), np.ones(n, bool), np.ones(n, bool), 10.0, 0
                ),
            )
            for n in (100, 1000)
        },
    }
    lines = []
    for what, (topic, raw) in messages.items():
        signature = TopicSignature(bytes(32), topic, "sensor_msgs/msg/PointCloud2")
        signed = signature.sign(raw)
        sign = mean_seconds(lambda s=signature, r=raw: s.sign(r), repeats) * 1e6
        check = mean_seconds(lambda s=signature, r=signed: s.check(r), repeats) * 1e6
        lines.append(
            f"signature of {what} ({len(raw)} bytes): signing {sign:.1f} us, checking "
            f"{check:.1f} us"
        )
    return lines


def _signing(args) -> list[str]:
    """The crossing through the graph, signed and unsigned, at each N."""
    results = {(n, unsigned): [] for n in args.drones for unsigned in (False, True)}
    with (
        tempfile.TemporaryDirectory() as tmp,
        tqdm(total=len(results) * args.repeats, unit="run", file=sys.stderr) as bar,
    ):
        for _ in range(args.repeats):
            for (n, unsigned), of_kind in results.items():
                bar.set_description(f"crossing N={n} {'unsigned' if unsigned else 'signed'}")
                of_kind.append(
                    run(
                        "crossing",
                        "ros",
                        n,
                        args.sim_time,
                        args.processes,
                        Path(tmp),
                        unsigned=unsigned,
                    )
                )
                bar.update()
    lines = [f"crossing through the graph, f = 30 Hz, v = 10 m/s, {args.sim_time:g} s simulated"]
    for n in args.drones:
        signed, unsigned = fastest(results[n, False]), fastest(results[n, True])
        rate = ticks_per_second(signed), ticks_per_second(unsigned)
        lines.append(
            f"N = {n}: signed {rate[0]:.1f} ticks/s (slowest {signed['slowest_ticks_s']:.1f}), "
            f"unsigned {rate[1]:.1f} (slowest {unsigned['slowest_ticks_s']:.1f}): signing "
            f"costs {1.0 - rate[0] / rate[1]:.1%} of the ticks/s"
        )
    return lines + signature_costs()


def _print_report(args, rows, ceiling, mission, scaling, bounds) -> None:
    print(f"crossing scenario, f = 30 Hz, v = 10 m/s, {args.sim_time:g} s simulated per run")
    rate = print_rows(rows)
    hosts = {n: r["processes"] for n, engine, r in rows if engine == "ros"}
    for n in args.drones:
        in_process, graph = rate[n, "inprocess"], rate[n, "ros"]
        bound = graph_bound(*ceiling[n, True], in_process, hosts[n], cpu_count())
        print(
            f"N = {n}: in-process is {in_process / graph:.1f}x the "
            f"distributed engine (the graph at {graph / in_process:.0%} of "
            "it); the transport alone (no computation) tops out at "
            f"{ceiling[n, True][0]:.0f} ticks/s, {ceiling[n, True][1]:.1f} ms of CPU a tick "
            f"(the graph at {graph / ceiling[n, True][0]:.0%} of it); without the "
            f"shards (a signal from the world to every drone) {ceiling[n, False][0]:.0f} "
            f"ticks/s, {ceiling[n, False][1]:.1f} ms; on this transport the graph can run "
            f"at most {bound:.0f} ticks/s, {bound / in_process:.0%} of in-process (its "
            "messaging and the in-process computation on its hosts and CPUs; the graph at "
            f"{graph / bound:.0%} of it)"
        )
    if mission:
        print(
            f"firefighting mission, f = 30 Hz, v = 10 m/s, the first {args.mission_sim_time:g} s"
        )
        mission_rate = print_rows(mission)
        print(
            "N = 100: in-process is "
            f"{mission_rate[100, 'inprocess'] / mission_rate[100, 'ros']:.1f}x the "
            "distributed engine; through the graph on a 200 m domain it runs at "
            f"{mission_rate[100, 'ros 200 m'] / mission_rate[100, 'ros']:.0%} of its speed "
            "on the 100 m one"
        )
    if scaling:
        print(
            "scaled crossing (crossings of 100 drones side by side), f = 30 Hz, "
            f"v = 10 m/s, {args.sim_time:g} s simulated per run"
        )
        print_scaling(scaling, bounds)
        plot_scaling(scaling, bounds, args.plot)
        print(f"scaling plot: {args.plot}")
    for line in core_timings():
        print(line)
    print(in_host_signal_cost())
    fire = benchmark_fire_step(200)
    print(
        f"fire model: {fire['ms_per_step']:.2f} ms per step on a {fire['grid'][0]} x "
        f"{fire['grid'][1]} grid (a tick at 80 Hz is 12.5 ms)"
    )


def main(argv=None) -> int:
    args = parse_args(argv)
    problem = _problem(args)
    if problem:
        print(f"benchmark.py: error: {problem}", file=sys.stderr)
        return 2
    try:
        if args.codecs:
            for line in measure_codecs(run, args.repeats):
                print(line)
            return 0
        if args.signing:
            for line in _signing(args):
                print(line)
            return 0
        runs = args.repeats * (4 * len(args.drones) + (3 if args.mission_sim_time else 0))
        runs += 3 * len(args.scaling_drones)
        with (
            tempfile.TemporaryDirectory() as tmp,
            tqdm(total=runs, unit="run", file=sys.stderr) as bar,
        ):
            rows, ceiling = _crossings(args, Path(tmp), bar)
            mission = _missions(args, Path(tmp), bar)
            scaling, bounds = _scaling(args, Path(tmp), bar)
    except RuntimeError as err:
        print(f"benchmark.py: error: {err}", file=sys.stderr)
        return 1
    _print_report(args, rows, ceiling, mission, scaling, bounds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
