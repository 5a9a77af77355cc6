"""Conversions between the graph's standard messages and numpy.

- A drone's sampled field is a sensor_msgs/Image, 3 x 3, encoding 64FC1:
  row 0 is north (+y), column 0 west (-x), spacing swarm.stencil_dx, the
  drone at the centre; header.frame_id "world", header.stamp the tick time.
  In 3D (dimensions: 3) it is 9 x 3: the stencil's three layers stacked,
  the upper (+z) one in rows 0-2, each laid out as in the plane.
- A drone host's answer is a sensor_msgs/PointCloud2 in frame "world", one
  point per drone it steps (float64 x, y, z in metres; uint32 drone, the
  drone's id), stamped with the time the poses are valid at. z is the
  altitude: in the plane the flight altitude or 0 once landed, in 3D the
  drone's height, 0 on the ground (a flying drone is always above it).
- Simulated time advances in ticks of 1/f; tick k is stamped k/f, rounded to
  the nanosecond, and a stamp maps back to its tick by rounding.

The lockstep's busiest stream, one signal per drone and tick, moves as
serialized CDR bytes (rclpy's raw publish and subscribe), patched and read in
place: building a Python message object costs more than the drone's whole
control step. The byte layout is computed from the CDR rules and checked
against rclpy's own serializer when a codec is made; test_conversions checks
both directions. Anything else arriving on these topics is rejected as
malformed. A host checks a tick's signals together, in one numpy pass
(decode_stencils), once they have all come.

The lockstep's other messages (a host's answer, its probe and reports, the
fire's readings, the command, the drops) move serialized too: their
layouts are defined by the message builders below (cloud_message,
table_message, command_message), and encode_* splice the payload into
rclpy's own serialization of such a message, per item count, so that no
message object is built or read on the lockstep's path. Their readers take
the message object or its bytes; bytes in another layout are read through
the object, with the same checks.

The mission adds:
- the fire's temperature field, a sensor_msgs/Image ny x nx, 64FC1 (K), row 0
  the southern edge, stamped with the sim time it is valid at (raw, like the
  signals: 320 kB at 10 Hz of sim time);
- a host's reports, a std_msgs/Float64MultiArray table: dim[0] "drone" (one
  row per drone), dim[1] labelled with the record's field names, comma
  separated (records.REPORT_FIELDS), so `ros2 topic echo` reads as a table;
- the supervisor's command, a std_msgs/Float64MultiArray: the record of
  dim[0]'s label (records.COMMAND_FIELDS), then dim[1] "land", one landing
  flag per drone.
"""

import array
import functools
import math
import struct

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image, PointCloud2, PointField
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from stig_interfaces_py.records import COMMAND, REPORT

FRAME = "world"
FLOAT_ENCODING = "64FC1"
NANOSECONDS = 1_000_000_000

_ENCAPSULATION = 4  # CDR's header; alignment counts from the body after it
_STAMP = struct.Struct("<iI")  # header.stamp, the body's first field
_STAMP_AT = _ENCAPSULATION
# Where header.stamp lies in a serialized stamped message.
STAMP_BYTES = slice(_STAMP_AT, _STAMP_AT + _STAMP.size)


def tick_nanoseconds(tick: int, freq: float) -> int:
    return round(tick * NANOSECONDS / freq)


def tick_stamp(tick: int, freq: float) -> Time:
    sec, nanosec = divmod(tick_nanoseconds(tick, freq), NANOSECONDS)
    return Time(sec=sec, nanosec=nanosec)


def nanoseconds_tick(nanoseconds: int, freq: float) -> int:
    return round(nanoseconds * freq / NANOSECONDS)


def stamp_nanoseconds(stamp: Time) -> int:
    return stamp.sec * NANOSECONDS + stamp.nanosec


