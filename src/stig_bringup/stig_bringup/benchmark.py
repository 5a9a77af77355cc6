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
with startup and peak memory per process, drawn in a plot.
It also measures the transport's own ceiling: the same lockstep of a signal
per drone and an answer per host, on the same topics and QoS, with no
computation at all (hosts echo fixed poses), and the CPU time that costs a
tick; and
times the world's kernels and the per-message decoding alone.

The runs behind a ratio (the crossings, their ceilings and the missions)
are repeated in interleaved rounds, and each row is its fastest run, with
its slowest beside it: a machine of this kind changes speed by 1.5x within
minutes, a slowdown is all such noise can add, and one run of each would
make a ratio of two moments.
"""

import argparse
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from sensor_msgs.msg import PointCloud2
from tqdm import tqdm

from stig_bringup.plots import plot_scaling
from stig_bringup.render_fire import default_fire
from stig_fire_sim.model import FireModel
from stig_interfaces_py.conversions import (
    POSE_POINT,
    decode_stencil,
    decode_stencils,
    encode_cloud,
    encode_stencil,
    read_poses,
)
from stig_signal_world.collisions import contact_pairs
from stig_signal_world.field import sample_stencil, sample_stencil_numpy


def run(
    scenario: str,
    engine: str,
    drones: int,
    sim_time: float,
    processes: int | None,
    folder: Path,
    domain_m: float = 100.0,
) -> dict:
    output = folder / f"{scenario}-{engine}-{drones}-{domain_m:g}m"
    if domain_m != 100.0:
        scenario_file = folder / f"{scenario}-{domain_m:g}m.yaml"
        scenario_file.write_text(f"scenario: {scenario}\ndomain_size: {domain_m}\n")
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
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    done = subprocess.run(
        cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"{engine} N={drones} failed: {done.stderr.strip().splitlines()[-1]}")
    return json.loads((output / "results.json").read_text())


def echo_host(ids: range) -> None:
    """Drone-like nodes whose host answers with fixed poses once each of
    them has a signal."""
    import rclpy
    from sensor_msgs.msg import Image

    from stig_interfaces_py import qos, topics
    from stig_interfaces_py.process import LEAN_NODE, node_process

    poses = np.zeros(len(ids), dtype=POSE_POINT)
    poses["drone"] = ids
    answer = encode_cloud(poses, 0)  # as a drone host sends it
    signalled = set()
    with node_process() as process:
        host = process.add(rclpy.create_node(topics.host_node_name(ids[0], ids[-1]), **LEAN_NODE))
        publisher = host.create_publisher(PointCloud2, topics.DRONE_POSES, qos.LOCKSTEP)

        def on_signal(i):
            signalled.add(i)
            if len(signalled) == len(ids):
                signalled.clear()
                publisher.publish(answer)

        for i in ids:
            node = process.add(
                rclpy.create_node("drone", namespace=topics.drone_namespace(i), **LEAN_NODE)
            )
            node.create_subscription(
                Image, topics.SIGNAL, lambda _raw, i=i: on_signal(i), qos.LOCKSTEP, raw=True
            )
        process.spin()


def cpu_seconds(pid: int) -> float:
    """User and system CPU time of a process so far, all its threads."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def transport_ceiling(drones: int, processes: int, seconds: float = 4.0) -> tuple[float, float]:
    """Lockstep ticks per second with no computation on either side, and the
    CPU time a tick costs (ms, this process and the echo hosts together)."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import Image

    from stig_bringup.deployment import graph_environment, split_drones
    from stig_interfaces_py import qos, topics

    for name, value in graph_environment().items():
        os.environ.setdefault(name, value)
    spawn = multiprocessing.get_context("spawn")
    hosts = [
        spawn.Process(target=echo_host, args=(ids,)) for ids in split_drones(drones, processes)
    ]
    for host in hosts:
        host.start()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("world", context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    answered = np.zeros(drones, dtype=bool)

    def on_poses(msg):
        answered[read_poses(msg, drones, 1e3)[1]] = True

    try:
        signals = [
            node.create_publisher(Image, topics.drone_topic(i, topics.SIGNAL), qos.LOCKSTEP)
            for i in range(drones)
        ]
        node.create_subscription(
            PointCloud2, topics.DRONE_POSES, on_poses, qos.lockstep_gather(drones), raw=True
        )
        writers = [publisher.handle.publish_raw for publisher in signals]  # as the world does
        message = encode_stencil(np.ones((3, 3)), 0)
        # Warm up: the first messages after discovery can be lost, so ask
        # again until every host has answered once.
        deadline = time.monotonic() + 60.0
        while not answered.all():
            if time.monotonic() > deadline:
                raise RuntimeError("echo hosts did not answer within 60 s")
            for i in np.flatnonzero(~answered):
                signals[i].publish(message)
            asked = time.monotonic()
            while not answered.all() and time.monotonic() - asked < 0.25:
                executor.spin_once(timeout_sec=0.05)
        pids = [os.getpid()] + [host.pid for host in hosts]
        cpu_before = sum(map(cpu_seconds, pids))
        ticks, started = 0, time.perf_counter()
        while time.perf_counter() - started < seconds:
            answered[:] = False
            for write in writers:
                write(message)
            asked = resent = time.monotonic()
            while not answered.all():
                now = time.monotonic()
                if now - asked > 5.0:
                    raise RuntimeError("an echo host stopped answering")
                if now - resent > 0.25:  # best effort: ask again, as the world does
                    resent = now
                    for i in np.flatnonzero(~answered):
                        signals[i].publish(message)
                executor.spin_once(timeout_sec=0.05)
            ticks += 1
        rate = ticks / (time.perf_counter() - started)
        return rate, (sum(map(cpu_seconds, pids)) - cpu_before) / ticks * 1e3
    finally:
        for host in hosts:
            host.terminate()
            host.join()
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)


def mean_seconds(call, repeats: int) -> float:
    started = time.perf_counter()
    for _ in range(repeats):
        call()
    return (time.perf_counter() - started) / repeats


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
    signal = encode_stencil(np.ones((3, 3)), 0)
    poses = np.zeros(25, dtype=POSE_POINT)
    poses["drone"] = np.arange(25)
    answer = encode_cloud(poses, 0)
    signal_s = mean_seconds(lambda: decode_stencil(signal), 20000)
    signals_s = mean_seconds(lambda: decode_stencils([signal] * 100), 2000) / 100
    answer_s = mean_seconds(lambda: read_poses(answer, 100, 1e3), 5000)
    lines.append(
        f"decoding one message: signal {signal_s * 1e6:.1f} us alone, {signals_s * 1e6:.2f} us "
        f"in a host's batch of 100; a host's answer for 25 drones {answer_s * 1e6:.1f} us"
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


def print_scaling(rows) -> None:
    print(
        f"{'N':>5} {'engine':<11} {'ticks/s':>9} {'x real time':>11} {'startup s':>9}  "
        "peak MiB per process"
    )
    for n, engine, r in rows:
        memory = ", ".join(f"{kind} {mib:.0f}" for kind, mib in process_memory(r).items())
        print(
            f"{n:>5} {engine:<11} {r['ticks'] / r['wall_time_s']:>9.1f} "
            f"{r['real_time_factor']:>11.2f} {r['startup_s']:>9.2f}  {memory}"
        )


def main() -> int:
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
    args = parser.parse_args()
    if (
        any(n <= 0 for n in args.drones + args.scaling_drones)
        or args.sim_time <= 0
        or args.mission_sim_time < 0
        or args.repeats < 1
    ):
        print(
            "benchmark.py: error: --drones, --scaling-drones, --sim-time and --repeats must be "
            "> 0, --mission-sim-time >= 0",
            file=sys.stderr,
        )
        return 2

    rows, mission, ceiling, scaling = [], [], {}, []
    runs = args.repeats * (3 * len(args.drones) + (3 if args.mission_sim_time else 0)) + 2 * len(
        args.scaling_drones
    )
    with (
        tempfile.TemporaryDirectory() as tmp,
        tqdm(total=runs, unit="run", file=sys.stderr) as bar,
    ):
        try:
            for n in args.drones:
                results, ceilings = {"inprocess": [], "ros": []}, []
                for _ in range(args.repeats):
                    for engine, of_engine in results.items():
                        bar.set_description(f"crossing {engine} N={n}")
                        of_engine.append(
                            run("crossing", engine, n, args.sim_time, args.processes, Path(tmp))
                        )
                        bar.update()
                    bar.set_description(f"transport ceiling N={n}")
                    ceilings.append(transport_ceiling(n, results["ros"][0]["processes"]))
                    bar.update()
                rows += [(n, engine, fastest(of_engine)) for engine, of_engine in results.items()]
                ceiling[n] = max(ceilings)
            # the mission on the 100 m domain in both engines, then through the graph on a
            # 200 m one (a field four times the size)
            missions = (
                {("inprocess", 100.0): [], ("ros", 100.0): [], ("ros", 200.0): []}
                if args.mission_sim_time
                else {}
            )
            for _ in range(args.repeats if missions else 0):
                for (engine, domain_m), of_kind in missions.items():
                    bar.set_description(f"mission {engine} N=100 {domain_m:g} m")
                    of_kind.append(
                        run(
                            "firefighting",
                            engine,
                            100,
                            args.mission_sim_time,
                            args.processes,
                            Path(tmp),
                            domain_m,
                        )
                    )
                    bar.update()
            mission = [
                (100, engine if domain_m == 100.0 else "ros 200 m", fastest(of_kind))
                for (engine, domain_m), of_kind in missions.items()
            ]
            for n in args.scaling_drones:
                for engine in ("inprocess", "ros"):
                    bar.set_description(f"scaled crossing {engine} N={n}")
                    result = run(
                        "crossing_scaled", engine, n, args.sim_time, args.processes, Path(tmp)
                    )
                    scaling.append((n, engine, result))
                    bar.update()
        except RuntimeError as err:
            print(f"benchmark.py: error: {err}", file=sys.stderr)
            return 1

    print(f"crossing scenario, f = 30 Hz, v = 10 m/s, {args.sim_time:g} s simulated per run")
    rate = print_rows(rows)
    for n in args.drones:
        print(
            f"N = {n}: in-process is {rate[n, 'inprocess'] / rate[n, 'ros']:.1f}x the "
            f"distributed engine (the graph at {rate[n, 'ros'] / rate[n, 'inprocess']:.0%} of "
            "it); the transport alone (no computation) tops out at "
            f"{ceiling[n][0]:.0f} ticks/s, {ceiling[n][1]:.1f} ms of CPU a tick (the graph at "
            f"{rate[n, 'ros'] / ceiling[n][0]:.0%} of it)"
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
        print_scaling(scaling)
        plot_scaling(scaling, args.plot)
        print(f"scaling plot: {args.plot}")
    for line in core_timings():
        print(line)
    fire = benchmark_fire_step(200)
    print(
        f"fire model: {fire['ms_per_step']:.2f} ms per step on a {fire['grid'][0]} x "
        f"{fire['grid'][1]} grid "
        f"(a tick at 80 Hz is 12.5 ms)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
