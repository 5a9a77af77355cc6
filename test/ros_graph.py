"""A ROS graph in one test process: nodes on a private context and one
EventsExecutor, spun with bounded waits; everything made is destroyed in
teardown; the context is on the test module's own domain (conftest)."""

import time

import pytest
import rclpy
from rclpy.experimental import EventsExecutor

from stig_interfaces_py.runtime.signing import Signing
from stig_swarm_drone.host import host_nodes, process_nodes


class Graph:
    def __init__(self, context):
        self.context = context
        self.executor = EventsExecutor(context=context)
        self.nodes = []
        self.hosts = []
        self.shards = []  # each host's field shard, in the order of self.hosts
        self.pollers = []  # what a process runs between callbacks (readiness announcements)

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def node(self, name):
        return self.add(rclpy.create_node(name, context=self.context))

    def host(self, config, ids):
        """A drone host of the scenario's kind, as `python -m stig_swarm_drone.host` makes it."""
        host, shard = host_nodes(config, ids, Signing(None, config["freq"]), context=self.context)
        self.hosts.append(host)
        self.shards.append(shard)
        for node in process_nodes(host, shard):
            self.add(node)
        return host

    def spin_until(self, condition, timeout_s):
        deadline = time.monotonic() + timeout_s
        while not condition():
            assert time.monotonic() < deadline, "timed out"
            self.spin_once()

    def spin_once(self):
        self.executor.spin_once(timeout_sec=0.01)
        for host in self.hosts:
            host.poll()
        for poll in self.pollers:
            poll()

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.spin_once()

    def destroy(self):
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def graph(ros_context):
    g = Graph(ros_context)
    try:
        yield g
    finally:
        g.destroy()