def image_message(values: np.ndarray, stamp: Time | None = None) -> Image:
    """A 64FC1 Image in frame "world" holding the (height, width) float64 values."""
    height, width = values.shape
    msg = Image(
        height=height, width=width, encoding=FLOAT_ENCODING, is_bigendian=0, step=width * 8
    )
    msg.header.frame_id = FRAME
    if stamp is not None:
        msg.header.stamp = stamp
    msg.data = np.ascontiguousarray(values, dtype=np.float64).tobytes()
    return msg


def stencil_message(samples: np.ndarray | None = None, stamp: Time | None = None) -> Image:
    """A drone's samples (3, 3), or (3, 3, 3) in 3D, as its signal Image."""
    samples = np.zeros((3, 3)) if samples is None else samples
    return image_message(samples.reshape(-1, 3), stamp)


def serialized_stamp(nanoseconds: int) -> bytes:
    """header.stamp's bytes for a time in ns, as in raw[STAMP_BYTES]."""
    return _STAMP.pack(*divmod(nanoseconds, NANOSECONDS))


def _stamp_of(raw: bytes) -> int:
    """header.stamp in ns of a serialized stamped message."""
    sec, nanosec = _STAMP.unpack_from(raw, _STAMP_AT)
    return sec * NANOSECONDS + nanosec


_PRIMITIVE_SIZES = {
    **dict.fromkeys(("boolean", "octet", "char", "int8", "uint8"), 1),
    **dict.fromkeys(("int16", "uint16"), 2),
    **dict.fromkeys(("float", "int32", "uint32"), 4),
    **dict.fromkeys(("double", "int64", "uint64"), 8),
}


