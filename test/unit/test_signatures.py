"""Signed lockstep messages (wire/signatures.py) and the key files
(runtime/signing.py): every lockstep type signs and checks, a signed message
is still a message of its type, and everything without the key is refused."""

import os
import secrets

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64MultiArray

from stig_interfaces_py.model.records import COMMAND, REPORT
from stig_interfaces_py.runtime.signing import KeyFileError, read_key, type_name, write_key
from stig_interfaces_py.wire.clouds import (
    POSE_POINT,
    encode_cloud,
    encode_field,
    read_field,
    read_poses,
)
from stig_interfaces_py.wire.diagnostics import phase_message, read_phase
from stig_interfaces_py.wire.signatures import (
    SIGNATURE_BYTES,
    Refusal,
    TopicSignature,
)
from stig_interfaces_py.wire.stamps import tick_stamp
from stig_interfaces_py.wire.tables import encode_command, encode_table, read_command, read_reports

KEY = bytes(range(32))


def _field() -> bytes:
    position = np.arange(4.0).reshape(2, 2)
    airborne, asked = np.array([True, False]), np.array([True, True])
    return encode_field(np.array([3, 8]), position, airborne, asked, 10.0, 10**9)


def _poses() -> bytes:
    points = np.zeros(3, dtype=POSE_POINT)
    points["drone"], points["x"], points["y"], points["z"] = [4, 5, 6], 1.0, 2.0, 10.0
    return encode_cloud(points, 123_456_789)


def _reports() -> bytes:
    rows = np.zeros(2, dtype=REPORT)
    rows["drone"], rows["tick"], rows["x"] = [0, 1], 17, 3.5
    return encode_table(rows)


def _command() -> bytes:
    command = np.zeros(1, dtype=COMMAND)
    command["tick"], command["swarm_best_x"] = 17, 12.5
    return encode_command(command, np.array([0.0, 1.0, 0.0]))


def _phase() -> bytes:
    return serialize_message(phase_message(tick_stamp(9, 30.0), "firefighting", 0.1, False))


def _ready() -> bytes:
    status = DiagnosticStatus(
        name="/drone_host_000_004", message="ready", values=[KeyValue(key="role", value="host")]
    )
    return serialize_message(status)


# (type, topic, serialized message, read it back as the graph does)
MESSAGES = [
    (PointCloud2, "/lockstep/field", _field(), lambda raw: read_field(raw, 10, 2, 300.0)),
    (PointCloud2, "/drone_poses", _poses(), lambda raw: read_poses(raw, 10, 300.0)),
    (Float64MultiArray, "/drone_reports", _reports(), read_reports),
    (Float64MultiArray, "/mission/command", _command(), lambda raw: read_command(raw, 3)),
    (DiagnosticArray, "/mission/phase", _phase(), None),
    (DiagnosticStatus, "/lockstep/ready", _ready(), None),
]
IDS = [m[1] for m in MESSAGES]


def _signature(msg_type, topic: str, key: bytes = KEY) -> TopicSignature:
    return TopicSignature(key, topic, type_name(msg_type))


@pytest.mark.parametrize("msg_type, topic, raw, read", MESSAGES, ids=IDS)
def test_a_signed_message_checks_to_the_bytes_that_were_signed(msg_type, topic, raw, read):
    signature = _signature(msg_type, topic)
    signed = signature.sign(raw)
    assert len(signed) % 4 == 0 and len(signed) >= len(raw) + SIGNATURE_BYTES
    checked = signature.check(signed)
    assert checked[: len(raw)] == raw and not any(checked[len(raw) :])  # padded to 4 with zeros
    if read is not None:  # the graph's own readers take the checked bytes as the original
        np.testing.assert_equal(read(checked), read(raw))


