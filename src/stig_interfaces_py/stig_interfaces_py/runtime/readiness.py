"""The start-up handshake: no lockstep message is sent before the reader it
is for has matched its writer.

DDS matches the two ends of a topic independently, and a best-effort sample
that reaches a reader before the reader has matched its writer is dropped;
so "my writer sees your reader" is not enough. Each participant therefore
checks the ends it owns (its readers' writers and its writers' readers) and,
once they have all matched, says so once on /lockstep/ready
(diagnostic_msgs/DiagnosticStatus: name its node, message "ready", values
role and, for a drone host, the drone ids "first-last"; signed as every
lockstep message is, runtime/signing.py). The fire, the
hosts and the world (once it can compute a tick) announce; the supervisor
starts the mission's first tick only once every host, the fire and the
world have; the world starts tick 0 only once every host has, and, on the
mission, the supervisor has published the phase of tick 0.
"""

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.diagnostics import status_values

HOST, FIRE, WORLD = "host", "fire", "world"


def drone_range_text(ids) -> str:
    return f"{int(ids[0])}-{int(ids[-1])}"


def parse_drone_range(text: str) -> range:
    """'0-24' -> range(0, 25); '7' -> range(7, 8); ValueError if it is not one."""
    first, _, last = text.partition("-")
    ids = range(int(first), int(last or first) + 1)
    if len(ids) == 0 or ids.start < 0:
        raise ValueError(f"empty or negative drone range: {text!r}")
    return ids


class Announcement:
    """Announces a participant once `matched()` holds; call `poll()` until `sent`."""

    def __init__(self, node, role: str, matched, signing, drones=None, writers: int = 1):
        self._publisher = signing.publisher(
            node, DiagnosticStatus, topics.LOCKSTEP_READY, qos.ready(writers)
        )
        values = [KeyValue(key="role", value=role)]
        if drones is not None:
            values.append(KeyValue(key="drones", value=drone_range_text(drones)))
        self._message = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=node.get_fully_qualified_name(),
            message="ready",
            values=values,
        )
        self._matched = matched
        self.sent = False

    def poll(self) -> None:
        if not self.sent and self._matched():
            self._publisher.publish(self._message)
            self.sent = True


class Roster:
    """Who has announced: the drones whose hosts are ready, the fire and the world."""

    def __init__(self, node, drones: int, signing):
        self.drones = np.zeros(drones, dtype=bool)
        self.hosts: set[str] = set()
        self.fire = False
        self.world = False
        self._node = node
        signing.subscription(
            node,
            DiagnosticStatus,
            topics.LOCKSTEP_READY,
            self._on_ready,
            qos.ready(drones + 2),
            raw=False,
        )

    def unknown_writers(self, topic: str) -> set[str]:
        """The nodes writing on `topic` that are not hosts that announced
        themselves (rclpy does not tell a callback which writer a message
        came from, so these are reported instead). A writer whose node is
        not discovered in full yet is left out."""
        writers = {
            f"{w.node_namespace.rstrip('/')}/{w.node_name}"
            for w in self._node.get_publishers_info_by_topic(topic)
            if not w.node_name.startswith("_NODE_NAME_UNKNOWN")
        }
        return writers - self.hosts

    def _on_ready(self, msg: DiagnosticStatus) -> None:
        values = status_values(msg)
        if msg.message != "ready" or values.get("role") not in (HOST, FIRE, WORLD):
            return
        if values["role"] in (FIRE, WORLD):
            setattr(self, values["role"], True)
            return
        try:
            ids = parse_drone_range(values.get("drones", ""))
        except ValueError:
            ids = range(0)
        if ids.stop > len(self.drones) or not len(ids):
            self._node.get_logger().error(
                f"ignored a ready announcement from {msg.name}: drones {values.get('drones')!r} "
                f"are not among this graph's {len(self.drones)}"
            )
            return
        self.drones[ids.start : ids.stop] = True
        self.hosts.add(msg.name)