def _align(at: int, alignment: int) -> int:
    return -(-at // alignment) * alignment


class _CdrLayout:
    """Walks a CDR body, field by field, noting the padding it skips."""

    def __init__(self):
        self.at = 0
        self.padding: list[
            tuple[int, int]
        ] = []  # absolute byte spans whose content is unspecified

    def field(self, size: int) -> int:
        """Places a primitive of `size` bytes, aligned to its size; returns its absolute offset."""
        start = _align(self.at, size)
        if start > self.at:
            self.padding.append((_ENCAPSULATION + self.at, _ENCAPSULATION + start))
        self.at = start + size
        return _ENCAPSULATION + start

    def string(self, text: str) -> None:
        self.field(4)
        self.at += len(text.encode()) + 1  # the characters and their NUL

    def message(self, msg) -> dict[str, int]:
        """Places every field of a message object, nested messages and
        sequences included; returns each top-level field's absolute offset
        (a sequence of primitives: its first item's, aligned even when it is
        empty, as Fast CDR does)."""
        offsets = {}
        for name, kind in msg.get_fields_and_field_types().items():
            value = getattr(msg, name)
            item = kind[len("sequence<") : -1] if kind.startswith("sequence<") else None
            if kind in _PRIMITIVE_SIZES:
                offsets[name] = self.field(_PRIMITIVE_SIZES[kind])
            elif kind == "string":
                offsets[name] = _ENCAPSULATION + _align(self.at, 4)
                self.string(value)
            elif item in _PRIMITIVE_SIZES:
                self.field(4)
                offsets[name] = self.field(_PRIMITIVE_SIZES[item])
                self.at += (len(value) - 1) * _PRIMITIVE_SIZES[item]
            elif item is not None:
                offsets[name] = self.field(4)
                for element in value:
                    self.message(element)
            else:
                offsets[name] = _ENCAPSULATION + self.at
                self.message(value)
        return offsets


def _fixed_spans(template: bytes, variable: list[tuple[int, int]]) -> list[tuple[int, int, bytes]]:
    """The byte spans of a template outside the variable fields and padding."""
    spans, at = [], 0
    for start, stop in sorted(variable):
        if start > at:
            spans.append((at, start, template[at:start]))
        at = max(at, stop)
    if at < len(template):
        spans.append((at, len(template), template[at:]))
    return spans


class ImageCodec:
    """Serialized 64FC1 Images of one size in frame "world": stamp, then
    constant fields, then the data bytes at the end (the layout of
    image_message's, as _Spliced finds it)."""

    def __init__(self, height: int, width: int):
        self.shape = (height, width)
        layout = _Spliced(
            lambda payload: image_message(np.frombuffer(payload).reshape(self.shape)),
            8,
            count=height * width,
        )
        self.template, self.data_at, self.fixed = layout.layout(height * width)
        self._fixed_mask = np.zeros(len(self.template), dtype=bool)
        for start, stop, _ in self.fixed:
            self._fixed_mask[start:stop] = True
        self._fixed_bytes = np.frombuffer(self.template, dtype=np.uint8)[self._fixed_mask]

    def encode(self, values: np.ndarray, nanoseconds: int) -> bytes:
        """The serialized Image of (height, width) values."""
        return self.encode_all(values[None], nanoseconds)[0]

    def encode_all(self, values: np.ndarray, nanoseconds: int) -> list[bytes]:
        """The serialized Images of (k, height, width) values, all stamped
        alike: built side by side in one buffer, a tick's signals cost one
        numpy copy instead of one per drone."""
        size = len(self.template)
        buf = np.empty((len(values), size), dtype=np.uint8)
        buf[:] = np.frombuffer(self.template, dtype=np.uint8)
        buf[:, _STAMP_AT : _STAMP_AT + _STAMP.size] = np.frombuffer(
            serialized_stamp(nanoseconds), dtype=np.uint8
        )
        buf[:, self.data_at :] = (
            np.ascontiguousarray(values, dtype=np.float64)
            .reshape(len(values), self.shape[0] * self.shape[1])
            .view(np.uint8)
        )
        raw = buf.tobytes()
        return [raw[at : at + size] for at in range(0, len(raw), size)]

    def decode_all(self, raws: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
        """The (k, height, width) values of k serialized Images, and (k,)
        whether each has this codec's layout (the values of one that has not
        mean nothing): a tick's signals checked in one numpy pass rather
        than one Python check each."""
        size = len(self.template)
        sized = [len(raw) == size for raw in raws]
        buf = np.frombuffer(
            b"".join(raw if ok else self.template for raw, ok in zip(raws, sized)),
            dtype=np.uint8,
        ).reshape(len(raws), size)
        laid_out = np.array(sized, dtype=bool) & (
            buf[:, self._fixed_mask] == self._fixed_bytes
        ).all(axis=1)
        values = np.ascontiguousarray(buf[:, self.data_at :]).view(np.float64)
        return values.reshape(len(raws), *self.shape), laid_out

    def decode(self, raw: bytes) -> tuple[int, np.ndarray] | None:
        """(stamp in ns, values viewing `raw`), or None if malformed."""
        if not _matches(raw, self.template, self.fixed):
            return None
        values = np.frombuffer(raw, dtype=np.float64, offset=self.data_at).reshape(self.shape)
        return _stamp_of(raw), values


class _Spliced:
    """Serialized messages of one layout that differ only in header.stamp
    (if stamped) and the items of their `data` field: per item count, a
    template serialized by rclpy from `build(payload)` with its padding
    zeroed, cut where the items go. encode() splices them in; payload()
    reads them in place from bytes that match the template outside the
    stamp, the padding and the items, and returns None for anything else
    (the caller reads that through the message object)."""

    def __init__(self, build, item_size: int, stamped: bool = True, count: int | None = None):
        """`count`: the one item count of these messages, or None for any."""
        self._build, self.item_size, self._stamped = build, item_size, stamped
        self._count = count
        self._cuts: dict[int, tuple[bytes, int, list]] = {}
        self._sizes = {c: len(self.layout(c)[0]) for c in ((0, 1) if count is None else (count,))}

    def layout(self, count: int) -> tuple[bytes, int, list]:
        """(the template, where its items start, its fixed spans) for `count` items."""
        cut = self._cuts.get(count)
        if cut is None:
            msg = self._build(bytes(count * self.item_size))
            cdr = _CdrLayout()
            data_at = cdr.message(msg)["data"]
            template = bytearray(serialize_message(msg))
            for start, stop in cdr.padding:
                template[start:stop] = bytes(stop - start)
            end = data_at + count * self.item_size
            if _ENCAPSULATION + cdr.at != len(template) or end > len(template):
                raise RuntimeError(
                    f"{type(msg).__name__} serializes to {len(template)} bytes, not as the CDR "
                    "layout computed here"
                )
            variable = [*cdr.padding, (data_at, end)]
            if self._stamped:
                variable.append((_STAMP_AT, _STAMP_AT + _STAMP.size))
            if len(self._cuts) >= 64:  # counts seen are few; bound the cache anyway
                self._cuts.clear()
            template = bytes(template)
            cut = self._cuts[count] = (template, data_at, _fixed_spans(template, variable))
        return cut

    def encode(self, payload: bytes, nanoseconds: int = 0) -> bytes:
        template, data_at, _ = self.layout(len(payload) // self.item_size)
        parts = [template[:data_at], payload, template[data_at + len(payload) :]]
        if self._stamped:
            stamp = serialized_stamp(nanoseconds)
            parts[0] = b"".join((parts[0][:_STAMP_AT], stamp, parts[0][STAMP_BYTES.stop :]))
        return b"".join(parts)

    def _count_of(self, size: int) -> int | None:
        """The item count of a message of `size` bytes, or None if none has that size."""
        if self._count is not None:
            return self._count if size == self._sizes[self._count] else None
        if size == self._sizes[0]:
            return 0
        count, extra = divmod(size - self._sizes[1], self.item_size)
        return None if extra or count < 0 else count + 1

    def payload(self, raw: bytes) -> tuple[int, bytes] | None:
        """(stamp in ns, or 0 if not stamped; the items' bytes) of bytes that
        match the template of their size, else None. Fast DDS delivers a
        message padded to a multiple of 4 bytes (a cloud of 100 poses: 3340
        bytes, 3337 as rclpy serializes it); the padding is not read."""
        for padding in range(4 if len(raw) % 4 == 0 else 1):
            count = self._count_of(len(raw) - padding)
            if count is not None:
                break
        else:
            return None
        if padding:
            raw = raw[: len(raw) - padding]
        template, data_at, fixed = self.layout(count)
        if not _matches(raw, template, fixed):
            return None
        stamp = _stamp_of(raw) if self._stamped else 0
        return stamp, raw[data_at : data_at + count * self.item_size]


def _read(msg, layout: _Spliced, msg_type, read_object) -> tuple[int, bytes] | None:
    """(stamp in ns or 0, payload) of a message object, by read_object's
    checks, or of its serialized bytes: in place if they have `layout`, else
    through the object (another serializer's bytes), or None."""
    if isinstance(msg, bytes):
        in_place = layout.payload(msg)
        if in_place is not None:
            return in_place
        try:
            msg = deserialize_message(msg, msg_type)
        except RuntimeError:  # rclpy's RMWError: Fast CDR could not read them
            return None
    return read_object(msg)


# Per dimension: the signal's codec, and its samples as a struct.
_STENCILS = {dims: ImageCodec(3 ** (dims - 1), 3) for dims in (2, 3)}
_STENCIL_VALUES = {dims: struct.Struct(f"<{3**dims}d") for dims in (2, 3)}


def _matches(raw: bytes, template: bytes, fixed) -> bool:
    if len(raw) != len(template):
        return False
    for start, stop, part in fixed:  # a plain loop: this runs for every lockstep message
        if raw[start:stop] != part:
            return False
    return True


def encode_stencils(samples: np.ndarray, nanoseconds: int) -> list[bytes]:
    """Serialized stencil Images for (k, 3, 3) samples, or (k, 3, 3, 3) in
    3D, each stamped at `nanoseconds`."""
    return _STENCILS[samples.ndim - 1].encode_all(samples, nanoseconds)


def encode_stencil(samples: np.ndarray, nanoseconds: int) -> bytes:
    """Serialized stencil Image for (3, 3) samples, or (3, 3, 3) in 3D,
    stamped at `nanoseconds`."""
    return encode_stencils(samples[None], nanoseconds)[0]


def stencil_stamp(raw: bytes, dims: int = 2) -> int | None:
    """The stamp in ns of what may be a serialized stencil Image (checked in
    full by decode_stencils), or None if it has not the stencil's size."""
    return _stamp_of(raw) if len(raw) == len(_STENCILS[dims].template) else None


def decode_stencils(raws: list[bytes], dims: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """The (k, 3, 3) samples, or (k, 3, 3, 3) in 3D, of k serialized stencil
    Images, and (k,) whether each is well formed by decode_stencil's rule."""
    values, well = _STENCILS[dims].decode_all(raws)
    flat = values.reshape(len(raws), 3**dims)
    with np.errstate(invalid="ignore", over="ignore"):
        well &= np.isfinite(flat.sum(axis=1)) & (flat.min(axis=1) >= 0.0)
    return flat.reshape(len(raws), *(3,) * dims), well


def decode_stencil(raw: bytes, dims: int = 2) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, (3,) * dims samples) of a serialized stencil Image, or
    None if it is malformed, non-finite or negative (a field strength is
    never below 0).

    Nine floats are checked faster as a Python tuple than as an array: this
    runs once per drone per tick."""
    codec = _STENCILS[dims]
    if not _matches(raw, codec.template, codec.fixed):
        return None
    values = _STENCIL_VALUES[dims].unpack_from(raw, codec.data_at)
    # A finite sum rules out NaN and infinities; min() then rules out negatives.
    if not (math.isfinite(sum(values)) and min(values) >= 0.0):
        return None
    return _stamp_of(raw), np.array(values).reshape((3,) * dims)


def decode_temperature(raw: bytes, codec: ImageCodec) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, field in K) of a serialized fire field, or None if it is
    malformed or holds a value that is not a positive finite temperature."""
    decoded = codec.decode(raw)
    if decoded is None or not (decoded[1].min() > 0.0 and math.isfinite(decoded[1].max())):
        return None
    return decoded


# ---- tables of records (Float64MultiArray) ------------------------------------


def _doubles(values: np.ndarray) -> array.array:
    """float64 values as the array.array that rclpy takes for a float64[] field in one copy."""
    doubles = array.array("d")
    doubles.frombytes(np.ascontiguousarray(values).tobytes())
    return doubles


def table_message(rows: np.ndarray) -> Float64MultiArray:
    """REPORT rows (k,) as a labelled table: dim[0] "drone", dim[1] the field names."""
    fields = len(rows.dtype.names)
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label="drone", size=len(rows), stride=len(rows) * fields),
        MultiArrayDimension(label=",".join(rows.dtype.names), size=fields, stride=fields),
    ]
    msg.data = _doubles(rows)
    return msg


@functools.cache
def _spliced_table(record: np.dtype) -> _Spliced:
    return _Spliced(
        lambda payload: table_message(np.frombuffer(payload, dtype=record)),
        record.itemsize,
        stamped=False,
    )


def encode_table(rows: np.ndarray) -> bytes:
    """serialize_message(table_message(rows)), without the message object."""
    return _spliced_table(rows.dtype).encode(np.ascontiguousarray(rows).tobytes())


def _labels(msg: Float64MultiArray) -> list[tuple[str, int, int]]:
    return [(d.label, d.size, d.stride) for d in msg.layout.dim]


def _finite(values: np.ndarray) -> bool:
    return math.isfinite(float(np.sum(values.view(np.float64))))


def read_reports(msg: Float64MultiArray | bytes) -> np.ndarray | None:
    """REPORT rows of a host's reports (the message or its serialized
    bytes), or None unless laid out exactly as table_message writes them
    and finite."""

    def read_object(msg: Float64MultiArray) -> tuple[int, bytes] | None:
        rows, fields = msg.layout.dim[0].size if msg.layout.dim else 0, len(REPORT.names)
        if (
            _labels(msg)
            != [("drone", rows, rows * fields), (",".join(REPORT.names), fields, fields)]
            or msg.layout.data_offset != 0
            or len(msg.data) != rows * fields
        ):
            return None
        return 0, msg.data

    read = _read(msg, _spliced_table(REPORT), Float64MultiArray, read_object)
    if read is None:
        return None
    table = np.frombuffer(read[1], dtype=REPORT)
    return table if _finite(table) else None


def command_message(command: np.ndarray, land: np.ndarray) -> Float64MultiArray:
    """The COMMAND record (a one-element array) and one landing flag per drone."""
    fields, drones = len(COMMAND.names), len(land)
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label=",".join(COMMAND.names), size=fields, stride=fields),
        MultiArrayDimension(label="land", size=drones, stride=drones),
    ]
    msg.data = _doubles(
        np.concatenate([command.view(np.float64), np.asarray(land, dtype=np.float64)])
    )
    return msg


