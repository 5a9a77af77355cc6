"""spawn_swarm: runs one scenario, on the ROS graph or in process, and writes
its results.

With --engine ros (the default) it starts the world and P drone hosts as
separate OS processes, follows the world's progress, and stops every child
when the run ends, fails or is interrupted. No child outlives it: each is
asked by the kernel to terminate if the spawner dies.
"""

import argparse
import ctypes
import json
import os
import queue
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

import stig_interfaces_py
from stig_interfaces_py.process import CPUS_VARIABLE
from stig_interfaces_py.topics import CLOCK
from stig_mission.factory import signal_world
from stig_mission.inprocess import run_inprocess
from stig_mission.plots import plot_mission, plot_trajectories
from stig_mission.record import load_snapshots
from stig_mission.recording import write_recording
from stig_mission.scenario import ScenarioError, load_config, save_config, shipped_scenarios
from stig_swarm_drone.avoidance import METHODS

PROG = "spawn_swarm.py"
CHILD_STOP_TIMEOUT_S = 10.0
SHM = Path("/dev/shm")
TRAJECTORY = "trajectory.npy"
RECORDING = "recording"
MISSION_PICTURE = "mission.png"
SNAPSHOTS = "snapshots.npz"
FASTDDS_PROFILE = Path(stig_interfaces_py.__file__).parent / "fastdds_profile.xml"
_PR_SET_PDEATHSIG = 1
GRAPH_PROBE_S = 1.0  # discovery of the participants already on the domain takes a few hundred ms on one host


def parse_args(argv):
    p = argparse.ArgumentParser(prog=PROG, description="Run a stigmergic drone swarm scenario.")
    p.add_argument("-n", "--drones", type=int, help="number of drones N (scenario default: 100)")
    p.add_argument("--speed", type=float, help="cruise speed v, m/s")
    p.add_argument("--freq", type=float, help="signal sampling and control frequency f, Hz")
    p.add_argument("--scenario", default="firefighting",
                   help=f"shipped scenario ({', '.join(shipped_scenarios())}) or a YAML file (default: firefighting)")
    p.add_argument("--processes", type=int, help="drone host processes (default: one per 50 drones, at most one per core and 4)")
    p.add_argument("--engine", choices=("ros", "inprocess"), default="ros",
                   help="ros: the distributed graph (default); inprocess: all drones in one numpy loop")
    p.add_argument("--ca", choices=METHODS,
                   help="collision avoidance: stigmergy (default), or the baselines none and orca (--engine inprocess)")
    p.add_argument("--max-sim-time", type=float, help="simulated seconds after which the run stops")
    p.add_argument("--output", type=Path, help="output folder (default: runs/<scenario>-n<N>-<time>)")
    p.add_argument("--seed", type=int, help="seed of the start jitter and of a stochastic U")
    p.add_argument("--real-time", action="store_true", help="pace the clock to wall time, for watching live")
    return p.parse_args(argv)


def fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def split_drones(n: int, processes: int) -> list[range]:
    """Contiguous, near-equal ranges of drone ids, one per host process."""
    bounds = [round(k * n / processes) for k in range(processes + 1)]
    return [range(a, b) for a, b in zip(bounds, bounds[1:])]


