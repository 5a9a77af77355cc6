"""spawn_swarm: runs one scenario, on the ROS graph or in process, and writes
its results.

With --engine ros (the default) it starts the world, the drone hosts and, on
the mission, the supervisor and the fire as separate OS processes, follows
the world's progress, and stops every child when the run ends, fails or is
interrupted. No child outlives it: each asks the kernel to terminate it if
the spawner dies (stig_interfaces_py.process).
"""

import argparse
import json
import math
import os
import queue
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from stig_bringup.animation import ANIMATION, write_animation
from stig_bringup.deployment import child_cpus, child_environment, default_processes, host_ranges
from stig_bringup.inprocess import run_inprocess
from stig_bringup.live_view import FOXGLOVE_PORT
from stig_bringup.plots import plot_mission, plot_trajectories
from stig_bringup.rosbag import write_recording
from stig_bringup.scenario import load_scenario
from stig_interfaces_py.config import (
    AVOIDANCE_METHODS,
    DIMENSIONS,
    ScenarioError,
    save_config,
    shipped_scenarios,
)
from stig_interfaces_py.graph_lock import LOCK_FD_VARIABLE, DomainBusy, domain_id, take_domain_lock
from stig_interfaces_py.process import CPUS_VARIABLE, peak_rss_mb
from stig_interfaces_py.readiness import parse_drone_range
from stig_interfaces_py.topics import CLOCK
from stig_mission.results import load_snapshots, load_timeline
from stig_signal_world.world import SignalWorld

PROG = "spawn_swarm.py"
CHILD_STOP_TIMEOUT_S = 10.0
SHM = Path("/dev/shm")
TRAJECTORY = "trajectory.npy"
RECORDING = "recording"
MISSION_PICTURE = "mission.png"
SNAPSHOTS = "snapshots.npz"
# How long the probe for a graph on another machine listens for its /clock:
# a graph on this machine is refused at once by the domain lock.
GRAPH_PROBE_S = 1.0


def parse_args(argv):
    p = argparse.ArgumentParser(prog=PROG, description="Run a stigmergic drone swarm scenario.")
    p.add_argument("-n", "--drones", type=int, help="number of drones N (scenario default: 100)")
    p.add_argument("--speed", type=float, help="cruise speed v, m/s")
    p.add_argument("--freq", type=float, help="signal sampling and control frequency f, Hz")
    p.add_argument(
        "--scenario",
        default="firefighting",
        help=f"shipped scenario ({', '.join(shipped_scenarios())}) or a YAML file "
        "(default: firefighting)",
    )
    p.add_argument(
        "--processes",
        type=int,
        help="drone host processes (default: one per 50 drones, at most 4 and one per CPU "
        "beside the world's)",
    )
    p.add_argument(
        "--remote-drones",
        metavar="FIRST-LAST",
        help="drones whose host runs on another machine, which joins the graph with "
        "`stig-drone-host --config OUTPUT/scenario.yaml --drones FIRST-LAST` "
        "(see the README: hosts on other machines)",
    )
    p.add_argument(
        "--engine",
        choices=("ros", "inprocess"),
        default="ros",
        help="ros: the distributed graph (default); inprocess: all drones in one numpy loop",
    )
    p.add_argument(
        "--ca",
        choices=AVOIDANCE_METHODS,
        help="collision avoidance: stigmergy (default), or the baselines none and orca "
        "(--engine inprocess)",
    )
    p.add_argument(
        "--max-sim-time", type=float, help="simulated seconds after which the run stops"
    )
    p.add_argument(
        "--output", type=Path, help="output folder (default: runs/<scenario>-n<N>-<time>)"
    )
    p.add_argument("--seed", type=int, help="seed of the start jitter and of a stochastic U")
    p.add_argument(
        "--dimensions",
        type=int,
        choices=DIMENSIONS,
        help="2: the paper's plane (scenario default); 3: drones in a volume",
    )
    p.add_argument(
        "--real-time", action="store_true", help="pace the clock to wall time, for watching live"
    )
    p.add_argument(
        "--foxglove",
        nargs="?",
        type=int,
        const=FOXGLOVE_PORT,
        metavar="PORT",
        help=f"serve the run live over the Foxglove WebSocket protocol (default port "
        f"{FOXGLOVE_PORT}), and its markers on ROS topics for RViz (--engine ros)",
    )
    p.add_argument(
        "--foxglove-host",
        default="127.0.0.1",
        help="the address the live view binds (default 127.0.0.1: this machine only)",
    )
    p.add_argument(
        "--animation",
        action="store_true",
        help=f"also draw the run from its recording into {ANIMATION} (the default mission: "
        "about 25 s more; scripts/replay.py does it later)",
    )
    return p.parse_args(argv)


