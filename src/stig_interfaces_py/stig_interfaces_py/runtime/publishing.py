"""Publishing serialized messages."""

from collections.abc import Callable
from functools import partial

import numpy as np
from rclpy.event_handler import PublisherEventCallbacks, QoSPublisherMatchedInfo
from rclpy.node import Node
from rclpy.publisher import Publisher


def raw_writer(publisher: Publisher) -> Callable[[bytes], None]:
    """A function that publishes a serialized message on `publisher`.

    rclpy's binding of the publisher (`Publisher.handle`) has `publish_raw`,
    which Publisher.publish calls for bytes after a type check and inside a
    use count of the handle: skipping those is a tenth of what a signal
    costs the world (docs/performance.md). The binding is not rclpy's
    documented API, so where it has no publish_raw this is
    Publisher.publish. The caller must not use the function once the
    publisher is destroyed (the world keeps its publishers until it has
    stopped spinning)."""
    publish_raw = getattr(getattr(publisher, "handle", None), "publish_raw", None)
    return publish_raw if callable(publish_raw) else publisher.publish


class InProcessWriters:
    """A publisher on each of `topic_names`, each topic with one subscriber
    in this process, and which topics have other subscribers besides it.

    rclpy has no intra-process delivery of its own (rclcpp's
    use_intra_process_comms): a message to a node of the same process still
    costs a DDS publish and take, about what the in-process engine spends on
    a drone's whole tick (docs/performance.md). The owner of these writers
    hands a message over to the subscriber in the process itself, and
    publishes through DDS (`writers`) only to a topic marked in `outside`
    (`ros2 topic echo`, a recorder, another machine's node), whose
    subscriber in the process then takes it from its reader as usual.
    `outside` follows the publishers' matched events, so it needs an
    executor that spins `node`."""

    def __init__(self, node: Node, msg_type, topic_names: list[str], qos_profile):
        self.outside = np.zeros(len(topic_names), dtype=bool)
        self.publishers = [
            node.create_publisher(
                msg_type,
                name,
                qos_profile,
                event_callbacks=PublisherEventCallbacks(matched=partial(self._matched, k)),
            )
            for k, name in enumerate(topic_names)
        ]
        # The node destroys these publishers only once it has stopped spinning.
        self.writers = [raw_writer(publisher) for publisher in self.publishers]

    def _matched(self, k: int, info: QoSPublisherMatchedInfo) -> None:
        self.outside[k] = info.current_count > 1  # more than the one in this process

    def matched(self) -> bool:
        """Every topic's subscriber in the process has matched (a graph
        that shows it, as `ros2 topic info` does)."""
        return all(publisher.get_subscription_count() > 0 for publisher in self.publishers)
