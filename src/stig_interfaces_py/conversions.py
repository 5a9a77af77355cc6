"""Conversions between the graph's standard messages and numpy.

- A drone's sampled field is a sensor_msgs/Image, 3 x 3, encoding 64FC1:
  row 0 is north (+y), column 0 west (-x), spacing swarm.stencil_dx, the
  drone at the centre; header.frame_id "world", header.stamp the tick time.
- A drone host's answer is a sensor_msgs/PointCloud2 in frame "world", one
  point per drone it steps (float64 x, y, z in metres, z the altitude, 0 once
  landed; uint32 drone, the drone's id), stamped with the time the poses are
  valid at.
- Simulated time advances in ticks of 1/f; tick k is stamped k/f, rounded to
  the nanosecond, and a stamp maps back to its tick by rounding.

The lockstep's busiest stream, one signal per drone and tick, moves as
serialized CDR bytes (rclpy's raw publish and subscribe), patched and read in
place: building a Python message object costs more than the drone's whole
control step. The layout is the one rclpy's own serializer produces
(little-endian CDR, frame "world"); test_conversions checks both directions
against it. Anything else arriving on these topics is rejected as malformed.
The answers, a few per tick (one per host), are message objects.

The mission adds three per-tick streams, moved the same way:
- the fire's temperature field, a sensor_msgs/Image ny x nx, 64FC1 (K), row 0
  the southern edge, stamped with the sim time it is valid at;
- a drone's report and a drone's command, each a std_msgs/Float64MultiArray
  whose one dimension is labelled with its field names, comma separated
  (REPORT_FIELDS, COMMAND_FIELDS), so `ros2 topic echo` reads as a record.
"""

import functools
import math
import struct

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image, PointField, PointCloud2
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

FRAME = "world"
STENCIL_ENCODING = "64FC1"
NANOSECONDS = 1_000_000_000

_STAMP = struct.Struct("<iI")  # header.stamp right after the 4-byte encapsulation
_STAMP_AT = 4


def tick_nanoseconds(tick: int, freq: float) -> int:
    return round(tick * NANOSECONDS / freq)


def tick_stamp(tick: int, freq: float) -> Time:
    sec, nanosec = divmod(tick_nanoseconds(tick, freq), NANOSECONDS)
    return Time(sec=sec, nanosec=nanosec)


def nanoseconds_tick(nanoseconds: int, freq: float) -> int:
    return round(nanoseconds * freq / NANOSECONDS)


def image_message(values: np.ndarray, stamp: Time | None = None) -> Image:
    """A 64FC1 Image in frame "world" holding the (height, width) float64 values."""
    height, width = values.shape
    msg = Image(height=height, width=width, encoding=STENCIL_ENCODING, is_bigendian=0, step=width * 8)
    msg.header.frame_id = FRAME
    if stamp is not None:
        msg.header.stamp = stamp
    msg.data = np.ascontiguousarray(values, dtype=np.float64).tobytes()
    return msg


def stencil_message(samples: np.ndarray | None = None, stamp: Time | None = None) -> Image:
    return image_message(np.zeros((3, 3)) if samples is None else samples, stamp)


def _stamp_of(raw: bytes) -> int:
    """header.stamp in ns of a serialized stamped message."""
    sec, nanosec = _STAMP.unpack_from(raw, _STAMP_AT)
    return sec * NANOSECONDS + nanosec


def _fixed_spans(template: bytes, variable: list[tuple[int, int]]) -> list[tuple[int, int, bytes]]:
    """The byte spans of a template outside the variable fields and padding."""
    spans, at = [], 0
    for start, stop in sorted(variable):
        if start > at:
            spans.append((at, start, template[at:start]))
        at = stop
    if at < len(template):
        spans.append((at, len(template), template[at:]))
    return spans


class ImageCodec:
    """Serialized 64FC1 Images of one size in frame "world": stamp, then
    constant fields, then the data bytes at the end. Padding bytes (whose
    content is unspecified) are 22-23 (after the frame string) and 43 (after
    is_bigendian)."""

    def __init__(self, height: int, width: int):
        self.shape = (height, width)
        self.template = serialize_message(image_message(np.zeros(self.shape)))
        self.data_at = len(self.template) - 8 * height * width
        self.fixed = _fixed_spans(self.template, [(4, 12), (22, 24), (43, 44), (self.data_at, len(self.template))])

    def encode(self, values: np.ndarray, nanoseconds: int) -> bytes:
        buf = bytearray(self.template)
        _STAMP.pack_into(buf, _STAMP_AT, *divmod(nanoseconds, NANOSECONDS))
        buf[self.data_at:] = np.ascontiguousarray(values, dtype=np.float64).tobytes()
        return bytes(buf)

    def decode(self, raw: bytes) -> tuple[int, np.ndarray] | None:
        """(stamp in ns, values viewing `raw`), or None if malformed."""
        if not _matches(raw, self.template, self.fixed):
            return None
        values = np.frombuffer(raw, dtype=np.float64, offset=self.data_at).reshape(self.shape)
        return _stamp_of(raw), values


