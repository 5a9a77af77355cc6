"""One ROS process: nodes on one EventsExecutor, spun until done or signalled.

Processes that the spawner reads speak JSON lines on stdout (`emit`):
{"progress": ...} while running, one {"result": ...} at the end. Logs go to
stderr.
"""

import json
import os
import signal
import sys
from contextlib import contextmanager

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

# Set by the spawner: the CPUs ("1" or "0,2") this process keeps to once it spins.
CPUS_VARIABLE = "STIG_SWARM_CPUS"


class NodeProcess:
    def __init__(self, executor):
        self.executor = executor
        self.nodes = []
        self.interrupted = False

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin(self, until=lambda: False, after_each=lambda: None) -> None:
        """Runs callbacks until `until()` holds or SIGINT/SIGTERM arrives;
        `after_each()` runs after every callback and every idle 0.01 s. The
        process first keeps to the CPUs in CPUS_VARIABLE, if the spawner set it.

        Bounded spin_once calls return often enough for Python's signal
        handlers to run; EventsExecutor.spin() (rclpy 7.1.6) busy-loops without
        running callbacks, and does not return on rclpy's own handlers.
        """
        cpus = os.environ.get(CPUS_VARIABLE)
        if cpus:
            os.sched_setaffinity(0, {int(cpu) for cpu in cpus.split(",")})
        while not self.interrupted and not until():
            self.executor.spin_once(timeout_sec=0.01)
            after_each()


@contextmanager
def node_process(args=None):
    """Initialises rclpy, yields a NodeProcess, destroys everything at exit."""
    executor = None
    process = None

    def on_signal(*_):
        process.interrupted = True

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        executor = EventsExecutor()
        process = NodeProcess(executor)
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
