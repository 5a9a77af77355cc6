"""The graph's processes, supervised: each started as a child of the
spawner, its JSON lines followed, stopped in order when the run ends,
fails or is interrupted.

No child outlives the spawner: each asks the kernel to terminate it if the
spawner dies (stig_interfaces_py.runtime.process). A reporting child (the
world, the supervisor, the fire) answers SIGTERM with its results so far;
one still running CHILD_STOP_TIMEOUT_S after it is killed, so a run never
waits on a frozen process."""

import json
import math
import queue
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from stig_bringup.spawner.deployment import child_cpus, child_environment, host_ranges
from stig_bringup.spawner.outputs import PROG, SNAPSHOTS, TRAJECTORY
from stig_bringup.spawner.progress import Progress
from stig_interfaces_py.model.choices import ScenarioKind
from stig_interfaces_py.runtime.graph_lock import LOCK_FD_VARIABLE
from stig_interfaces_py.runtime.process import CPUS_VARIABLE
from stig_interfaces_py.wire.signatures import Refusal
from stig_signal_world.world import SignalWorld

# The process that runs several of the graph's executables (container.py).
CONTAINER = "stig_bringup.spawner.container"
# What a drone host's result holds beside every process's entries
# (stig_swarm_drone.host.start): the supervisor's process, which also hosts
# drones, leaves them out of the run's results.
HOST_RESULT_KEYS = ("drones", "dropped", "field_ticks", "field_rejected")

CHILD_STOP_TIMEOUT_S = 10.0