@functools.cache
def _spliced_command(drones: int) -> _Spliced:
    fields = len(COMMAND.names)

    def build(payload: bytes) -> Float64MultiArray:
        values = np.frombuffer(payload, dtype=np.float64)
        return command_message(values[:fields].view(COMMAND), values[fields:])

    return _Spliced(build, 8, stamped=False, count=fields + drones)


def encode_command(command: np.ndarray, land: np.ndarray) -> bytes:
    """serialize_message(command_message(command, land)), without the message object."""
    return _spliced_command(len(land)).encode(
        np.concatenate([command.view(np.float64), np.asarray(land, dtype=np.float64)]).tobytes()
    )


def read_command(msg: Float64MultiArray | bytes, drones: int) -> tuple[np.void, np.ndarray] | None:
    """(the COMMAND record, the landing flags of the `drones` drones) of the
    command or its serialized bytes, or None unless laid out exactly as
    command_message writes it and finite."""
    fields = len(COMMAND.names)

    def read_object(msg: Float64MultiArray) -> tuple[int, bytes] | None:
        if (
            _labels(msg) != [(",".join(COMMAND.names), fields, fields), ("land", drones, drones)]
            or msg.layout.data_offset != 0
            or len(msg.data) != fields + drones
        ):
            return None
        return 0, msg.data

    read = _read(msg, _spliced_command(drones), Float64MultiArray, read_object)
    if read is None:
        return None
    values = np.frombuffer(read[1], dtype=np.float64)
    if not _finite(values):
        return None
    return values[:fields].view(COMMAND)[0], values[fields:]


