"""Signed lockstep messages, as serialized bytes: only a holder of the run's
key can make a message that a node of the graph takes.

The idea is MAVLink 2's message signing (a secret shared by the trusted
systems, a truncated keyed hash on every message, stale messages refused);
the hash is the standard library's keyed BLAKE2b. A topic's messages are
signed with a key of their own, derived from the run's key and the topic's
name, so a genuine message replayed on another topic (another drone's
signal, /fire/probes as /drone_poses) fails its check; the tick stamp and
the sender's identity (a host's drone ids, a participant's node name) are
in the signed bytes.

The signature travels in the message's first string (header.frame_id of
the stamped types, the first dimension's label of a MultiArray, the node
name of a DiagnosticStatus), after a '#': "world#<23 hex digits>". The
types stay the standard ones, `ros2 topic echo` shows the signature as
part of that string, and any reader that ignores it reads the rest. The
24 characters added are a multiple of 8, so every field after the string
keeps its CDR alignment, and the bytes with the signature taken out are
exactly the bytes that were signed.

Signed bytes are padded with zeros to a multiple of 4: Fast DDS delivers a
message from another process padded so, and the signature must cover the
same bytes on both paths.

A tick's signals, one per drone, all of one size, are signed and checked
together (sign_all, check_all): one numpy pass splices the signatures in or
out of all of them, and only the hash is computed one message at a time.
"""

import hashlib
import hmac
import struct
from enum import Enum

import numpy as np

KEY_BYTES = 32
MARK = b"#"
TAG_DIGITS = 23  # 92 bits of the hash; with the mark, 24 characters
SIGNATURE_BYTES = len(MARK) + TAG_DIGITS
_LENGTH = struct.Struct("<I")  # a CDR string's length, its NUL included

# Where the first string of each lockstep type lies: the offset of its
# uint32 length in the serialized bytes (after the 4-byte encapsulation
# header: a stamp of 8 bytes first, or a sequence's length, or a byte and
# its padding).
FIRST_STRING = {
    "sensor_msgs/msg/Image": 12,
    "sensor_msgs/msg/PointCloud2": 12,
    "diagnostic_msgs/msg/DiagnosticArray": 12,
    "std_msgs/msg/Float64MultiArray": 8,
    "diagnostic_msgs/msg/DiagnosticStatus": 8,
}


class Refusal(Enum):
    """Why a lockstep message was refused (the keys of results.json's `rejected_by_reason`)."""

    UNSIGNED = "unsigned"  # no signature where one must be
    BAD_SIGNATURE = "bad_signature"  # signed with another key, for another topic, or altered
    REPLAYED = "replayed"  # signed, but for a tick already done


def topic_key(key: bytes, topic: str) -> bytes:
    """The key that signs `topic`'s messages, derived from the run's key."""
    return hashlib.blake2b(
        topic.encode(), key=key, digest_size=KEY_BYTES, person=b"stig-lockstep"
    ).digest()


class TopicSignature:
    """Signs and checks the serialized messages of one topic and type."""

    def __init__(self, key: bytes, topic: str, type_name: str):
        if len(key) != KEY_BYTES:
            raise ValueError(f"a lockstep key is {KEY_BYTES} bytes, not {len(key)}")
        self._key = topic_key(key, topic)
        self._at = FIRST_STRING[type_name]

    def _tag(self, signed: bytes) -> bytes:
        digest = hashlib.blake2b(signed, key=self._key, digest_size=12).hexdigest()
        return digest[:TAG_DIGITS].encode()

    def sign(self, raw: bytes) -> bytes:
        """The message with its signature in its first string."""
        raw = raw + bytes(-len(raw) % 4)
        at = self._at
        (length,) = _LENGTH.unpack_from(raw, at)
        end = at + _LENGTH.size + length - 1  # the string's NUL
        return b"".join(
            (
                raw[:at],
                _LENGTH.pack(length + SIGNATURE_BYTES),
                raw[at + _LENGTH.size : end],
                MARK,
                self._tag(raw),
                raw[end:],
            )
        )

    def check(self, raw: bytes) -> bytes | Refusal:
        """The bytes that were signed (the message without its signature),
        or why the message is refused."""
        at = self._at
        if len(raw) < at + _LENGTH.size:
            return Refusal.UNSIGNED
        (length,) = _LENGTH.unpack_from(raw, at)
        end = at + _LENGTH.size + length - 1
        start = end - SIGNATURE_BYTES
        if length <= SIGNATURE_BYTES or end >= len(raw) or raw[start : start + 1] != MARK:
            return Refusal.UNSIGNED
        signed = b"".join(
            (
                raw[:at],
                _LENGTH.pack(length - SIGNATURE_BYTES),
                raw[at + _LENGTH.size : start],
                raw[end:],
            )
        )
        if not hmac.compare_digest(self._tag(signed), raw[start + 1 : end]):
            return Refusal.BAD_SIGNATURE
        return signed