_STENCIL = ImageCodec(3, 3)
_STENCIL_VALUES = struct.Struct("<9d")


def _matches(raw: bytes, template: bytes, fixed) -> bool:
    if len(raw) != len(template):
        return False
    for start, stop, part in fixed:  # a plain loop: this runs for every lockstep message
        if raw[start:stop] != part:
            return False
    return True


def encode_stencil(samples: np.ndarray, nanoseconds: int) -> bytes:
    """Serialized stencil Image for (3, 3) samples stamped at `nanoseconds`."""
    return _STENCIL.encode(samples, nanoseconds)


def decode_stencil(raw: bytes) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, (3, 3) samples) of a serialized stencil Image, or None if
    it is malformed, non-finite or negative (a field strength is never below 0).

    Nine floats are checked faster as a Python tuple than as an array: this
    runs once per drone per tick."""
    if not _matches(raw, _STENCIL.template, _STENCIL.fixed):
        return None
    values = _STENCIL_VALUES.unpack_from(raw, _STENCIL.data_at)
    # A finite sum rules out NaN and infinities; min() then rules out negatives.
    if not (math.isfinite(sum(values)) and min(values) >= 0.0):
        return None
    return _stamp_of(raw), np.array(values).reshape(3, 3)


def decode_temperature(raw: bytes, codec: ImageCodec) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, field in K) of a serialized fire field, or None if it is
    malformed or holds a value that is not a positive finite temperature."""
    decoded = codec.decode(raw)
    if decoded is None or not (decoded[1].min() > 0.0 and math.isfinite(decoded[1].max())):
        return None
    return decoded


# Reports and commands: the fields, in order, of the one labelled dimension.
REPORT_FIELDS = ("drone", "tick", "mode", "airborne", "battery", "water_kg", "x", "y", "best_x", "best_y", "best_k",
                 "sees_fire", "distance_m", "water_drops", "refills", "recharges", "drop_kg")
COMMAND_FIELDS = ("tick", "phase", "land", "swarm_best_x", "swarm_best_y", "swarm_best_k")


def record_message(fields: tuple[str, ...], values=None) -> Float64MultiArray:
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=",".join(fields), size=len(fields), stride=len(fields))]
    msg.data = [0.0] * len(fields) if values is None else [float(v) for v in values]
    return msg


