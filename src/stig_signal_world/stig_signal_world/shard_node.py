"""A field shard: the radio emulation beside a drone host's drones.

One shard node per drone host process (/field_shard_FFF_LLL, for the host's
first and last drone) reads the world's tick on /lockstep/field (every
asked drone's pose and flags, signed) and computes the signals of its own
drones only, with the same RadioField the world's in-process engine uses
(any split of the drones reads the same bits), then sends each on the
drone's own /drone_NNN/signal. Its drones' nodes are in the same process,
so their signals' values go to their host directly, as rclcpp's
intra-process delivery hands a message over (runtime.publishing.
InProcessWriters), and a drone's signal goes through DDS instead while
something else subscribes to its topic (`ros2 topic echo
/drone_007/signal`). The world sends one message a tick to each host
instead of a signal to every drone, and the field's cost is shared out
over the hosts. A drone node never sees the broadcast: it still
subscribes to its own signal only (test_spawner checks this from the
graph).

When the world asks again it sends the tick again with only the late drones
flagged ASKED; the shard sends those drones' signals of the tick again (and
computes them if it missed the first).
"""

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image, PointCloud2

from stig_interfaces_py.model.places import stencil_shape
from stig_interfaces_py.runtime.process import LEAN_NODE
from stig_interfaces_py.runtime.publishing import InProcessWriters
from stig_interfaces_py.runtime.signing import Signing
from stig_interfaces_py.wire import qos, topics
from stig_interfaces_py.wire.clouds import read_field
from stig_interfaces_py.wire.images import StencilData, encode_stencils
from stig_interfaces_py.wire.stamps import nanoseconds_tick
from stig_signal_world.field import load_kernel
from stig_signal_world.radio import RadioField


class FieldShard(Node):
    """The field of drones `ids` (ascending). `on_tick(tick, data)`, if
    set, is told each tick's signal values as a signal's data holds them
    (StencilData: a row's bytes, b"" if it was not asked), before they are sent;
    `deliver(tick, rows, values)` is given the signals that go to drones
    within the process, their values (k, *stencil) (the others are
    published through DDS, and their drones' subscriptions take them)."""

    def __init__(self, config: dict, ids, signing: Signing, **node_kwargs):
        ids = np.asarray(list(ids), dtype=np.int64)
        super().__init__(topics.field_shard_name(ids[0], ids[-1]), **LEAN_NODE, **node_kwargs)
        self.signing = signing
        self.freq = config["freq"]
        self.radio = RadioField.from_config(config)
        self.on_tick = None
        self.deliver = None
        self.rejected = 0  # malformed broadcasts
        self.computed = 0  # ticks whose signals it computed for drones of its own
        self._dims = config["dimensions"]
        self._bound = 3.0 * config["domain_size"]
        self._row_of = np.full(config["drones"], -1)  # a drone id's row here, or -1
        self._row_of[ids] = np.arange(len(ids))
        self.signals = InProcessWriters(
            self, Image, [topics.drone_topic(int(i), topics.SIGNAL) for i in ids], qos.LOCKSTEP
        )
        self.field = signing.subscription(
            self, PointCloud2, topics.LOCKSTEP_FIELD, self._on_field, qos.LOCKSTEP
        )
        self.tick = -1  # the tick whose signals are in self._values, stamped self._stamp
        self._stamp = 0
        self._values = np.zeros((len(ids), *stencil_shape(self._dims)))
        load_kernel()  # once the participant exists (see field.sample_stencil)

    def matched(self) -> bool:
        """The world's broadcast and every drone's signal have matched."""
        return self.field.get_publisher_count() > 0 and self.signals.matched()

    def _on_field(self, raw: bytes) -> None:
        tick_field = read_field(raw, len(self._row_of), self._dims, self._bound)
        if tick_field is None:
            self.rejected += 1
            self.get_logger().error(
                f"rejected a malformed {topics.LOCKSTEP_FIELD} message", throttle_duration_sec=1.0
            )
            return
        stamp, ids, position, airborne, asked = tick_field
        tick = nanoseconds_tick(stamp, self.freq)
        if tick < self.tick:
            return  # the world's repeat of a tick done
        rows = self._row_of[ids]
        mine = rows >= 0
        if tick > self.tick:
            self._compute(tick, stamp, ids, position, airborne, mine)
        asked_rows = rows[mine & asked]
        outside = self.signals.outside[asked_rows]
        if outside.any():
            published = asked_rows[outside]
            writers = self.signals.writers
            for row, signal in zip(
                published.tolist(), encode_stencils(self._values[published], self._stamp)
            ):
                writers[row](signal)
        inside = asked_rows[~outside]
        if len(inside):
            self.deliver(tick, inside, self._values[inside])

    def _compute(self, tick, stamp, ids, position, airborne, mine) -> None:
        """Every signal of the shard's drones for the tick (the first of its
        broadcasts computes them all, so that each is computed once)."""
        samples = self.radio.read(
            tick, ids[mine], position[mine], airborne[mine], position[airborne]
        )
        self.tick, self._stamp = tick, stamp
        self.computed += bool(mine.any())
        rows = self._row_of[ids[mine]]
        self._values[rows] = samples
        if self.on_tick is not None:
            computed = np.zeros(len(self._values), dtype=bool)
            computed[rows] = True
            self.on_tick(tick, StencilData(self._values, computed))
