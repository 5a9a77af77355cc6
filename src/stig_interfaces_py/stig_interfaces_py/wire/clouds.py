"""The lockstep's point clouds (sensor_msgs/PointCloud2, frame "world", one
row of points, little endian, dense), one point type each:

- a host's answer to the world on /drone_poses, and its probe to the fire
  on /fire/probes: one point per drone (float64 x, y, z in metres; uint32
  drone, the drone's id), stamped with the time the poses are valid at. z
  is the altitude: in the plane the flight altitude or 0 once landed, in
  3D the drone's height, 0 on the ground (a flying drone is always above
  it);
- the fire's answer to a probe on /fire/readings: the temperature under
  each drone (float64 temperature_k, uint32 drone), in the probe's order;
- the supervisor's water drops of a tick on /fire/water_drops (float64 x,
  y, mass_kg), empty if none;
- the world's tick on /lockstep/field, to the drone hosts' field shards:
  every drone the tick asks, in drone order (float64 x, y, z as a pose's;
  uint32 drone; uint32 flags: AIRBORNE, it emits, and ASKED, its signal is
  asked for: all of them at first, the late ones when the world asks again),
  stamped as the tick's signals.

Each moves as serialized bytes written from a template of rclpy's own
serialization (cdr.SequenceCodec), so no message object is built or read
on the lockstep's path; readers take the message object or its bytes, and
read bytes that do not match the template through the object, with the
same checks.
"""

import functools

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import PointCloud2, PointField

from stig_interfaces_py.wire.cdr import SequenceCodec, read_payload
from stig_interfaces_py.wire.stamps import stamp_nanoseconds
from stig_interfaces_py.wire.topics import FRAME

_CLOUD_DATATYPES = {np.dtype("<f8"): PointField.FLOAT64, np.dtype("<u4"): PointField.UINT32}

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
# The fire's answer to a host's probe: padded to 16 bytes a point.
READING_POINT = np.dtype(
    {
        "names": ["temperature_k", "drone"],
        "formats": ["<f8", "<u4"],
        "offsets": [0, 8],
        "itemsize": 16,
    }
)
DROP_POINT = np.dtype([("x", "<f8"), ("y", "<f8"), ("mass_kg", "<f8")])


def _point_fields(point: np.dtype) -> list[PointField]:
    return [
        PointField(name=name, offset=offset, datatype=_CLOUD_DATATYPES[kind], count=1)
        for name, (kind, offset) in point.fields.items()
    ]


@functools.cache
def _point_field_values(point: np.dtype) -> list[tuple]:
    """(name, offset, datatype, count) of each PointField of `point`."""
    return [(f.name, f.offset, f.datatype, f.count) for f in _point_fields(point)]


def cloud_message(points: np.ndarray, stamp: Time) -> PointCloud2:
    """A PointCloud2 in frame "world", one point per row of the structured
    array `points`, its fields and padding as `points.dtype` places them."""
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
    msg.fields = _point_fields(point)
    msg.data = points.tobytes()
    return msg


@functools.cache
def cloud_codec(point: np.dtype) -> SequenceCodec:
    """The codec of clouds of `point`s."""
    return SequenceCodec(
        lambda payload: cloud_message(np.frombuffer(payload, dtype=point), Time()), point.itemsize
    )


def encode_cloud(points: np.ndarray, nanoseconds: int) -> bytes:
    """serialize_message(cloud_message(points, the stamp of `nanoseconds`)),
    without the message object."""
    return cloud_codec(points.dtype).encode(points.tobytes(), nanoseconds)


