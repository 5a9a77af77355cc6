"""The graph's float images (sensor_msgs/Image, encoding 64FC1, frame
"world"): a drone's signal and the fire's temperature field.

- A drone's signal is its sampled field, 3 x 3: row 0 is north (+y),
  column 0 west (-x), spacing swarm.stencil_dx, the drone at the centre;
  stamped with the tick's time. In 3D (dimensions: 3) it is 9 x 3: the
  stencil's three layers stacked, the upper (+z) one in rows 0-2, each as
  in the plane.
- The fire's temperature field is ny x nx, in K, row 0 the southern edge,
  stamped with the sim time it is valid at (320 kB at 10 Hz of sim time).

The signal is the lockstep's busiest stream, one per drone and tick: it
moves as serialized bytes (rclpy's raw publish and subscribe), written from
a template and read in place (stig_interfaces_py.wire.cdr); a host checks a
tick's signals together, in one numpy pass (decode_stencils), once they
have all come. Anything else arriving on a signal topic is rejected as
malformed.
"""

import math
import struct

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import Image

from stig_interfaces_py.wire.cdr import SequenceCodec
from stig_interfaces_py.wire.stamps import serialized_stamp, stamp_of
from stig_interfaces_py.wire.topics import FRAME

FLOAT_ENCODING = "64FC1"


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


class ImageCodec:
    """Serialized 64FC1 Images of one size in frame "world", as
    image_message makes them: a template whose fields are the stamp and
    the data."""

    def __init__(self, height: int, width: int):
        self.shape = (height, width)
        self.template = SequenceCodec(
            lambda payload: image_message(np.frombuffer(payload).reshape(self.shape)),
            8,
            count=height * width,
        ).template(height * width)
        self.data_at = self.template.fields["data"].start

    def encode(self, values: np.ndarray, nanoseconds: int) -> bytes:
        """The serialized Image of (height, width) values."""
        return self.encode_all(values[None], nanoseconds)[0]

    def encode_all(self, values: np.ndarray, nanoseconds: int) -> list[bytes]:
        """The serialized Images of (k, height, width) values, all stamped
        alike, built side by side in one buffer."""
        return self.template.write_all(
            len(values),
            stamp=serialized_stamp(nanoseconds),
            data=np.ascontiguousarray(values, dtype=np.float64),
        )

    def decode_all(self, raws: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
        """The (k, height, width) values of k serialized Images, and (k,)
        whether each is one of this codec's (the values of one that is not
        mean nothing)."""
        buf, ok = self.template.matches_all(raws)
        values = np.ascontiguousarray(buf[:, self.data_at :]).view(np.float64)
        return values.reshape(len(raws), *self.shape), ok

    def decode(self, raw: bytes) -> tuple[int, np.ndarray] | None:
        """(stamp in ns, values viewing `raw`), or None if malformed."""
        if not self.template.matches(raw):
            return None
        values = np.frombuffer(raw, dtype=np.float64, offset=self.data_at).reshape(self.shape)
        return stamp_of(raw), values


# Per dimension: the signal's codec, and its samples as a struct.
_STENCILS = {dims: ImageCodec(3 ** (dims - 1), 3) for dims in (2, 3)}
_STENCIL_VALUES = {dims: struct.Struct(f"<{3**dims}d") for dims in (2, 3)}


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
    return stamp_of(raw) if len(raw) == len(_STENCILS[dims].template.data) else None


def stencil_data(raw: bytes, dims: int = 2) -> bytes:
    """The bytes where a serialized stencil Image holds its samples (of a
    message of another size: bytes that are no stencil's)."""
    return raw[_STENCILS[dims].template.fields["data"]]


class StencilData:
    """A tick's signal values by row, as stencil_data would take them from
    each row's serialized signal (b"" for a row not computed), made only for
    the rows asked: a tick of a host's signals is not serialized unless a
    signal is published or compared."""

    def __init__(self, values: np.ndarray, computed: np.ndarray):
        self._values = np.array(values, dtype="<f8")  # an Image's data is little endian
        self._computed = np.array(computed, dtype=bool)

    def __getitem__(self, row: int) -> bytes:
        return self._values[row].tobytes() if self._computed[row] else b""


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
    if not codec.template.matches(raw):
        return None
    values = _STENCIL_VALUES[dims].unpack_from(raw, codec.data_at)
    # A finite sum rules out NaN and infinities; min() then rules out negatives.
    if not (math.isfinite(sum(values)) and min(values) >= 0.0):
        return None
    return stamp_of(raw), np.array(values).reshape((3,) * dims)


def decode_temperature(raw: bytes, codec: ImageCodec) -> tuple[int, np.ndarray] | None:
    """(stamp in ns, field in K) of a serialized fire field, or None if it is
    malformed or holds a value that is not a positive finite temperature."""
    decoded = codec.decode(raw)
    if decoded is None or not (decoded[1].min() > 0.0 and math.isfinite(decoded[1].max())):
        return None
    return decoded
