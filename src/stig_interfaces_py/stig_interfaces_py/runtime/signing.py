"""The signed lockstep in a node process: the run's key, and the publishers
and subscriptions that sign and check every lockstep message with it
(wire/signatures.py says how a message is signed).

The spawner makes the key (32 random bytes from `secrets`) in the run
folder, readable by its user alone, and hands every child the file's path
(`--key-file`), never the key itself (a command line is visible to `ps`).
A process started without a key file runs unsigned: it signs nothing and
takes unsigned messages (the spawner's `--unsigned`, for tools that drive
the lockstep from outside); a signed graph refuses its messages.

A subscription refuses, counts (by reason: results.json's
`rejected_by_reason`) and logs a message that is unsigned, signed with
another key or for another topic, or for a tick already done (more than
one tick older than the newest the topic has brought: the lockstep's own
repeats are never older than that).
"""

import os
import secrets
import struct
import time
from collections import Counter
from pathlib import Path

from rclpy.serialization import deserialize_message, serialize_message

from stig_interfaces_py.runtime.publishing import raw_writer
from stig_interfaces_py.wire.signatures import KEY_BYTES, Refusal, TopicSignature
from stig_interfaces_py.wire.stamps import nanoseconds_tick, stamp_of

LOG_EVERY_S = 1.0  # a refusal of each topic and reason is logged at most this often

# The types whose header.stamp gives a message's tick (the others say how, or have none).
_STAMPED = {
    "sensor_msgs/msg/PointCloud2",
    "diagnostic_msgs/msg/DiagnosticArray",
}


def type_name(msg_type) -> str:
    """A message type's name as ROS writes it: sensor_msgs/msg/Image."""
    module = msg_type.__module__.split(".")
    return f"{module[0]}/{module[1]}/{msg_type.__name__}"


class KeyFileError(ValueError):
    """A key file that cannot be used; the message names the file and why."""


def write_key(path: Path) -> None:
    """A new key at `path`, readable and writable by its owner alone."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as out:
        out.write(secrets.token_bytes(KEY_BYTES))


def read_key(path) -> bytes:
    """The key in the file at `path`; KeyFileError naming what is wrong with it."""
    try:
        key = Path(path).read_bytes()
    except FileNotFoundError:
        raise KeyFileError(f"key file {path} does not exist") from None
    except PermissionError:
        raise KeyFileError(f"key file {path} is not readable by this user") from None
    except OSError as err:
        raise KeyFileError(f"key file {path} cannot be read: {err.strerror}") from None
    if len(key) != KEY_BYTES:
        raise KeyFileError(
            f"key file {path} holds {len(key)} bytes; a lockstep key is {KEY_BYTES} bytes"
        )
    return key


class Signing:
    """A process's part of the signed lockstep: the run's key (None:
    unsigned), and the messages its subscriptions refused, by reason."""

    def __init__(self, key: bytes | None, freq: float):
        self.key = key
        self.freq = freq
        self.refused = Counter()
        self._logged = {}  # (topic, reason) -> when its refusal was last logged

    @classmethod
    def from_key_file(cls, path, freq: float) -> "Signing":
        return cls(None if path is None else read_key(path), freq)

    def summary(self) -> dict:
        return {reason.value: self.refused[reason] for reason in Refusal}

    def refuse(self, node, topic: str, reason: Refusal) -> None:
        """Counts a refused message and logs the first of its topic and
        reason each second. Not rclpy's throttled logging: it looks up its
        caller's frame on every call, which a flood makes thousands a
        second (the process fell behind and its ports dropped the graph's
        own messages)."""
        self.refused[reason] += 1
        now = time.monotonic()
        if now - self._logged.get((topic, reason), -LOG_EVERY_S) >= LOG_EVERY_S:
            self._logged[topic, reason] = now
            node.get_logger().error(f"refused a {topic} message: {reason.value}")

    def publisher(self, node, msg_type, topic: str, qos) -> "SignedPublisher":
        return SignedPublisher(self, node.create_publisher(msg_type, topic, qos), msg_type)

    def subscription(self, node, msg_type, topic: str, callback, qos, raw=True, tick_of=None):
        """A subscription whose callback gets the checked message (its
        bytes without the signature if `raw`, else the message object).
        tick_of(bytes) -> tick or None: how to tell a message's tick, for
        the replay check (by default header.stamp's, if the type has one)."""
        if tick_of is None and type_name(msg_type) in _STAMPED:
            freq = self.freq
            tick_of = lambda checked: nanoseconds_tick(stamp_of(checked), freq)  # noqa: E731
        reader = _CheckedReader(self, node, msg_type, callback, raw, tick_of)
        reader.subscription = node.create_subscription(
            msg_type, topic, reader.on_message, qos, raw=True
        )
        if self.key is not None:
            reader.signature = TopicSignature(
                self.key, reader.subscription.topic_name, type_name(msg_type)
            )
        return reader.subscription


class SignedPublisher:
    """A publisher whose messages (objects or their bytes) go out signed."""

    def __init__(self, signing: Signing, publisher, msg_type):
        self.publisher = publisher
        self._write = raw_writer(publisher)
        self._signature = (
            None
            if signing.key is None
            else TopicSignature(signing.key, publisher.topic_name, type_name(msg_type))
        )

    def publish(self, msg) -> None:
        raw = msg if isinstance(msg, bytes) else serialize_message(msg)
        self._write(raw if self._signature is None else self._signature.sign(raw))

    def get_subscription_count(self) -> int:
        return self.publisher.get_subscription_count()


class _CheckedReader:
    def __init__(self, signing: Signing, node, msg_type, callback, raw: bool, tick_of):
        self._signing, self._node, self._type = signing, node, msg_type
        self._callback, self._raw, self._tick_of = callback, raw, tick_of
        self.signature = None
        self.subscription = None
        self._newest = None  # the newest tick a checked message brought

    def on_message(self, raw: bytes) -> None:
        if self.signature is not None:
            checked = self.signature.check(raw)
            if type(checked) is Refusal:
                self._refuse(checked)
                return
            if self._tick_of is not None and not self._in_step(checked):
                self._refuse(Refusal.REPLAYED)
                return
            raw = checked
        if self._raw:
            self._callback(raw)
            return
        try:
            msg = deserialize_message(raw, self._type)
        except RuntimeError:  # rclpy's RMWError: not a message of this type
            self._node.get_logger().error(
                f"rejected a malformed {self.subscription.topic_name} message",
                throttle_duration_sec=1.0,
            )
            return
        self._callback(msg)

    def _in_step(self, checked: bytes) -> bool:
        try:
            tick = self._tick_of(checked)
        except (struct.error, ValueError, IndexError, OverflowError):
            return True  # malformed: the callback rejects it
        if tick is None:
            return True
        if self._newest is not None and tick < self._newest - 1:
            return False
        self._newest = tick if self._newest is None else max(self._newest, tick)
        return True

    def _refuse(self, reason: Refusal) -> None:
        self._signing.refuse(self._node, self.subscription.topic_name, reason)
