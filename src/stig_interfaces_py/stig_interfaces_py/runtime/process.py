"""One ROS process of the graph: its command line, its nodes on one
EventsExecutor, spun until done or signalled, and what it tells its parent.

    <executable> --config RUN/scenario.yaml [--key-file RUN/lockstep.key]
                 [its own options] [--ros-args ...]

`--ros-args` (remaps, `-p name:=value`, `--log-level`) goes to rclpy. Every
process that the spawner reads speaks JSON lines on stdout (`emit`):
{"progress": ...} while running, one {"result": ...} at the end, which
always holds the process's own peak memory and the lockstep messages it
refused, by reason (runtime/signing.py). Logs go to stderr.

A child of the spawner dies with it: it asks the kernel for SIGTERM when its
parent exits (prctl PR_SET_PDEATHSIG, set in the child itself, so the
spawner needs no preexec_fn, which is unsafe once it runs threads) and
checks that the parent is still the one that started it.
"""

import argparse
import ctypes
import json
import os
import signal
import sys
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.utilities import remove_ros_args

from stig_interfaces_py.model.config import ScenarioError, load_config
from stig_interfaces_py.runtime.signing import KeyFileError, Signing

# Set by the spawner: the CPUs ("1" or "0,2") this process keeps to once it spins.
CPUS_VARIABLE = "STIG_SWARM_CPUS"
# Set by the spawner: its pid; a child whose parent is no longer that process exits.
PARENT_VARIABLE = "STIG_SWARM_PARENT_PID"
_PR_SET_PDEATHSIG = 1
# How long the executor runs callbacks before NodeProcess.spin checks `until`
# and runs `between_spins`.
SPIN_PERIOD_S = 0.01


class UsageError(ValueError):
    """A node process cannot run as asked; the message names the problem."""


class NodeProcess:
    def __init__(self, executor, signing=None):
        self.executor = executor
        self.signing = signing  # the lockstep's key for every node of the process (None: unsigned)
        self.nodes = []
        self.interrupted = False
        self._never = Future()  # bounds each spin by its timeout alone

    def add(self, node):
        """Keeps `node` on the executor until the process ends."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin(self, until=lambda: False, between_spins=lambda: None) -> None:
        """Runs callbacks until `until()` holds or SIGINT/SIGTERM arrives;
        `between_spins()` runs after every SPIN_PERIOD_S of callbacks or
        idling. The process first keeps to the CPUs in CPUS_VARIABLE, if the
        spawner set it.

        The executor runs the callbacks that come within a period back to
        back (spin_until_future_complete on a future that nothing completes):
        a spin_once per callback returned to Python, checked the context and
        polled the process for every message. Bounded calls return often
        enough for Python's signal handlers to run; EventsExecutor.spin()
        (rclpy 7.1.6) busy-loops without running callbacks, and does not
        return on rclpy's own handlers.
        """
        cpus = os.environ.get(CPUS_VARIABLE)
        if cpus:
            os.sched_setaffinity(0, {int(cpu) for cpu in cpus.split(",")})
        while not self.interrupted and not until():
            self.executor.spin_until_future_complete(self._never, timeout_sec=SPIN_PERIOD_S)
            between_spins()


@dataclass
class Part:
    """What one executable's body put on a process, so that several share
    one (the spawner composes the nodes that share a CPU, as a ROS 2
    component container does): `finish(error)` returns its result once the
    spinning ended (`error`: one of `stops` that ended it, else None);
    `done()`, if given, says when it needs the process no longer (a part
    without it runs until the process is signalled or the others are done);
    `poll()` runs between spins."""

    finish: Callable[[BaseException | None], dict]
    done: Callable[[], bool] | None = None
    poll: Callable[[], None] = lambda: None
    stops: tuple[type[BaseException], ...] = ()


def spin_parts(process: NodeProcess, parts: list[Part]) -> dict:
    """Spins the parts' nodes until every part that ends is done (or the
    process is signalled, or one of their `stops` is raised), and returns
    their results in one dict."""
    ending = [part.done for part in parts if part.done is not None]
    stops = tuple(error for part in parts for error in part.stops)

    def poll() -> None:
        for part in parts:
            part.poll()

    error = None
    try:
        process.spin(
            until=lambda: bool(ending) and all(done() for done in ending), between_spins=poll
        )
    except stops as raised:
        error = raised
    result = {}
    for part in parts:
        result.update(part.finish(error if isinstance(error, part.stops) else None))
    return result


def _die_with_parent() -> None:
    parent = os.environ.get(PARENT_VARIABLE)
    if parent is None:
        return
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != int(parent):  # the parent died before the request took effect
        sys.exit(1)


@contextmanager
def node_process(args=None, signing=None):
    """Initialises rclpy, yields a NodeProcess, destroys everything at exit.
    SIGINT and SIGTERM, even during rclpy.init, only mark it interrupted."""
    interrupted = []

    def on_signal(*_):
        interrupted.append(True)
        if process is not None:
            process.interrupted = True

    process = None
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    _die_with_parent()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    executor = None
    try:
        executor = EventsExecutor()
        process = NodeProcess(executor, signing)
        process.interrupted = bool(interrupted)
        yield process
    finally:
        for node in process.nodes if process else []:
            node.destroy_node()
        if executor is not None:
            executor.shutdown()
        rclpy.try_shutdown()


def emit(kind: str, payload: dict) -> None:
    sys.stdout.write(json.dumps({kind: payload}) + "\n")
    sys.stdout.flush()


def peak_rss_mb() -> float:
    """This process's peak resident memory (VmHWM), MiB. Not getrusage's
    ru_maxrss: Linux keeps that across exec, so a child would report at
    least its parent's size when it forked."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    raise RuntimeError("/proc/self/status has no VmHWM")