def port_problem(host: str, port: int) -> str | None:
    """Why the live view could not listen on host:port, or None."""
    if not 1 <= port <= 65535:
        return "a port is between 1 and 65535"
    try:
        with socket.create_server((host, port)):
            return None
    except OSError as err:
        return f"cannot listen on {host}:{port}: {err.strerror or err}"


def fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


class Progress:
    """Progress over simulated time, with the collision count (and, on a
    mission, the phase and the burning area): a bar on a terminal, a plain
    line every PLAIN_PERIOD_S otherwise (logs, CI)."""

    PLAIN_PERIOD_S = 10.0

    def __init__(self, config: dict):
        self.total = config["max_sim_time"]
        self.name = config["scenario"]
        self.interactive = sys.stderr.isatty()
        self.bar = tqdm(
            total=round(self.total, 3),
            unit="sim s",
            desc=self.name,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.0f} sim s "
            "[{elapsed}<{remaining}{postfix}]",
            file=sys.stderr,
            disable=not self.interactive,
        )
        self._last_line = time.monotonic()

    def update(
        self, sim_time_s: float, collisions: int, flying: int, lost: int, mission: str = ""
    ) -> None:
        status = f"collisions {collisions}, flying {flying}, lost {lost}"
        status = f"{mission}, {status}" if mission else status
        if self.interactive:
            self.bar.n = round(sim_time_s, 3)
            self.bar.set_postfix_str(status, refresh=False)
            self.bar.refresh()
        elif time.monotonic() - self._last_line >= self.PLAIN_PERIOD_S:
            self._last_line = time.monotonic()
            print(
                f"{self.name}: {sim_time_s:.1f}/{self.total:g} sim s, {status}",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        self.bar.close()


def graph_already_running(wait_s: float = GRAPH_PROBE_S) -> bool:
    """Whether a node publishes /clock on this ROS domain (a graph on another
    machine, or a bag playing its clock), within wait_s of discovery."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = rclpy.create_node(
            "spawn_swarm_probe",
            context=context,
            enable_rosout=False,
            start_parameter_services=False,
        )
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
            held.update(
                Path(line.split(maxsplit=5)[-1]).name
                for line in (proc / "maps").read_text().splitlines()
                if "fastrtps_" in line
            )
            held.update(os.readlink(fd).rsplit("/", 1)[-1] for fd in (proc / "fd").iterdir())
        except OSError:
            continue  # a process that ended meanwhile, or one we may not inspect
    for name in new - held:
        (SHM / name).unlink(missing_ok=True)


class Child:
    """A node process of the graph: started in its own session (Ctrl-C goes
    to the spawner, which stops the children in order), its JSON lines read
    into the spawner's queue, its stderr in logs/<name>.log."""

    def __init__(
        self,
        name: str,
        command: list[str],
        log: Path,
        lines: queue.Queue,
        env: dict,
        pass_fds: tuple[int, ...] = (),
    ):
        self.name = name
        self.log = log
        self.result = None
        self.last_progress = None
        with open(log, "w") as stderr:
            self.proc = subprocess.Popen(
                command,
                stdout=subprocess.PIPE,
                stderr=stderr,
                text=True,
                env=env,
                start_new_session=True,
                pass_fds=pass_fds,
            )
        threading.Thread(target=self._read, args=(lines,), daemon=True).start()

    def _read(self, lines: queue.Queue) -> None:
        for line in self.proc.stdout:
            lines.put((self, line))
        lines.put((self, None))

    def stop(self) -> None:
        stop_process(self.proc)


class RosRun:
    """One run on the graph: the children, the progress they report, their results."""

    def __init__(
        self,
        config: dict,
        config_file: Path,
        output: Path,
        processes: int,
        real_time: bool,
        domain_lock,
        received: list,
        remote: range = range(0),
        foxglove: tuple[str, int] | None = None,
    ):
        self.config = config
        self.received = received
        self.logs = output / "logs"
        self.logs.mkdir(exist_ok=True)
        self.lines = queue.Queue()
        self.failure = None
        self.started = False  # the world has begun ticking
        self.processes = processes
        env = child_environment()
        config_arg = ["--config", str(config_file)]

        def start(name: str, module: str, *extra: str, pass_fds=()) -> Child:
            cpus = child_cpus(name)
            child_env = dict(
                env, **({CPUS_VARIABLE: ",".join(map(str, sorted(cpus)))} if cpus else {})
            )
            if pass_fds:
                child_env[LOCK_FD_VARIABLE] = str(pass_fds[0])
            return Child(
                name,
                [sys.executable, "-m", module, *config_arg, *extra],
                self.logs / f"{name}.log",
                self.lines,
                child_env,
                pass_fds,
            )

        self.world = start(
            "world",
            "stig_signal_world",
            "--trajectory",
            str(output / TRAJECTORY),
            *(["--real-time"] if real_time else []),
            pass_fds=(domain_lock.fileno(),),
        )
        self.reporting = [self.world]
        if config["scenario"] == "firefighting":
            self.reporting += [
                start(
                    "supervisor",
                    "stig_mission.supervisor_node",
                    "--snapshots",
                    str(output / SNAPSHOTS),
                ),
                start("fire", "stig_fire_sim"),
            ]
        self.hosts = [
            start(f"host_{k}", "stig_swarm_drone.host", "--drones", f"{ids.start}-{ids.stop - 1}")
            for k, ids in enumerate(host_ranges(config["drones"], processes, remote))
        ]
        # The live view listens to the graph; it is stopped with the hosts and reports nothing.
        self.viewers = (
            []
            if foxglove is None
            else [
                start(
                    "live_view",
                    "stig_bringup.live_view",
                    *("--host", foxglove[0], "--port", str(foxglove[1])),
                )
            ]
        )
        self.children = [*self.reporting, *self.hosts, *self.viewers]
        self._ended = set()

    def follow(self) -> None:
        """Reads the children's lines until every reporting child has ended,
        stopping them when the spawner is signalled or the run fails."""
        progress = Progress(self.config)
        asked_to_stop = {}  # reporting child -> when it was sent SIGTERM
        world_done_at = None
        try:
            while not all(child in self._ended for child in self.reporting):
                if self.received or self.failure:
                    self._ask_to_stop(self.reporting, asked_to_stop)
                elif (
                    world_done_at is not None
                    and time.monotonic() - world_done_at > CHILD_STOP_TIMEOUT_S
                ):
                    self._ask_to_stop(
                        self.reporting, asked_to_stop
                    )  # they missed the end; take what they have
                self._kill_the_deaf(asked_to_stop)
                try:
                    child, line = self.lines.get(timeout=0.2)
                except queue.Empty:
                    child, line = None, ""
                if line is None:
                    self._ended.add(child)
                    if child.result is None and child in self.reporting and not self.received:
                        self.failure = self.failure or (
                            f"the {child.name} process exited with status {child.proc.wait()} "
                            "before reporting a "
                            f"result; see {child.log}"
                        )
                    if child in self.viewers and not self.received:
                        tqdm.write(
                            f"{PROG}: the live view exited with status {child.proc.wait()}; the "
                            f"run goes on without it (see {child.log})",
                            file=sys.stderr,
                        )
                elif line:
                    message = json.loads(line)
                    if "progress" in message:
                        self.started = True
                        child.last_progress = p = message["progress"]
                        mission = (
                            f"{p['phase']}, burning {p['burning_area_m2'] or 0:.0f} m^2"
                            if p.get("phase")
                            else ""
                        )
                        progress.update(
                            p["sim_time_s"], p["collisions"], p["flying"], p["lost"], mission
                        )
                    else:
                        child.result = message["result"]
                        if child is self.world:
                            world_done_at = time.monotonic()
                self._watch_hosts()
        finally:
            progress.close()

    def _ask_to_stop(self, children, asked: dict) -> None:
        """SIGTERM: each reporting child answers with its results so far."""
        for child in children:
            if child not in asked and child.proc.poll() is None:
                child.proc.send_signal(signal.SIGTERM)
            asked.setdefault(child, time.monotonic())

    def _kill_the_deaf(self, asked: dict) -> None:
        """Kills a child still running CHILD_STOP_TIMEOUT_S after its SIGTERM
        (frozen, or stuck in its middleware's shutdown): the run ends with
        what the others reported instead of waiting for it forever."""
        for child, at in asked.items():
            if child.proc.poll() is None and time.monotonic() - at > CHILD_STOP_TIMEOUT_S:
                tqdm.write(
                    f"{PROG}: the {child.name} process did not stop within "
                    f"{CHILD_STOP_TIMEOUT_S:.0f} s of SIGTERM; killed it (see {child.log})",
                    file=sys.stderr,
                )
                child.proc.kill()
                asked[child] = math.inf

    def _watch_hosts(self) -> None:
        for k, host in enumerate(self.hosts):
            if host.proc.poll() is None or host in self._ended:
                continue
            self._ended.add(host)
            if host.result is not None:
                continue
            if not self.started and not self.received:
                self.failure = self.failure or (
                    f"drone host {k} exited with status {host.proc.returncode} during "
                    f"start-up; see {host.log}"
                )
            else:
                tqdm.write(
                    f"{PROG}: drone host {k} ({host.proc.pid}) exited with status "
                    f"{host.proc.returncode}; "
                    "its drones will be declared lost",
                    file=sys.stderr,
                )

    def stop(self) -> None:
        for child in [*self.viewers, *self.hosts, *self.reporting]:
            child.stop()
        self._drain()  # what the children printed as they stopped (the hosts' peak memory)

    def _drain(self) -> None:
        """Takes the result lines the children printed while being stopped."""
        deadline = time.monotonic() + CHILD_STOP_TIMEOUT_S
        while (
            not all(child in self._ended for child in self.children)
            and time.monotonic() < deadline
        ):
            try:
                child, line = self.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            if line is None:
                self._ended.add(child)
            elif line and "result" in (message := json.loads(line)):
                child.result = message["result"]

    def results(self) -> dict:
        """The world's results (or, if it died, its last progress), the
        mission's parts, every process's peak memory, and the failure."""
        world, progress = self.world.result, self.world.last_progress
        if world is None and not (self.received or self.failure):
            raise RuntimeError("the world ended without results")
        result = SignalWorld.from_config(self.config).summary(
            self.config["freq"], 0.0, completed=False
        )
        result.update(resends=0, first_tick_epoch=None, interrupted=bool(self.received))
        if world is not None:
            result.update(world)
        elif progress is not None:  # it died mid-run: what it last said
            result.update(
                collisions=progress["collisions"],
                ticks=progress["tick"],
                sim_time_s=progress["sim_time_s"],
                mission_duration_s=progress["sim_time_s"],
                trajectory_digest=None,
                resends=None,
            )
        elif not self.received:
            raise RuntimeError(self.failure)
        result["processes"] = self.processes
        result["peak_rss_mb"] = {
            child.name: (child.result or {}).get("peak_rss_mb") for child in self.reporting
        }
        result["peak_rss_mb"]["hosts"] = [(h.result or {}).get("peak_rss_mb") for h in self.hosts]
        for viewer in self.viewers:
            result["peak_rss_mb"][viewer.name] = (viewer.result or {}).get("peak_rss_mb")
        for child in self.reporting[1:]:
            part = dict(child.result or {})
            result["interrupted"] = result["interrupted"] or part.pop("interrupted", True)
            for key in ("tick", "peak_rss_mb"):
                part.pop(key, None)
            result.update(part)
        if self.failure:
            result["failure"] = self.failure
        return result


def run_ros(config: dict, args, output: Path, domain_lock, received: list) -> dict:
    shm_before = shm_files()
    remote = args.remote_drones or range(0)
    local = config["drones"] - len(remote)
    if remote:
        print(
            f"{PROG}: drones {remote.start}-{remote.stop - 1} wait for their host on another "
            f"machine: stig-drone-host --config {(output / 'scenario.yaml').resolve()} "
            f"--drones {remote.start}-{remote.stop - 1} (same ROS_DOMAIN_ID; they are lost "
            f"after lockstep.startup_timeout_s = {config['lockstep']['startup_timeout_s']:g} s)",
            file=sys.stderr,
            flush=True,
        )
    foxglove = None if args.foxglove is None else (args.foxglove_host, args.foxglove)
    if foxglove is not None:
        print(
            f"{PROG}: live view at ws://{foxglove[0]}:{foxglove[1]} (Foxglove: open a connection, "
            "Foxglove WebSocket; layout docs/foxglove/stig_swarm_layout.json); RViz: "
            "docs/rviz/stig_swarm.rviz",
            file=sys.stderr,
            flush=True,
        )
    run = RosRun(
        config,
        output / "scenario.yaml",
        output,
        min(args.processes or default_processes(local), local),
        args.real_time,
        domain_lock,
        received,
        remote,
        foxglove,
    )
    try:
        run.follow()
    finally:
        run.stop()
        remove_stale_shm(shm_before)
    result = run.results()
    if run.failure:
        tqdm.write(f"{PROG}: error: {run.failure}", file=sys.stderr)
    return result


def run_inprocess_engine(config: dict, output: Path, received: list) -> dict:
    progress = Progress(config)
    first_tick = time.time()
    last = [0.0]

    def on_progress(world, status):
        now = time.monotonic()
        if now - last[0] > 0.2:
            last[0] = now
            progress.update(
                world.tick / config["freq"],
                world.collisions.count,
                len(world.flying),
                int(world.lost.sum()),
                status(),
            )

    try:
        result = run_inprocess(
            config,
            on_progress,
            stop_requested=lambda: bool(received),
            trajectory=output / TRAJECTORY,
            record=output / SNAPSHOTS,
        )
    finally:
        progress.close()
    result["first_tick_epoch"] = first_tick
    result["processes"] = 1
    result["peak_rss_mb"] = {"spawner": peak_rss_mb()}
    return result


def write_results(path: Path, results: dict) -> None:
    """Written whole or not at all: a reader never sees half a file."""
    tmp = path.with_suffix(".json.tmp")
    try:
        tmp.write_text(json.dumps(results, indent=2) + "\n")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def print_summary(results: dict, path: Path) -> None:
    v, f, c, t = (
        results["speed"],
        results["freq"],
        results["collisions"],
        results["mission_duration_s"],
    )
    state = (
        "interrupted"
        if results["interrupted"]
        else ("completed" if results["completed"] else "not completed")
    )
    rate = results["ticks"] / results["wall_time_s"] if results["wall_time_s"] else float("nan")
    print(
        f"{results['scenario']}: {results['drones']} drones, engine {results['engine']} "
        f"({results['processes']} process{'es' if results['processes'] > 1 else ''}), {state}"
    )
    print(
        f"  v = {v:g} m/s, f = {f:g} Hz, f/v = {f / v:.2f} 1/m: collisions C = {c}, duration T = "
        f"{t:.2f} s, "
        f"C/T = {c / t if t else 0:.3f} 1/s"
    )
    startup = (
        "never started"
        if results["startup_s"] is None
        else f"startup {results['startup_s']:.2f} s"
    )
    print(
        f"  landed {results['landed']}, lost {len(results['lost_drones'])}; {results['ticks']} "
        "ticks in "
        f"{results['wall_time_s']:.2f} s ({rate:.0f} ticks/s, "
        f"{results['real_time_factor'] or 0:.1f}x real time), "
        f"{startup}"
    )
    if "phases" in results:
        phases = ", ".join(f"{p['phase']} {p['start_s']:.1f} s" for p in results["phases"])
        if "fire_extinguished" not in results:
            fire = "the fire's state unknown (its process reported nothing)"
        elif results["fire_extinguished"]:
            fire = "fire extinguished"
        else:
            fire = f"fire NOT extinguished ({results['burning_area_m2']:.0f} m^2 burning)"
        print(
            f"  phases: {phases}; {fire}; {results['water_drops']} water drops, "
            f"{results['recharges']} recharges"
        )
    pictures = "trajectories.png and mission.png" if "phases" in results else "trajectories.png"
    if (path.parent / ANIMATION).exists():
        pictures += f", {ANIMATION}"
    print(f"  results: {path} (and {pictures}, recording/ for ros2 bag and Foxglove, beside it)")


def prepare_output(config: dict, output: Path) -> None:
    """The output folder with the run's scenario.yaml in it; OSError if it cannot be written."""
    output.mkdir(parents=True, exist_ok=True)
    save_config(config, output / "scenario.yaml")


def main(argv=None) -> int:
    launch_time = time.time()
    args = parse_args(argv)
    overrides = {
        "drones": args.drones,
        "speed": args.speed,
        "freq": args.freq,
        "max_sim_time": args.max_sim_time,
        "seed": args.seed,
        "dimensions": args.dimensions,
        "swarm": {"avoidance": args.ca},
    }
    try:
        config = load_scenario(args.scenario, overrides)
    except ScenarioError as err:
        return fail(str(err))
    if config["swarm"]["avoidance"] != "stigmergy" and args.engine == "ros":
        # A drone node knows only its own samples; the baselines need the whole swarm in one
        # process.
        return fail(
            f"collision avoidance '{config['swarm']['avoidance']}' runs on --engine inprocess only"
        )
    if args.remote_drones is not None:
        try:
            args.remote_drones = parse_drone_range(args.remote_drones)
        except ValueError:
            return fail(f"--remote-drones: not a drone range like 50-99: {args.remote_drones!r}")
        if args.remote_drones.stop > config["drones"] or args.engine != "ros":
            return fail(
                f"--remote-drones {args.remote_drones.start}-{args.remote_drones.stop - 1} needs "
                f"--engine ros and drones among the scenario's {config['drones']}"
            )
    if args.foxglove is not None:
        if args.engine != "ros":
            return fail("--foxglove serves the graph's topics: it needs --engine ros")
        problem = port_problem(args.foxglove_host, args.foxglove)
        if problem:
            return fail(f"--foxglove {args.foxglove}: {problem}")
    local = config["drones"] - len(args.remote_drones or ())
    if args.processes is not None and not 1 <= args.processes <= max(1, local):
        return fail(
            f"--processes must be between 1 and the number of drones this machine hosts "
            f"({local}), got {args.processes}"
        )
    domain_lock = None
    if args.engine == "ros":
        try:
            domain_lock = take_domain_lock()
        except DomainBusy as err:
            return fail(str(err))
        if graph_already_running():
            return fail(
                f"another graph is running on ROS_DOMAIN_ID={domain_id()} (a /clock publisher "
                "was found); "
                "stop it, or give this run its own ROS_DOMAIN_ID"
            )
    output = (
        args.output
        or Path("runs")
        / f"{config['scenario']}-n{config['drones']}-{time.strftime('%Y%m%d-%H%M%S')}"
    )
    try:
        prepare_output(config, output)
    except OSError as err:
        return fail(f"cannot write to output folder {output}: {err.strerror or err}")

    received = []

    def on_signal(signum, _frame):
        received.append(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    try:
        if args.engine == "ros":
            summary = run_ros(config, args, output, domain_lock, received)
        else:
            summary = run_inprocess_engine(config, output, received)
    except RuntimeError as err:
        return fail(str(err))
    first_tick = summary.pop("first_tick_epoch", None)
    summary["startup_s"] = None if first_tick is None else first_tick - launch_time
    results = {
        "drones": config["drones"],
        "speed": config["speed"],
        "freq": config["freq"],
        "scenario": args.scenario,
        "engine": args.engine,
        "seed": config["seed"],
        "dimensions": config["dimensions"],
        "avoidance": config["swarm"]["avoidance"],
        **summary,
    }
    results["interrupted"] = bool(received) or summary.get("interrupted", False)
    path = output / "results.json"
    write_results(path, results)
    timeline = None
    if (output / SNAPSHOTS).exists():
        plot_mission(config, load_snapshots(output / SNAPSHOTS), results, output / MISSION_PICTURE)
        timeline = load_timeline(output / SNAPSHOTS)
        (output / SNAPSHOTS).unlink()
    if (output / TRAJECTORY).exists():
        trajectory = np.load(output / TRAJECTORY)
        plot_trajectories(config, trajectory, results, output / "trajectories.png")
        shutil.rmtree(
            output / RECORDING, ignore_errors=True
        )  # a re-run into the same folder replaces it
        write_recording(
            output / RECORDING, config, trajectory, timeline, completed=results["completed"]
        )
        (output / ANIMATION).unlink(missing_ok=True)
        if args.animation:
            write_animation(output / RECORDING, output / ANIMATION, progress=sys.stderr.isatty())
    print_summary(results, path)
    if received:
        return 128 + received[0]
    return 1 if "failure" in results else 0


if __name__ == "__main__":
    sys.exit(main())