# ---- point clouds ------------------------------------------------------------

_CLOUD_DATATYPES = {np.dtype("<f8"): PointField.FLOAT64, np.dtype("<u4"): PointField.UINT32}


def _cloud_fields(point: np.dtype) -> list[PointField]:
    return [
        PointField(name=name, offset=offset, datatype=_CLOUD_DATATYPES[kind], count=1)
        for name, (kind, offset) in point.fields.items()
    ]


@functools.cache
def _cloud_layout(point: np.dtype) -> list[tuple]:
    return [(f.name, f.offset, f.datatype, f.count) for f in _cloud_fields(point)]


def cloud_message(points: np.ndarray, stamp: Time) -> PointCloud2:
    """A PointCloud2 in frame "world", one point per row of the structured
    array `points`, its fields and padding as `points.dtype` lays them out."""
    point = points.dtype
    msg = PointCloud2(
        height=1,
        width=len(points),
        is_bigendian=False,
        point_step=point.itemsize,
        row_step=point.itemsize * len(points),
        is_dense=True,
    )
    msg.header.stamp, msg.header.frame_id = stamp, FRAME
    msg.fields = _cloud_fields(point)
    msg.data = points.tobytes()
    return msg


@functools.cache
def _spliced_cloud(point: np.dtype) -> _Spliced:
    return _Spliced(
        lambda payload: cloud_message(np.frombuffer(payload, dtype=point), Time()), point.itemsize
    )