def read_cloud(msg: PointCloud2 | bytes, point: np.dtype) -> tuple[int, bytes] | None:
    """(stamp in ns, the points' bytes) of a cloud (the message or its
    serialized bytes) exactly as cloud_message writes `point`s, in frame
    "world"; else None."""

    def read_object(msg: PointCloud2) -> tuple[int, bytes] | None:
        if (
            msg.header.frame_id != FRAME
            or msg.height != 1
            or msg.is_bigendian
            or msg.point_step != point.itemsize
            or len(msg.data) != msg.width * point.itemsize
            or [(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
            != _point_field_values(point)
        ):
            return None
        return stamp_nanoseconds(msg.header.stamp), bytes(msg.data)

    return read_payload(msg, cloud_codec(point), PointCloud2, read_object)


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
    # Each point's 4th float is its drone and padding.
    xyz = np.frombuffer(data, dtype="<f8").reshape(-1, 4)[:, :3]
    ids = np.frombuffer(data, dtype=POSE_POINT)["drone"].astype(np.int64)
    if not ((np.abs(xyz) <= bound).all() and (ids < drones).all()):
        return None  # (a NaN fails the bound too)
    if np.count_nonzero(np.bincount(ids, minlength=drones) > 1):
        return None  # a drone named twice
    return stamp, ids, xyz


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
    None unless they are as readings_message writes them, with positive
    finite temperatures."""
    cloud = read_cloud(msg, READING_POINT)
    if cloud is None:
        return None
    readings = np.frombuffer(cloud[1], dtype=READING_POINT)
    temperature = readings["temperature_k"]
    if not (np.isfinite(temperature).all() and (temperature > 0.0).all()):
        return None
    return cloud[0], readings["drone"].astype(np.int64), temperature


def _drop_points(drops: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(drops, dtype="<f8").reshape(-1, 3).view(DROP_POINT).ravel()


def drops_message(drops: np.ndarray, stamp: Time) -> PointCloud2:
    """The (k, 3) drops (x, y, kg) of a tick, k >= 0, stamped with its end."""
    return cloud_message(_drop_points(drops), stamp)


def encode_drops(drops: np.ndarray, nanoseconds: int) -> bytes:
    """drops_message serialized, without the message object."""
    return encode_cloud(_drop_points(drops), nanoseconds)


def read_drops(msg: PointCloud2 | bytes) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, (k, 3) drops) of a drops message, or None unless it is
    exactly as drops_message writes it, with finite values."""
    cloud = read_cloud(msg, DROP_POINT)
    if cloud is None:
        return None
    drops = np.frombuffer(cloud[1], dtype="<f8").reshape(-1, 3)
    return (cloud[0], drops) if np.isfinite(drops).all() else None


# The world's tick: a pose point whose padding holds the drone's flags.
FIELD_POINT = np.dtype(
    {
        "names": ["x", "y", "z", "drone", "flags"],
        "formats": ["<f8", "<f8", "<f8", "<u4", "<u4"],
        "offsets": [0, 8, 16, 24, 28],
        "itemsize": 32,
    }
)
AIRBORNE, ASKED = 1, 2


def encode_field(
    ids: np.ndarray,
    position: np.ndarray,
    airborne: np.ndarray,
    asked: np.ndarray,
    flight_altitude: float,
    nanoseconds: int,
) -> bytes:
    """The world's tick: drones `ids` (k,), ascending, at `position` (k, D),
    which are `airborne` and `asked` (k,) bool."""
    points = np.zeros(len(ids), dtype=FIELD_POINT)
    points["drone"] = ids
    points["x"], points["y"] = position[:, 0], position[:, 1]
    points["z"] = pose_altitude(position, airborne, flight_altitude)
    points["flags"] = np.where(airborne, AIRBORNE, 0) | np.where(asked, ASKED, 0)
    return encode_cloud(points, nanoseconds)


def read_field(
    msg: PointCloud2 | bytes, drones: int, dims: int, bound: float
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(stamp in ns, drone ids (k,), positions (k, dims), airborne (k,),
    asked (k,)) of the world's tick, or None unless it is as encode_field
    writes it: ids ascending below `drones`, coordinates finite within
    [-bound, bound], no flag but AIRBORNE and ASKED."""
    cloud = read_cloud(msg, FIELD_POINT)
    if cloud is None:
        return None
    stamp, data = cloud
    points = np.frombuffer(data, dtype=FIELD_POINT)
    xyz = np.frombuffer(data, dtype="<f8").reshape(-1, 4)[:, :3]
    ids, flags = points["drone"].astype(np.int64), points["flags"]
    if not (
        (np.abs(xyz) <= bound).all()  # (a NaN fails the bound too)
        and (ids < drones).all()
        and (np.diff(ids) > 0).all()
        and (flags <= AIRBORNE | ASKED).all()
    ):
        return None
    return stamp, ids, xyz[:, :dims].copy(), (flags & AIRBORNE) > 0, (flags & ASKED) > 0
