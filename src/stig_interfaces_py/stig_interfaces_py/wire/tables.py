"""The mission's tables of records (std_msgs/Float64MultiArray), labelled
so that `ros2 topic echo` reads them as records:

- a host's reports on /drone_reports: dim[0] "drone" (one row per drone),
  dim[1] labelled with the record's field names, comma separated
  (records.REPORT_FIELDS);
- the supervisor's command on /mission/command: the record of dim[0]'s
  label (records.COMMAND_FIELDS), then dim[1] "land", one landing flag per
  drone.

"layout" below is the MultiArray's own field (its dimensions). Both move
as serialized bytes written from a template of rclpy's own serialization
(cdr.SequenceCodec); readers take the message object or its bytes, and
read bytes that do not match the template through the object, with the
same checks.
"""

import array
import functools
import math

import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from stig_interfaces_py.model.records import COMMAND, REPORT
from stig_interfaces_py.wire.cdr import SequenceCodec, read_payload


def _doubles(values: np.ndarray) -> array.array:
    """float64 values as the array.array that rclpy takes for a float64[] field in one copy."""
    doubles = array.array("d")
    doubles.frombytes(np.ascontiguousarray(values).tobytes())
    return doubles


def _dimensions(msg: Float64MultiArray) -> list[tuple[str, int, int]]:
    return [(d.label, d.size, d.stride) for d in msg.layout.dim]


def _finite(values: np.ndarray) -> bool:
    return math.isfinite(float(np.sum(values.view(np.float64))))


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
def table_codec(record: np.dtype) -> SequenceCodec:
    """The codec of tables of `record` rows."""
    return SequenceCodec(
        lambda payload: table_message(np.frombuffer(payload, dtype=record)),
        record.itemsize,
        stamped=False,
    )


def encode_table(rows: np.ndarray) -> bytes:
    """serialize_message(table_message(rows)), without the message object."""
    return table_codec(rows.dtype).encode(np.ascontiguousarray(rows).tobytes())


def read_reports(msg: Float64MultiArray | bytes) -> np.ndarray | None:
    """REPORT rows of a host's reports (the message or its serialized
    bytes), or None unless they are exactly as table_message writes them,
    and finite."""

    def read_object(msg: Float64MultiArray) -> tuple[int, bytes] | None:
        rows, fields = msg.layout.dim[0].size if msg.layout.dim else 0, len(REPORT.names)
        if (
            _dimensions(msg)
            != [("drone", rows, rows * fields), (",".join(REPORT.names), fields, fields)]
            or msg.layout.data_offset != 0
            or len(msg.data) != rows * fields
        ):
            return None
        return 0, msg.data

    read = read_payload(msg, table_codec(REPORT), Float64MultiArray, read_object)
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
def command_codec(drones: int) -> SequenceCodec:
    """The codec of commands to a swarm of `drones`."""
    fields = len(COMMAND.names)

    def build(payload: bytes) -> Float64MultiArray:
        values = np.frombuffer(payload, dtype=np.float64)
        return command_message(values[:fields].view(COMMAND), values[fields:])

    return SequenceCodec(build, 8, stamped=False, count=fields + drones)


def encode_command(command: np.ndarray, land: np.ndarray) -> bytes:
    """serialize_message(command_message(command, land)), without the message object."""
    return command_codec(len(land)).encode(
        np.concatenate([command.view(np.float64), np.asarray(land, dtype=np.float64)]).tobytes()
    )


def read_command(msg: Float64MultiArray | bytes, drones: int) -> tuple[np.void, np.ndarray] | None:
    """(the COMMAND record, the landing flags of the `drones` drones) of the
    command or its serialized bytes, or None unless it is exactly as
    command_message writes it, and finite."""
    fields = len(COMMAND.names)

    def read_object(msg: Float64MultiArray) -> tuple[int, bytes] | None:
        if (
            _dimensions(msg)
            != [(",".join(COMMAND.names), fields, fields), ("land", drones, drones)]
            or msg.layout.data_offset != 0
            or len(msg.data) != fields + drones
        ):
            return None
        return 0, msg.data

    read = read_payload(msg, command_codec(drones), Float64MultiArray, read_object)
    if read is None:
        return None
    values = np.frombuffer(read[1], dtype=np.float64)
    if not _finite(values):
        return None
    return values[:fields].view(COMMAND)[0], values[fields:]


def reports_tick(msg: Float64MultiArray | bytes) -> int | None:
    """The newest tick a host's reports are for, or None if there are none
    or they are malformed (for the signed lockstep's replay check)."""
    rows = read_reports(msg)
    return None if rows is None or not len(rows) else int(rows["tick"].max())


def command_tick(msg: Float64MultiArray | bytes, drones: int) -> int | None:
    """The tick a command is for, or None if it is malformed."""
    decoded = read_command(msg, drones)
    return None if decoded is None else int(decoded[0]["tick"])