@pytest.mark.parametrize("msg_type, topic, raw, read", MESSAGES, ids=IDS)
def test_a_signed_message_is_still_a_message_of_its_type(msg_type, topic, raw, read):
    """Every field after the signature keeps its alignment: rclpy reads the
    signed bytes as the original message, but for the signed string."""
    signed = deserialize_message(_signature(msg_type, topic).sign(raw), msg_type)
    original = deserialize_message(raw, msg_type)
    strings = {
        "PointCloud2": ("header", "frame_id"),
        "DiagnosticArray": ("header", "frame_id"),
        "DiagnosticStatus": (None, "name"),
    }
    if msg_type is Float64MultiArray:
        first, original_first = signed.layout.dim[0], original.layout.dim[0]
        field = "label"
    else:
        holder, field = strings[msg_type.__name__]
        first = getattr(signed, holder) if holder else signed
        original_first = getattr(original, holder) if holder else original
    text, original_text = getattr(first, field), getattr(original_first, field)
    assert text.startswith(original_text + "#") and len(text) == len(original_text) + 24
    setattr(first, field, original_text)
    assert signed == original


@pytest.mark.parametrize("msg_type, topic, raw, read", MESSAGES, ids=IDS)
def test_what_lacks_the_key_is_refused(msg_type, topic, raw, read):
    signature = _signature(msg_type, topic)
    assert signature.check(raw) is Refusal.UNSIGNED
    assert signature.check(raw[:6]) is Refusal.UNSIGNED
    assert signature.check(b"") is Refusal.UNSIGNED
    forged = _signature(msg_type, topic, secrets.token_bytes(32)).sign(raw)
    assert signature.check(forged) is Refusal.BAD_SIGNATURE
    # A genuine message replayed on another topic of the same type.
    elsewhere = _signature(msg_type, topic + "_other").sign(raw)
    assert signature.check(elsewhere) is Refusal.BAD_SIGNATURE


@pytest.mark.parametrize("msg_type, topic, raw, read", MESSAGES, ids=IDS)
def test_any_byte_changed_breaks_the_signature(msg_type, topic, raw, read):
    signature = _signature(msg_type, topic)
    signed = signature.sign(raw)
    for at in range(len(signed)):
        altered = bytearray(signed)
        altered[at] ^= 0x01
        assert type(signature.check(bytes(altered))) is Refusal, at


def test_a_signed_cloud_is_not_read_as_a_plain_one():
    """A reader that runs unsigned rejects a signed message as malformed,
    so a graph's halves that disagree on the key stop rather than mix."""
    raw = _poses()
    assert read_poses(_signature(PointCloud2, "/drone_poses").sign(raw), 10, 300.0) is None


def test_the_phase_of_a_signed_message_reads_back():
    signature = _signature(DiagnosticArray, "/mission/phase")
    checked = signature.check(signature.sign(_phase()))
    assert read_phase(deserialize_message(checked, DiagnosticArray))[1] == "firefighting"


def test_a_new_key_is_32_random_bytes_for_its_owner_alone(tmp_path):
    write_key(tmp_path / "a.key")
    write_key(tmp_path / "b.key")
    a, b = read_key(tmp_path / "a.key"), read_key(tmp_path / "b.key")
    assert len(a) == 32 and a != b
    assert os.stat(tmp_path / "a.key").st_mode & 0o777 == 0o600
    with pytest.raises(FileExistsError):  # never written over
        write_key(tmp_path / "a.key")


@pytest.mark.parametrize(
    "make, named",
    [
        (lambda p: None, "does not exist"),
        (lambda p: p.mkdir(), "cannot be read"),
        (lambda p: p.write_bytes(bytes(31)), "holds 31 bytes"),
        (lambda p: p.write_bytes(bytes(33)), "holds 33 bytes"),
    ],
    ids=["missing", "a folder", "short", "long"],
)
def test_a_key_file_that_cannot_be_used_is_named_with_why(tmp_path, make, named):
    path = tmp_path / "lockstep.key"
    make(path)
    with pytest.raises(KeyFileError, match=named) as err:
        read_key(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)