def encode_cloud(points: np.ndarray, nanoseconds: int) -> bytes:
    """serialize_message(cloud_message(points, the stamp of `nanoseconds`)),
    without the message object."""
    return _spliced_cloud(points.dtype).encode(points.tobytes(), nanoseconds)


def read_cloud(msg: PointCloud2 | bytes, point: np.dtype) -> tuple[int, bytes] | None:
    """(stamp in ns, the points' bytes) of a cloud (the message or its
    serialized bytes) laid out exactly as cloud_message writes `point`, in
    frame "world"; else None."""

    def read_object(msg: PointCloud2) -> tuple[int, bytes] | None:
        if (
            msg.header.frame_id != FRAME
            or msg.height != 1
            or msg.is_bigendian
            or msg.point_step != point.itemsize
            or len(msg.data) != msg.width * point.itemsize
            or [(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
            != _cloud_layout(point)
        ):
            return None
        return stamp_nanoseconds(msg.header.stamp), bytes(msg.data)

    return _read(msg, _spliced_cloud(point), PointCloud2, read_object)


# Water drops of one tick: float64 x, y (m) and mass_kg.
_DROP_POINT = np.dtype([("x", "<f8"), ("y", "<f8"), ("mass_kg", "<f8")])


def _drop_points(drops: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(drops, dtype="<f8").reshape(-1, 3).view(_DROP_POINT).ravel()


def drops_message(drops: np.ndarray, stamp: Time) -> PointCloud2:
    """The (k, 3) drops (x, y, kg) of a tick, k >= 0, stamped with its end."""
    return cloud_message(_drop_points(drops), stamp)


def encode_drops(drops: np.ndarray, nanoseconds: int) -> bytes:
    """drops_message serialized, without the message object."""
    return encode_cloud(_drop_points(drops), nanoseconds)


def read_drops(msg: PointCloud2 | bytes) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, (k, 3) drops) of a drops message, or None unless it has
    exactly the layout drops_message writes and finite values."""
    cloud = read_cloud(msg, _DROP_POINT)
    if cloud is None:
        return None
    drops = np.frombuffer(cloud[1], dtype="<f8").reshape(-1, 3)
    return (cloud[0], drops) if np.isfinite(drops).all() else None


# A host's answer: each drone's pose (float64 x, y, z) and its id (uint32),
# padded to 32 bytes a point so that every float stays 8-byte aligned.
POSE_POINT = np.dtype(
    {
        "names": ["x", "y", "z", "drone"],
        "formats": ["<f8", "<f8", "<f8", "<u4"],
        "offsets": [0, 8, 16, 24],
        "itemsize": 32,
    }
)


def pose_altitude(position: np.ndarray, airborne: np.ndarray, flight_altitude: float):
    """The z of drones' poses (k,) from their positions (k, D): in the plane
    the flight altitude while airborne and 0 once landed, in 3D their height."""
    if position.shape[1] == 3:
        return position[:, 2]
    return np.where(airborne, flight_altitude, 0.0)


def read_poses(
    msg: PointCloud2 | bytes, drones: int, bound: float
) -> tuple[int, np.ndarray, np.ndarray] | None:
    """(stamp in ns, drone ids, (k, 3) x, y, z) of a host's answer, or None
    unless it is well formed, names each drone below `drones` at most once,
    and every coordinate is finite and within [-bound, bound] (the world's
    sanity box)."""
    cloud = read_cloud(msg, POSE_POINT)
    if cloud is None:
        return None
    stamp, data = cloud
    xyz = np.frombuffer(data, dtype="<f8").reshape(-1, 4)[
        :, :3
    ]  # each point's 4th float is drone and padding
    ids = np.frombuffer(data, dtype=POSE_POINT)["drone"].astype(np.int64)
    if not ((np.abs(xyz) <= bound).all() and (ids < drones).all()):
        return None  # (a NaN fails the bound too)
    if np.count_nonzero(np.bincount(ids, minlength=drones) > 1):
        return None  # a drone named twice
    return stamp, ids, xyz


# The fire's answer to a host's probe (its drones' poses, POSE_POINT): the
# temperature under each drone (float64 K) and the drone's id (uint32),
# padded to 16 bytes a point, in the probe's order.
READING_POINT = np.dtype(
    {
        "names": ["temperature_k", "drone"],
        "formats": ["<f8", "<u4"],
        "offsets": [0, 8],
        "itemsize": 16,
    }
)


def _reading_points(ids: np.ndarray, temperature_k: np.ndarray) -> np.ndarray:
    readings = np.zeros(len(ids), dtype=READING_POINT)
    readings["drone"], readings["temperature_k"] = ids, temperature_k
    return readings


def readings_message(ids: np.ndarray, temperature_k: np.ndarray, stamp: Time) -> PointCloud2:
    return cloud_message(_reading_points(ids, temperature_k), stamp)


def encode_readings(ids: np.ndarray, temperature_k: np.ndarray, nanoseconds: int) -> bytes:
    """readings_message serialized, without the message object."""
    return encode_cloud(_reading_points(ids, temperature_k), nanoseconds)


def read_readings(msg: PointCloud2 | bytes) -> tuple[int, np.ndarray, np.ndarray] | None:
    """(stamp in ns, drone ids, temperatures in K) of the fire's readings, or
    None unless laid out as readings_message writes them, with positive
    finite temperatures."""
    cloud = read_cloud(msg, READING_POINT)
    if cloud is None:
        return None
    readings = np.frombuffer(cloud[1], dtype=READING_POINT)
    temperature = readings["temperature_k"]
    if not (np.isfinite(temperature).all() and (temperature > 0.0).all()):
        return None
    return cloud[0], readings["drone"].astype(np.int64), temperature


# ---- status messages ---------------------------------------------------------


# The mission phase: a DiagnosticArray stamped with the end of the tick it
# was decided at, holding one status "mission" whose message is the phase.
def phase_message(stamp: Time, phase: str, start_s: float, finished: bool) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [
        DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name="mission",
            message=phase,
            hardware_id="stig_mission",
            values=[
                KeyValue(key="phase_start_s", value=repr(start_s)),
                KeyValue(key="finished", value=str(finished).lower()),
            ],
        )
    ]
    return msg


def read_phase(msg: DiagnosticArray) -> tuple[int, str, bool] | None:
    """(stamp in ns, phase name, finished) of a phase message, or None if it
    is not one."""
    if len(msg.status) != 1 or msg.status[0].name != "mission":
        return None
    values = {kv.key: kv.value for kv in msg.status[0].values}
    if values.get("finished") not in ("true", "false"):
        return None
    return stamp_nanoseconds(msg.header.stamp), msg.status[0].message, values["finished"] == "true"


# /fire/status's values (FireModel.status) as the fire node writes them.
_FIRE_STATUS_FORMATS = {
    "burning_area_m2": ".2f",
    "fuel_left": ".6f",
    "hottest_x": ".2f",
    "hottest_y": ".2f",
    "hottest_k": ".2f",
}


def fire_status_texts(values: dict[str, float]) -> list[tuple[str, str]]:
    """(key, text) pairs of /fire/status from FireModel.status values."""
    texts = [(k, format(values[k], f)) for k, f in _FIRE_STATUS_FORMATS.items()]
    return [*texts, ("extinguished", "true" if values["extinguished"] else "false")]


def status_values(msg: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in msg.values}