def default_processes(n: int) -> int:
    """One host per 50 drones, but no more hosts than cores (and 4): on 2
    cores, 4 hosts ran the N = 300 crossing at 17 ticks/s and 2 hosts at 23."""
    return max(1, min(4, os.cpu_count() or 1, -(-n // 50)))


class Progress:
    """Progress over simulated time, with the collision count (and, on a
    mission, the phase and the burning area): a bar on a terminal, a plain
    line every PLAIN_PERIOD_S otherwise (logs, CI)."""

    PLAIN_PERIOD_S = 10.0

    def __init__(self, config: dict):
        self.total = config["max_sim_time"]
        self.name = config["scenario"]
        self.interactive = sys.stderr.isatty()
        self.bar = tqdm(total=round(self.total, 3), unit="sim s", desc=self.name,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.0f} sim s "
                                   "[{elapsed}<{remaining}{postfix}]", file=sys.stderr,
                        disable=not self.interactive)
        self._last_line = time.monotonic()

    def update(self, sim_time_s: float, collisions: int, flying: int, lost: int, mission: str = "") -> None:
        status = f"{mission + ', ' if mission else ''}collisions {collisions}, flying {flying}, lost {lost}"
        if self.interactive:
            self.bar.n = round(sim_time_s, 3)
            self.bar.set_postfix_str(status, refresh=False)
            self.bar.refresh()
        elif time.monotonic() - self._last_line >= self.PLAIN_PERIOD_S:
            self._last_line = time.monotonic()
            print(f"{self.name}: {sim_time_s:.1f}/{self.total:g} sim s, {status}", file=sys.stderr, flush=True)

    def close(self) -> None:
        self.bar.close()


def _die_with_parent() -> None:
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def cpu_split() -> tuple[set[int], set[int]] | None:
    """(the world's and the supervisor's CPU, everyone else's) out of the
    CPUs this process may use, or None with fewer than two. The world is the
    lockstep's one serial step: every tick waits for its field and its
    hundreds of messages, so it gets a CPU that no drone host preempts (on 2
    cores, 10-20% more ticks per second at N = 100). On the mission the
    supervisor joins it: it takes the hosts' reports while they still
    publish, and sends its commands while they receive them, so beside the
    hosts it would only take turns with them (on 2 cores, 15-20% more
    ticks per second at N = 100)."""
    cpus = sorted(os.sched_getaffinity(0))
    return ({cpus[-1]}, set(cpus[:-1])) if len(cpus) >= 2 else None


def _pinned(popen: dict, cpus: set[int] | None) -> dict:
    """Popen arguments for a child that pins itself to `cpus` once it is set
    up (process.CPUS_VARIABLE): start-up, mostly imports, still uses every CPU."""
    if cpus is None:
        return popen
    return {**popen, "env": {**popen["env"], CPUS_VARIABLE: ",".join(map(str, sorted(cpus)))}}


def child_environment() -> dict:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")  # loopback unless the user chose otherwise
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    return env


def graph_already_running(wait_s: float = GRAPH_PROBE_S) -> bool:
    """Whether another node publishes /clock on this ROS domain (another
    spawned run, or a bag playing its clock): two graphs on one domain hear
    each other's drones, and both runs would be wrong or stall."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = rclpy.create_node("spawn_swarm_probe", context=context, enable_rosout=False,
                                 start_parameter_services=False)
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            if node.count_publishers(CLOCK):
                return True
            time.sleep(0.05)
        return False
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def peak_rss_mb(pid: int) -> float | None:
    """Peak resident memory of a live child (VmHWM), MiB."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


def stop_process(proc: subprocess.Popen, sig=signal.SIGTERM) -> None:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(CHILD_STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def shm_files() -> set[str]:
    """Fast DDS's shared-memory segments, port files and their semaphores."""
    return {p.name for pattern in ("fastrtps_*", "sem.fastrtps_*") for p in SHM.glob(pattern)}


def remove_stale_shm(before: set[str]) -> None:
    """Removes the Fast DDS shared-memory files that this run's children left
    (a child killed hard cannot remove its own), unless a live process still
    maps or holds one."""
    new = shm_files() - before
    if not new:
        return
    held = set()
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            held.update(Path(line.split(maxsplit=5)[-1]).name for line in (proc / "maps").read_text().splitlines()
                        if "fastrtps_" in line)
            held.update(os.readlink(fd).rsplit("/", 1)[-1] for fd in (proc / "fd").iterdir())
        except OSError:
            continue  # a process that ended meanwhile, or one we may not inspect
    for name in new - held:
        (SHM / name).unlink(missing_ok=True)


def run_ros(config: dict, args, output: Path, launch_time: float, received: list) -> dict:
    """Starts the graph's processes, follows the world, and gathers the
    results of the processes that report one (world; on the mission also the
    supervisor and the fire)."""
    config_file = output / "scenario.yaml"
    logs = output / "logs"
    logs.mkdir(exist_ok=True)
    shm_before = shm_files()
    split = cpu_split()
    lockstep_cpus, other_cpus = split if split else (None, None)
    popen = dict(env=child_environment(), start_new_session=True, preexec_fn=_die_with_parent)
    config_arg = ["--config", str(config_file)]

    lines = queue.Queue()

    def start_reporting(name: str, module: str, *extra: str, cpus=other_cpus) -> subprocess.Popen:
        """A child that speaks JSON lines on stdout, read into `lines`."""
        with open(logs / f"{name}.log", "w") as log:
            proc = subprocess.Popen([sys.executable, "-m", module, *config_arg, *extra], stdout=subprocess.PIPE,
                                    stderr=log, text=True, **_pinned(popen, cpus))

        def read():
            for line in proc.stdout:
                lines.put((name, line))
            lines.put((name, None))

        threading.Thread(target=read, daemon=True).start()
        return proc

    reporting = {"world": start_reporting("world", "stig_signal_world", "--trajectory", str(output / TRAJECTORY),
                                          *(["--real-time"] if args.real_time else []), cpus=lockstep_cpus)}
    if config["scenario"] == "firefighting":
        reporting["supervisor"] = start_reporting("supervisor", "stig_mission.supervisor_node",
                                                  "--snapshots", str(output / SNAPSHOTS), cpus=lockstep_cpus)
        reporting["fire"] = start_reporting("fire", "stig_fire_sim")
    hosts = []
    processes = args.processes or default_processes(config["drones"])
    for k, ids in enumerate(split_drones(config["drones"], processes)):
        with open(logs / f"host_{k}.log", "w") as host_log:
            cmd = [sys.executable, "-m", "stig_swarm_drone.host", *config_arg, "--drones", f"{ids.start}-{ids.stop - 1}"]
            hosts.append((ids, subprocess.Popen(cmd, stdout=host_log, stderr=subprocess.STDOUT,
                                                **_pinned(popen, other_cpus))))

    progress = Progress(config)
    results, failure, reported_exit = {}, None, set()
    asked_to_stop = set()

    def ask_to_stop(names) -> None:
        """SIGTERM: each reporting child answers with its results so far."""
        for name in names:
            if name not in asked_to_stop and reporting[name].poll() is None:
                reporting[name].send_signal(signal.SIGTERM)
            asked_to_stop.add(name)

    world_done_at = None
    try:
        while len(results) < len(reporting):
            if received or failure:
                ask_to_stop(reporting)
            elif world_done_at is not None and time.monotonic() - world_done_at > CHILD_STOP_TIMEOUT_S:
                ask_to_stop(set(reporting) - set(results))  # they missed the end; take what they have
            try:
                name, line = lines.get(timeout=0.2)
            except queue.Empty:
                name, line = None, ""
            if line is None:  # a reporting child closed its stdout
                if name not in results:
                    if not received:  # (one that was signalled at start-up may die before it can answer)
                        failure = failure or (f"the {name} process exited with status {reporting[name].wait()} "
                                              f"before reporting a result; see {logs / (name + '.log')}")
                    results[name] = None
            elif line:
                message = json.loads(line)
                if "progress" in message:
                    p = message["progress"]
                    mission = (f"{p['phase']}, burning {p['burning_area_m2'] or 0:.0f} m^2"
                               if p.get("phase") else "")
                    progress.update(p["sim_time_s"], p["collisions"], p["flying"], p["lost"], mission)
                else:
                    results[name] = message["result"]
                    if name == "world":
                        world_done_at = time.monotonic()
            for ids, host in hosts:
                if host.poll() is not None and host.pid not in reported_exit:
                    reported_exit.add(host.pid)
                    tqdm.write(f"{PROG}: drone host {host.pid} (drones {ids.start}-{ids.stop - 1}) exited with "
                               f"status {host.returncode}; its drones will be declared lost", file=sys.stderr)
    finally:
        progress.close()
        peak_rss = {name: peak_rss_mb(proc.pid) for name, proc in reporting.items()}
        peak_rss["hosts"] = [peak_rss_mb(h.pid) for _, h in hosts]
        for _, host in hosts:
            stop_process(host)
        for proc in reporting.values():
            stop_process(proc)
        remove_stale_shm(shm_before)
    result = results.get("world")
    if result is None and not received:
        raise RuntimeError(failure)
    if result is None:  # interrupted before the world could answer: nothing ran
        result = {**signal_world(config).summary(config["freq"], 0.0, completed=False), "resends": 0,
                  "first_tick_epoch": None, "interrupted": True}
    first_tick = result.pop("first_tick_epoch")
    result["startup_s"] = None if first_tick is None else first_tick - launch_time
    result["processes"] = processes
    result["peak_rss_mb"] = peak_rss
    for name in ("supervisor", "fire"):
        if name in reporting:
            part = results.get(name) or {}
            result["interrupted"] = result["interrupted"] or part.pop("interrupted", True)
            part.pop("tick", None)
            result.update(part)
    if failure:
        result["failure"] = failure
        tqdm.write(f"{PROG}: error: {failure}", file=sys.stderr)
    return result


def run_inprocess_engine(config: dict, output: Path, launch_time: float, received: list) -> dict:
    progress = Progress(config)
    first_tick = time.time()
    last = [0.0]

    def on_progress(world, status):
        now = time.monotonic()
        if now - last[0] > 0.2:
            last[0] = now
            progress.update(world.tick / config["freq"], world.collisions.count, len(world.flying),
                            int(world.lost.sum()), status())

    try:
        result = run_inprocess(config, on_progress, stop_requested=lambda: bool(received),
                               trajectory=output / TRAJECTORY, picture=output / MISSION_PICTURE)
    finally:
        progress.close()
    result["startup_s"] = first_tick - launch_time
    result["processes"] = 1
    result["peak_rss_mb"] = {"spawner": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    return result


def write_results(path: Path, results: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=2) + "\n")
    os.replace(tmp, path)


def print_summary(results: dict, path: Path) -> None:
    v, f, c, t = results["speed"], results["freq"], results["collisions"], results["mission_duration_s"]
    state = "interrupted" if results["interrupted"] else ("completed" if results["completed"] else "not completed")
    rate = results["ticks"] / results["wall_time_s"] if results["wall_time_s"] else float("nan")
    print(f"{results['scenario']}: {results['drones']} drones, engine {results['engine']} "
          f"({results['processes']} process{'es' if results['processes'] > 1 else ''}), {state}")
    print(f"  v = {v:g} m/s, f = {f:g} Hz, f/v = {f / v:.2f} 1/m: collisions C = {c}, duration T = {t:.2f} s, "
          f"C/T = {c / t if t else 0:.3f} 1/s")
    startup = "never started" if results["startup_s"] is None else f"startup {results['startup_s']:.2f} s"
    print(f"  landed {results['landed']}, lost {len(results['lost_drones'])}; {results['ticks']} ticks in "
          f"{results['wall_time_s']:.2f} s ({rate:.0f} ticks/s, {results['real_time_factor'] or 0:.1f}x real time), "
          f"{startup}")
    if "phases" in results:
        phases = ", ".join(f"{p['phase']} {p['start_s']:.1f} s" for p in results["phases"])
        fire = "fire extinguished" if results["fire_extinguished"] else \
            f"fire NOT extinguished ({results['burning_area_m2']:.0f} m^2 burning)"
        print(f"  phases: {phases}; {fire}; {results['water_drops']} water drops, {results['recharges']} recharges")
    pictures = "trajectories.png and mission.png" if "phases" in results else "trajectories.png"
    print(f"  results: {path} (and {pictures}, recording/ for ros2 bag and Foxglove, beside it)")


def main(argv=None) -> int:
    launch_time = time.time()
    args = parse_args(argv)
    overrides = {"drones": args.drones, "speed": args.speed, "freq": args.freq,
                 "max_sim_time": args.max_sim_time, "seed": args.seed,
                 "swarm": {"avoidance": args.ca} if args.ca else None}
    try:
        config = load_config(args.scenario, overrides)
    except ScenarioError as err:
        return fail(str(err))
    if config["swarm"]["avoidance"] != "stigmergy" and args.engine == "ros":
        # A drone node knows only its own samples; the baselines need the whole swarm in one process.
        return fail(f"collision avoidance '{config['swarm']['avoidance']}' runs on --engine inprocess only")
    if args.processes is not None and not 1 <= args.processes <= config["drones"]:
        return fail(f"--processes must be between 1 and the number of drones ({config['drones']}), "
                    f"got {args.processes}")
    if args.engine == "ros" and graph_already_running():
        return fail(f"another graph is running on ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')} (a /clock "
                    "publisher was found); stop it, or give this run its own ROS_DOMAIN_ID")
    output = args.output or Path("runs") / f"{config['scenario']}-n{config['drones']}-{time.strftime('%Y%m%d-%H%M%S')}"
    try:
        output.mkdir(parents=True, exist_ok=True)
        save_config(config, output / "scenario.yaml")
    except OSError as err:
        return fail(f"cannot write to output folder {output}: {err.strerror}")

    received = []

    def on_signal(signum, _frame):
        received.append(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    try:
        if args.engine == "ros":
            summary = run_ros(config, args, output, launch_time, received)
        else:
            summary = run_inprocess_engine(config, output, launch_time, received)
    except RuntimeError as err:
        return fail(str(err))
    results = {"drones": config["drones"], "speed": config["speed"], "freq": config["freq"],
               "scenario": args.scenario, "engine": args.engine, "seed": config["seed"],
               "avoidance": config["swarm"]["avoidance"], **summary}
    results["interrupted"] = bool(received) or summary.get("interrupted", False)
    path = output / "results.json"
    write_results(path, results)
    if (output / SNAPSHOTS).exists():
        plot_mission(config, load_snapshots(output / SNAPSHOTS), results, output / MISSION_PICTURE)
        (output / SNAPSHOTS).unlink()
    if (output / TRAJECTORY).exists():
        trajectory = np.load(output / TRAJECTORY)
        plot_trajectories(config, trajectory, results, output / "trajectories.png")
        shutil.rmtree(output / RECORDING, ignore_errors=True)  # a re-run into the same folder replaces it
        write_recording(output / RECORDING, trajectory, config["freq"])
    print_summary(results, path)
    if received:
        return 128 + received[0]
    return 1 if "failure" in results else 0