def _ceil(at: int, alignment: int) -> int:
    return -(-at // alignment) * alignment


class RecordCodec:
    """Serialized Float64MultiArrays of one labelled record layout. CDR body
    (offsets after the 4-byte encapsulation): dim count, label length, the
    label and its NUL, padding to 4, size, stride, data_offset, data count,
    padding to 8, the float64 values. The padding bytes are not compared."""

    def __init__(self, fields: tuple[str, ...]):
        self.fields = fields
        self.template = serialize_message(record_message(fields))
        label_end = 8 + len(",".join(fields)) + 1
        count_end = _ceil(label_end, 4) + 16
        self.data_at = len(self.template) - 8 * len(fields)
        assert self.data_at == 4 + _ceil(count_end, 8), "unexpected Float64MultiArray layout"
        self.fixed = _fixed_spans(self.template, [(4 + label_end, 4 + _ceil(label_end, 4)),
                                                  (4 + count_end, self.data_at),
                                                  (self.data_at, len(self.template))])

    def encode(self, values) -> bytes:
        return self.template[:self.data_at] + np.asarray(values, dtype=np.float64).tobytes()

    def decode(self, raw: bytes) -> np.ndarray | None:
        """The values, or None if `raw` is malformed or holds a non-finite value."""
        if not _matches(raw, self.template, self.fixed):
            return None
        values = np.frombuffer(raw, dtype=np.float64, offset=self.data_at)
        return values if math.isfinite(values.sum()) else None


REPORT = RecordCodec(REPORT_FIELDS)
COMMAND = RecordCodec(COMMAND_FIELDS)


def stamp_nanoseconds(stamp: Time) -> int:
    return stamp.sec * NANOSECONDS + stamp.nanosec


# ---- once-a-tick mission messages (built as message objects) ----------------

_CLOUD_DATATYPES = {np.dtype("<f8"): PointField.FLOAT64, np.dtype("<u4"): PointField.UINT32}


def _cloud_fields(point: np.dtype) -> list[PointField]:
    return [PointField(name=name, offset=offset, datatype=_CLOUD_DATATYPES[kind], count=1)
            for name, (kind, offset) in point.fields.items()]


@functools.cache
def _cloud_layout(point: np.dtype) -> list[tuple]:
    return [(f.name, f.offset, f.datatype, f.count) for f in _cloud_fields(point)]


def cloud_message(points: np.ndarray, stamp: Time) -> PointCloud2:
    """A PointCloud2 in frame "world", one point per row of the structured
    array `points`, its fields and padding as `points.dtype` lays them out."""
    point = points.dtype
    msg = PointCloud2(height=1, width=len(points), is_bigendian=False, point_step=point.itemsize,
                      row_step=point.itemsize * len(points), is_dense=True)
    msg.header.stamp, msg.header.frame_id = stamp, FRAME
    msg.fields = _cloud_fields(point)
    msg.data = points.tobytes()
    return msg


def read_cloud(msg: PointCloud2, point: np.dtype) -> tuple[int, bytes] | None:
    """(stamp in ns, the points' bytes) of a cloud laid out exactly as
    cloud_message writes `point`, in frame "world"; else None."""
    if (msg.header.frame_id != FRAME or msg.height != 1 or msg.is_bigendian or msg.point_step != point.itemsize
            or len(msg.data) != msg.width * point.itemsize
            or [(f.name, f.offset, f.datatype, f.count) for f in msg.fields] != _cloud_layout(point)):
        return None
    return stamp_nanoseconds(msg.header.stamp), bytes(msg.data)


# Water drops of one tick: float64 x, y (m) and mass_kg.
_DROP_POINT = np.dtype([("x", "<f8"), ("y", "<f8"), ("mass_kg", "<f8")])


def drops_message(drops: np.ndarray, stamp: Time) -> PointCloud2:
    """The (k, 3) drops (x, y, kg) of a tick, k >= 0, stamped with its end."""
    return cloud_message(np.ascontiguousarray(drops, dtype="<f8").reshape(-1, 3).view(_DROP_POINT).ravel(), stamp)


def read_drops(msg: PointCloud2) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, (k, 3) drops) of a drops message, or None unless it has
    exactly the layout drops_message writes and finite values."""
    cloud = read_cloud(msg, _DROP_POINT)
    if cloud is None:
        return None
    drops = np.frombuffer(cloud[1], dtype="<f8").reshape(-1, 3)
    return (cloud[0], drops) if np.isfinite(drops).all() else None


# A host's answer: each drone's pose (float64 x, y, z) and its id (uint32),
# padded to 32 bytes a point so that every float stays 8-byte aligned.
POSE_POINT = np.dtype({"names": ["x", "y", "z", "drone"], "formats": ["<f8", "<f8", "<f8", "<u4"],
                       "offsets": [0, 8, 16, 24], "itemsize": 32})


def read_poses(msg: PointCloud2, drones: int, bound: float) -> tuple[int, np.ndarray, np.ndarray] | None:
    """(stamp in ns, drone ids, (k, 3) x, y, z) of a host's answer, or None
    unless it is well formed, names each drone below `drones` at most once,
    and every coordinate is finite and within [-bound, bound] (the world's
    sanity box)."""
    cloud = read_cloud(msg, POSE_POINT)
    if cloud is None:
        return None
    stamp, data = cloud
    xyz = np.frombuffer(data, dtype="<f8").reshape(-1, 4)[:, :3]  # each point's 4th float is drone and padding
    ids = np.frombuffer(data, dtype=POSE_POINT)["drone"].astype(np.int64)
    if not ((np.abs(xyz) <= bound).all() and (ids < drones).all() and len(np.unique(ids)) == len(ids)):
        return None  # (a NaN fails the bound too)
    return stamp, ids, xyz


# The mission phase: a DiagnosticArray stamped with the end of the tick it
# was decided at, holding one status "mission" whose message is the phase.
def phase_message(stamp: Time, phase: str, start_s: float, finished: bool) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [DiagnosticStatus(level=DiagnosticStatus.OK, name="mission", message=phase,
                                   hardware_id="stig_mission",
                                   values=[KeyValue(key="phase_start_s", value=repr(start_s)),
                                           KeyValue(key="finished", value=str(finished).lower())])]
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