def _layout(signature: "TopicSignature", raw: bytes) -> tuple[int, int, int]:
    """(where the first string's length lies, that length, where its NUL lies)."""
    at = signature._at
    (length,) = _LENGTH.unpack_from(raw, at)
    return at, length, at + _LENGTH.size + length - 1


def _rows(raws: list[bytes], size: int) -> np.ndarray:
    return np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), size)


def _split(buf: np.ndarray) -> list[bytes]:
    data, size = buf.tobytes(), buf.shape[1]
    return [data[at : at + size] for at in range(0, len(data), size)]


def sign_all(signatures: list[TopicSignature], raws: list[bytes]) -> list[bytes]:
    """raws[i] signed by signatures[i]: messages of one type, size and first
    string, each for its own topic (a tick's signals)."""
    if not raws:
        return []
    size = len(raws[0])
    if size % 4 or any(len(raw) != size for raw in raws):
        return [s.sign(raw) for s, raw in zip(signatures, raws, strict=True)]
    at, length, end = _layout(signatures[0], raws[0])
    tags = b"".join([s._tag(raw) for s, raw in zip(signatures, raws, strict=True)])
    src = _rows(raws, size)
    buf = np.empty((len(raws), size + SIGNATURE_BYTES), dtype=np.uint8)
    buf[:, :at] = src[:, :at]
    buf[:, at : at + _LENGTH.size] = np.frombuffer(
        _LENGTH.pack(length + SIGNATURE_BYTES), np.uint8
    )
    buf[:, at + _LENGTH.size : end] = src[:, at + _LENGTH.size : end]
    buf[:, end] = MARK[0]
    buf[:, end + 1 : end + SIGNATURE_BYTES] = np.frombuffer(tags, np.uint8).reshape(-1, TAG_DIGITS)
    buf[:, end + SIGNATURE_BYTES :] = src[:, end:]
    return _split(buf)


def check_all(signatures: list[TopicSignature], raws: list[bytes]) -> list[bytes | Refusal]:
    """Each of raws[i] checked by signatures[i], as TopicSignature.check:
    messages as sign_all makes them are taken apart together, any other one
    by itself."""
    if not raws:
        return []
    size = len(raws[0])
    first = signatures[0].check(raws[0])
    if type(first) is Refusal or any(len(raw) != size for raw in raws):
        return [s.check(raw) for s, raw in zip(signatures, raws, strict=True)]
    at, length, end = _layout(signatures[0], raws[0])
    start = end - SIGNATURE_BYTES
    src = _rows(raws, size)
    same_string = (src[:, at : at + _LENGTH.size] == src[0, at : at + _LENGTH.size]).all(axis=1)
    same_string &= src[:, start] == MARK[0]
    buf = np.empty((len(raws), size - SIGNATURE_BYTES), dtype=np.uint8)
    buf[:, :at] = src[:, :at]
    buf[:, at : at + _LENGTH.size] = np.frombuffer(
        _LENGTH.pack(length - SIGNATURE_BYTES), np.uint8
    )
    buf[:, at + _LENGTH.size : start] = src[:, at + _LENGTH.size : start]
    buf[:, start:] = src[:, end:]
    signed = _split(buf)
    checked = []
    for signature, raw, original, ok in zip(signatures, raws, signed, same_string, strict=True):
        if not ok:
            checked.append(signature.check(raw))
        elif hmac.compare_digest(signature._tag(original), raw[start + 1 : end]):
            checked.append(original)
        else:
            checked.append(Refusal.BAD_SIGNATURE)
    return checked