def stop_process(proc: subprocess.Popen, sig=signal.SIGTERM) -> None:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(CHILD_STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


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
        output: Path,
        processes: int,
        real_time: bool,
        domain_lock,
        received: list,
        remote: range = range(0),
        foxglove: tuple[str, int] | None = None,
        key_file: Path | None = None,
    ):
        self.config = config
        self.received = received
        self.logs = output / "logs"
        self.logs.mkdir(exist_ok=True)
        self.lines = queue.Queue()
        self.failure = None
        self.started = False  # the world has begun ticking
        self.processes = processes
        self._env = child_environment()
        self._config_file = output / "scenario.yaml"
        self._key = [] if key_file is None else ["--key-file", str(key_file)]
        self._host_ranges = host_ranges(config["drones"], processes, remote)
        mission = ScenarioKind.of(config).mission
        # The nodes that share a CPU share a process (container.py): on the
        # mission the fire runs in the world's, the supervisor in the first
        # drone host's (docs/design.md, "Processes").
        self.world = self._start(
            "world",
            *([CONTAINER, "--parts", "world,fire"] if mission else ["stig_signal_world"]),
            "--trajectory",
            str(output / TRAJECTORY),
            *(["--real-time"] if real_time else []),
            pass_fds=(domain_lock.fileno(),),
        )
        self.reporting = [self.world]
        ranges = [f"{ids.start}-{ids.stop - 1}" for ids in self._host_ranges]
        self.hosts = []
        if mission:
            with_host = ["--parts", "supervisor,host", "--drones", ranges[0]] if ranges else []
            supervisor = self._start(
                "supervisor",
                CONTAINER if ranges else "stig_mission.supervisor_node",
                "--snapshots",
                str(output / SNAPSHOTS),
                *with_host,
            )
            self.reporting.append(supervisor)
            self.hosts += [supervisor] if ranges else []
        self.hosts += [
            self._start(f"host_{k}", "stig_swarm_drone.host", "--drones", drones)
            for k, drones in enumerate(ranges)
            if k >= len(self.hosts)
        ]
        # The live view listens to the graph; it is stopped with the hosts and reports nothing.
        self.viewers = [
            self._start(
                "live_view", "stig_bringup.views.live_view", "--host", host, "--port", str(port)
            )
            for host, port in ([foxglove] if foxglove else [])
        ]
        self.children = list(dict.fromkeys([*self.reporting, *self.hosts, *self.viewers]))
        self._ended = set()

    def _start(self, name: str, module: str, *extra: str, pass_fds=()) -> Child:
        """The child `name`: `python -m module --config RUN/scenario.yaml *extra`."""
        env = dict(self._env)
        cpus = child_cpus(name, len(self._host_ranges))
        if cpus:
            env[CPUS_VARIABLE] = ",".join(map(str, sorted(cpus)))
        if pass_fds:
            env[LOCK_FD_VARIABLE] = str(pass_fds[0])
        return Child(
            name,
            [sys.executable, "-m", module, "--config", str(self._config_file), *self._key, *extra],
            self.logs / f"{name}.log",
            self.lines,
            env,
            pass_fds,
        )

    def follow(self) -> None:
        """Reads the children's lines until every reporting child has ended,
        stopping them when the spawner is signalled or the run fails."""
        progress = Progress(self.config)
        asked_to_stop = {}  # reporting child -> when it was sent SIGTERM
        world_done_at = None
        try:
            while not all(child in self._ended for child in self.reporting):
                world_over = (
                    world_done_at is not None
                    and time.monotonic() - world_done_at > CHILD_STOP_TIMEOUT_S
                )
                # On a failure or a signal, or when the others missed the world's
                # end: take what they have.
                if self.received or self.failure or world_over:
                    self._ask_to_stop(self.reporting, asked_to_stop)
                self._kill_the_deaf(asked_to_stop)
                try:
                    child, line = self.lines.get(timeout=0.2)
                except queue.Empty:
                    child, line = None, ""
                if line is None:
                    self._ended.add(child)
                    self._note_exit(child)
                elif line and self._take(child, json.loads(line), progress) is self.world:
                    world_done_at = time.monotonic()
        finally:
            progress.close()

    def _take(self, child: Child, message: dict, progress: Progress) -> Child | None:
        """A child's JSON line: progress (shown) or its result; returns the
        child if it reported its result."""
        if "progress" not in message:
            child.result = message["result"]
            self.failure = self.failure or child.result.get("failure")  # a drone host's rule
            return child
        self.started = True
        child.last_progress = p = message["progress"]
        mission = (
            f"{p['phase']}, burning {p['burning_area_m2'] or 0:.0f} m^2" if p.get("phase") else ""
        )
        progress.update(p["sim_time_s"], p["collisions"], p["flying"], p["lost"], mission)
        return None

    def _note_exit(self, child: Child) -> None:
        """A child's output ended (so every line it printed has been taken):
        a reporting child without a result fails the run; so does a drone
        host that dies during start-up, while one that dies later leaves its
        drones lost; a live view that dies leaves the run going."""
        if self.received:
            return
        if child in self.hosts and child.result is None:
            self._host_died(child)
        if child.result is None and child in self.reporting:
            self.failure = self.failure or (
                f"the {child.name} process exited with status {child.proc.wait()} before "
                f"reporting a result; see {child.log}"
            )
        if child in self.viewers:
            tqdm.write(
                f"{PROG}: the live view exited with status {child.proc.wait()}; the run goes on "
                f"without it (see {child.log})",
                file=sys.stderr,
            )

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

    def _host_died(self, host: Child) -> None:
        k, status = self.hosts.index(host), host.proc.wait()
        if not self.started:
            self.failure = self.failure or (
                f"drone host {k} exited with status {status} during start-up; see {host.log}"
            )
        else:
            tqdm.write(
                f"{PROG}: drone host {k} ({host.proc.pid}) exited with status {status}; its "
                "drones will be declared lost",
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
        result["peak_rss_mb"]["hosts"] = [
            (h.result or {}).get("peak_rss_mb") for h in self.hosts if h not in self.reporting
        ]  # the supervisor's process, which hosts drones too, is under its name
        for viewer in self.viewers:
            result["peak_rss_mb"][viewer.name] = (viewer.result or {}).get("peak_rss_mb")
        for child in self.reporting[1:]:
            part = dict(child.result or {})
            result["interrupted"] = result["interrupted"] or part.pop("interrupted", True)
            for key in ("peak_rss_mb", *(HOST_RESULT_KEYS if child in self.hosts else ())):
                part.pop(key, None)
            result.update(part)
        refused = Counter()
        for child in self.children:
            refused.update((child.result or {}).get("rejected_by_reason", {}))
        result["rejected_by_reason"] = {reason.value: refused[reason.value] for reason in Refusal}
        if self.failure:
            result["failure"] = self.failure
        return result
