"""Serialized messages published through raw_writer: rclpy's publish_raw
where its binding has it, Publisher.publish where it has not, and the
reader gets the same bytes either way; InProcessWriters knows which of its
topics something beyond its one subscriber in the process listens to."""

import time

import numpy as np
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import Image

from stig_interfaces_py.runtime.publishing import InProcessWriters, raw_writer
from stig_interfaces_py.wire import qos
from stig_interfaces_py.wire.images import encode_stencil

DEADLINE_S = 30.0


class WithoutRawPublish:
    """A publisher whose binding has no publish_raw (as a binding without it would be)."""

    def __init__(self, publisher):
        self._publisher = publisher
        self.handle = object()
        self.published = []

    def publish(self, msg) -> None:
        self.published.append(msg)
        self._publisher.publish(msg)


@pytest.fixture
def link(ros_context):
    """A publisher and a reader of raw Images on one topic, matched."""
    node = rclpy.create_node("raw_writer_test", context=ros_context)
    executor = EventsExecutor(context=ros_context)
    executor.add_node(node)
    received = []
    publisher = node.create_publisher(Image, "/raw_writer_test", qos.PHASE)
    node.create_subscription(Image, "/raw_writer_test", received.append, qos.PHASE, raw=True)
    deadline = time.monotonic() + DEADLINE_S
    while publisher.get_subscription_count() == 0:
        assert time.monotonic() < deadline, "the reader never matched"
        executor.spin_once(timeout_sec=0.05)
    try:
        yield publisher, executor, received
    finally:
        executor.shutdown()
        node.destroy_node()


def delivered(executor, received: list, count: int) -> list:
    deadline = time.monotonic() + DEADLINE_S
    while len(received) < count:
        assert time.monotonic() < deadline, f"received {len(received)} of {count}"
        executor.spin_once(timeout_sec=0.05)
    return received


def test_a_publisher_with_rclpys_binding_writes_through_publish_raw(link):
    publisher, executor, received = link
    write = raw_writer(publisher)
    assert write == publisher.handle.publish_raw
    raw = encode_stencil(np.arange(9.0).reshape(3, 3), 17)
    write(raw)
    assert delivered(executor, received, 1) == [raw]


def test_without_publish_raw_it_falls_back_to_publish_and_the_bytes_arrive_alike(link):
    publisher, executor, received = link
    plain = WithoutRawPublish(publisher)
    write = raw_writer(plain)
    raw = encode_stencil(np.arange(9.0).reshape(3, 3), 18)
    write(raw)
    assert plain.published == [raw]
    assert delivered(executor, received, 1) == [raw]


def test_in_process_writers_mark_the_topics_that_another_subscriber_listens_to(ros_context):
    """Each topic has its subscriber in the process; a listener elsewhere
    (a node of another context, as `ros2 topic echo` is) marks its topic
    while it is there, and the writer's message reaches it."""
    node = rclpy.create_node("in_process_writers_test", context=ros_context)
    executor = EventsExecutor(context=ros_context)
    executor.add_node(node)
    names = [f"/in_process_writers_test_{k}" for k in range(3)]
    writers = InProcessWriters(node, Image, names, qos.LOCKSTEP)
    for name in names:
        node.create_subscription(Image, name, lambda _raw: None, qos.LOCKSTEP, raw=True)
    elsewhere = rclpy.Context()
    rclpy.init(context=elsewhere, domain_id=ros_context.get_domain_id())
    listener_executor = EventsExecutor(context=elsewhere)
    listener = rclpy.create_node("listener", context=elsewhere)
    listener_executor.add_node(listener)
    heard = []

    def spin_until(condition) -> None:
        deadline = time.monotonic() + DEADLINE_S
        while not condition():
            assert time.monotonic() < deadline, "timed out"
            executor.spin_once(timeout_sec=0.01)
            listener_executor.spin_once(timeout_sec=0.01)

    try:
        spin_until(writers.matched)
        assert not writers.outside.any()
        subscription = listener.create_subscription(
            Image, names[1], heard.append, qos.LOCKSTEP, raw=True
        )
        spin_until(lambda: writers.outside[1])
        assert writers.outside.tolist() == [False, True, False]
        raw = encode_stencil(np.ones((3, 3)), 5)

        def written_and_heard() -> bool:
            writers.writers[1](raw)  # best effort: a first message after matching can be lost
            return bool(heard)

        spin_until(written_and_heard)
        assert set(heard) == {raw}
        listener.destroy_subscription(subscription)
        spin_until(lambda: not writers.outside[1])
    finally:
        listener_executor.shutdown()
        listener.destroy_node()
        rclpy.try_shutdown(context=elsewhere)
        executor.shutdown()
        node.destroy_node()