def run_node_process(
    executable: str, description: str, body, argv=None, add_arguments=lambda parser: None
) -> int:
    """The main of a node process: parses `--config FILE` and the process's
    own options (the --ros-args part goes to rclpy), loads the scenario and
    calls `body(process, args, config)`, which makes the nodes, spins them
    and returns the result to emit (or None). Bad input (a scenario that
    does not load, a core that rejects it, a parameter that contradicts it)
    prints `executable: error: ...` and returns 2."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(
        prog=executable,
        description=description,
        epilog="ROS arguments go after --ros-args (remaps, -p name:=value, --log-level)",
    )
    parser.add_argument(
        "--config",
        required=True,
        help="resolved scenario YAML (spawn_swarm.py writes RUN/scenario.yaml)",
    )
    parser.add_argument(
        "--key-file",
        help="the run's lockstep key (spawn_swarm.py writes RUN/lockstep.key); without it the "
        "process signs nothing and takes unsigned messages",
    )
    add_arguments(parser)
    args = parser.parse_args(remove_ros_args([executable, *argv])[1:])
    try:
        config = load_config(args.config)
        signing = Signing.from_key_file(args.key_file, config["freq"])
        with node_process([executable, *argv], signing) as process:
            result = body(process, args, config)
            if result is not None:
                emit(
                    "result",
                    {
                        **result,
                        "interrupted": process.interrupted,
                        "peak_rss_mb": peak_rss_mb(),
                        "rejected_by_reason": signing.summary(),
                    },
                )
    except (ScenarioError, UsageError, KeyFileError) as err:
        print(f"{executable}: error: {err}", file=sys.stderr)
        return 2
    return 0


def declare_run_parameters(node, config: dict, config_file: str, **extra) -> None:
    """The run's settings as read-only parameters of `node` (so `ros2 param
    get /world freq` answers): the scenario file, its kind, N, v, f, and
    `extra`. They come from the scenario file; a `-p name:=value` that
    contradicts it is an error, not a silent override."""
    values = {
        "config": str(config_file),
        "scenario": config["scenario"],
        "drones": config["drones"],
        "speed": config["speed"],
        "freq": config["freq"],
        **extra,
    }
    for name, value in values.items():
        declared = node.declare_parameter(
            name,
            value,
            ParameterDescriptor(
                read_only=True, description=f"set by the scenario file {config_file}"
            ),
        ).value
        if declared != value:
            raise UsageError(
                f"parameter '{name}' comes from the scenario file ({value!r}); --ros-args -p "
                f"{name}:={declared!r} contradicts it: change the scenario file instead"
            )


# Per-drone nodes are lean: no rosout, parameter or type-description services
# (a fraction of a default node's memory and start-up: docs/performance.md).
LEAN_NODE = dict(
    enable_rosout=False,
    start_parameter_services=False,
    parameter_overrides=[Parameter("start_type_description_service", value=False)],
)
