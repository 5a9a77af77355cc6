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
signals are not signed one by one: each host's field shard computes them
from the world's signed tick (/lockstep/field), and the host checks each
signal against the shard's values. The
types stay the standard ones, `ros2 topic echo` shows the signature as
part of that string, and any reader that ignores it reads the rest. The
24 characters added are a multiple of 8, so every field after the string
keeps its CDR alignment, and the bytes with the signature taken out are
exactly the bytes that were signed.

Signed bytes are padded with zeros to a multiple of 4: Fast DDS delivers a
message from another process padded so, and the signature must cover the
same bytes on both paths.
"""

import hashlib
import hmac
import struct
from enum import Enum

KEY_BYTES = 32
MARK = b"#"
TAG_DIGITS = 23  # 92 bits of the hash; with the mark, 24 characters
SIGNATURE_BYTES = len(MARK) + TAG_DIGITS
_LENGTH = struct.Struct("<I")  # a CDR string's length, its NUL included

# Where the first string of each signed type lies: the offset of its
# uint32 length in the serialized bytes (after the 4-byte encapsulation
# header: a stamp of 8 bytes first, or a sequence's length, or a byte and
# its padding).
FIRST_STRING = {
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
