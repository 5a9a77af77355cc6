"""Raw CDR codecs of the lockstep's messages, checked against rclpy's serializer; tick stamps; the
hosts' answers and the mission's once-a-tick messages."""

from fractions import Fraction

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray

from stig_interfaces_py.model.records import COMMAND, COMMAND_FIELDS, REPORT, REPORT_FIELDS
from stig_interfaces_py.wire import clouds, tables
from stig_interfaces_py.wire.cdr import CdrWalk
from stig_interfaces_py.wire.clouds import (
    POSE_POINT,
    cloud_message,
    drops_message,
    encode_cloud,
    encode_drops,
    encode_readings,
    readings_message,
)
from stig_interfaces_py.wire.diagnostics import phase_message, read_phase
from stig_interfaces_py.wire.images import (
    ImageCodec,
    StencilData,
    decode_stencil,
    decode_stencils,
    decode_temperature,
    encode_stencil,
    encode_stencils,
    image_message,
    stencil_data,
    stencil_message,
)
from stig_interfaces_py.wire.stamps import (
    NANOSECONDS,
    nanoseconds_tick,
    tick_nanoseconds,
    tick_stamp,
)
from stig_interfaces_py.wire.tables import (
    command_message,
    encode_command,
    encode_table,
    table_message,
)

BOUND = 1000.0
STAMPS = [0, 1, 33_333_333, NANOSECONDS, 12 * NANOSECONDS + 999_999_999, 3_333_366_666_667]


# CDR padding (content unspecified: rclpy's serializer leaves whatever was in its buffer). Offsets
# count the
# 4-byte encapsulation header; alignment is relative to the payload after it.
# Image: stamp 4-11, frame_id length 12-15, "world\0" 16-21, pad 22-23, height, width 24-31,
# encoding length 32-35, "64FC1\0" 36-41, is_bigendian 42, pad 43, step 44-47, data length 48-51,
# data 52-123.
STENCIL_PADDING = [22, 23, 43]


def with_padding(msg, fill: int) -> bytes:
    """msg serialized by rclpy, every padding byte set to `fill`."""
    raw = bytearray(serialize_message(msg))
    cdr = CdrWalk()
    cdr.message(msg)
    assert cdr.size == len(raw)  # the walk placed the fields where rclpy wrote them
    for start, stop in cdr.padding:
        raw[start:stop] = bytes([fill]) * (stop - start)
    return bytes(raw)


def same_result(a, b) -> bool:
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(map(same_result, a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    return type(a) is type(b) and a == b


def read_in_every_form(reader):
    """`reader`, checking on each call that a message object, its
    serialization with zero padding (what the graph's nodes write) and with
    other padding (which a reader must ignore) all read the same."""

    def read(msg, *args):
        result = reader(msg, *args)
        for fill in (0x00, 0xAB):
            assert same_result(reader(with_padding(msg, fill), *args), result), fill
        return result

    return read


read_command = read_in_every_form(tables.read_command)
read_drops = read_in_every_form(clouds.read_drops)
read_poses = read_in_every_form(clouds.read_poses)
read_readings = read_in_every_form(clouds.read_readings)
read_reports = read_in_every_form(tables.read_reports)


def same_but_padding(a: bytes, b: bytes, padding) -> bool:
    keep = np.ones(len(a), dtype=bool)
    keep[padding] = False
    return len(a) == len(b) and np.array_equal(
        np.frombuffer(a, np.uint8)[keep], np.frombuffer(b, np.uint8)[keep]
    )


def samples(seed=0):
    return np.random.default_rng(seed).uniform(0.0, 2.0, (3, 3))


def time_of(nanoseconds):
    sec, nanosec = divmod(nanoseconds, NANOSECONDS)
    return Time(sec=sec, nanosec=nanosec)


def hand_built_image(values, frame="world", encoding="64FC1", height=3, width=3, stamp=None):
    """An Image built field by field, the way any ROS node would."""
    msg = Image()
    msg.header.stamp = Time() if stamp is None else stamp
    msg.header.frame_id = frame
    msg.height, msg.width, msg.encoding, msg.is_bigendian = height, width, encoding, 0
    msg.step = width * 8
    msg.data = np.asarray(values, dtype=np.float64).tobytes()
    return msg


# ---- stencil
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ns", STAMPS)
def test_stencil_round_trip(ns):
    values = samples(ns % 97)
    stamp, decoded = decode_stencil(encode_stencil(values, ns))
    assert stamp == ns
    assert np.array_equal(decoded, values)


@pytest.mark.parametrize("ns", STAMPS)
def test_encode_stencil_matches_rclpy(ns):
    values = samples(1)
    raw = encode_stencil(values, ns)
    assert len(raw) == 124
    assert same_but_padding(
        raw, serialize_message(stencil_message(values, time_of(ns))), STENCIL_PADDING
    )
    msg = deserialize_message(raw, Image)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(ns, NANOSECONDS)
    assert msg.header.frame_id == "world" and msg.encoding == "64FC1"
    assert (msg.height, msg.width, msg.step, msg.is_bigendian) == (3, 3, 24, 0)
    assert np.array_equal(np.frombuffer(bytes(msg.data), dtype=np.float64).reshape(3, 3), values)


@pytest.mark.parametrize("shape", [(3, 3), (3, 3, 3)])
def test_stencils_encoded_together_are_each_one_encoded_alone(shape):
    values = np.random.default_rng(3).random((5, *shape))
    together = encode_stencils(values, 123_456_789_012)
    assert together == [encode_stencil(v, 123_456_789_012) for v in values]
    for raw, v in zip(together, values):
        stamp, decoded = decode_stencil(raw, len(shape))
        assert stamp == 123_456_789_012 and np.array_equal(decoded, v)
    assert encode_stencils(values[:0], 0) == []


@pytest.mark.parametrize("shape", [(3, 3), (3, 3, 3)])
def test_stencil_data_of_values_is_that_of_their_serialized_signals(shape):
    values = np.random.default_rng(5).random((4, *shape))
    data = StencilData(values, [True, False, True, True])
    values[0] = 9.0  # the values as they were given
    signals = encode_stencils(np.random.default_rng(5).random((4, *shape)), 7)
    dims = len(shape)
    assert [data[row] for row in range(4)] == [
        stencil_data(signals[0], dims),
        b"",
        stencil_data(signals[2], dims),
        stencil_data(signals[3], dims),
    ]


def test_stencil_rows_keep_their_order():
    values = np.arange(9, dtype=float).reshape(3, 3)  # row 0 north: 0, 1, 2
    _, decoded = decode_stencil(serialize_message(stencil_message(values, Time())))
    np.testing.assert_array_equal(decoded[0], [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(decoded[:, 0], [0.0, 3.0, 6.0])


def test_a_stencil_serialized_by_rclpy_from_a_plain_message_decodes():
    values = samples(2)
    raw = serialize_message(hand_built_image(values, stamp=Time(sec=7, nanosec=250)))
    stamp, decoded = decode_stencil(raw)
    assert stamp == 7 * NANOSECONDS + 250
    assert np.array_equal(decoded, values)


def test_zero_samples_are_valid():
    stamp, decoded = decode_stencil(encode_stencil(np.zeros((3, 3)), 5))
    assert stamp == 5 and not decoded.any()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, -1e-300, -1.0])
@pytest.mark.parametrize("where", [(0, 0), (1, 1), (2, 2)])
def test_stencil_rejects_non_finite_and_negative_samples(bad, where):
    values = samples(3)
    values[where] = bad
    assert decode_stencil(encode_stencil(values, 0)) is None
    assert decode_stencil(serialize_message(hand_built_image(values))) is None


@pytest.mark.parametrize(
    "msg",
    [
        hand_built_image(np.ones((4, 4)), height=4, width=4),
        hand_built_image(np.ones((2, 3)), height=2, width=3),
        hand_built_image(np.ones((3, 3)), height=1, width=9),
        hand_built_image(np.ones((3, 3)), encoding="32FC2"),
        hand_built_image(np.ones((3, 3)), encoding="64FC"),
        hand_built_image(np.ones((3, 3)), frame="map"),
        hand_built_image(np.ones((3, 3)), frame="worlds"),
        hand_built_image(np.ones((3, 3)), frame="World"),
        hand_built_image(np.ones((3, 4)), width=4),
    ],
    ids=[
        "4x4",
        "2x3",
        "1x9",
        "encoding",
        "short encoding",
        "frame map",
        "frame worlds",
        "frame World",
        "3x4",
    ],
)
def test_stencil_rejects_other_images(msg):
    assert decode_stencil(serialize_message(msg)) is None


def test_stencil_rejects_a_big_endian_image_and_truncated_bytes():
    msg = hand_built_image(np.ones((3, 3)))
    msg.is_bigendian = 1
    assert decode_stencil(serialize_message(msg)) is None
    raw = encode_stencil(np.ones((3, 3)), 0)
    assert decode_stencil(raw[:-8]) is None
    assert decode_stencil(raw + bytes(8)) is None
    assert decode_stencil(b"") is None


def test_stencils_decoded_together_are_each_one_decoded_alone():
    """A host checks a tick's signals in one pass (decode_stencils): it must
    accept and read exactly what decode_stencil does, message by message."""
    good = encode_stencil(samples(4), 77)
    big_endian = hand_built_image(samples(5))
    big_endian.is_bigendian = 1
    negative, non_finite = samples(6), samples(7)
    negative[1, 2], non_finite[0, 1] = -1.0, np.nan
    raws = [
        good,
        serialize_message(hand_built_image(samples(8))),
        encode_stencil(np.zeros((3, 3)), 0),
        encode_stencil(negative, 0),
        encode_stencil(non_finite, 0),
        serialize_message(hand_built_image(np.ones((3, 3)), frame="map")),
        serialize_message(hand_built_image(np.ones((3, 3)), encoding="32FC2")),
        serialize_message(big_endian),
        good[:-8],
        good + bytes(8),
        b"",
        encode_stencil(np.ones((3, 3, 3)), 0),
    ]
    together, well = decode_stencils(raws)
    alone = [decode_stencil(raw) for raw in raws]
    assert well.tolist() == [decoded is not None for decoded in alone] == [True] * 3 + [False] * 9
    for values, decoded in zip(together[well], [d for d in alone if d is not None]):
        assert np.array_equal(values, decoded[1])
    cube = np.random.default_rng(9).random((4, 3, 3, 3))
    together, well = decode_stencils(encode_stencils(cube, 0), dims=3)
    assert well.all() and np.array_equal(together, cube)
    assert decode_stencils([])[0].shape == (0, 3, 3)


def test_stencil_rejects_a_host_answer():
    assert (
        decode_stencil(serialize_message(cloud_message(poses([0], [(1.0, 2.0, 3.0)]), Time())))
        is None
    )


# ---- a host's answer
# ----------------------------------------------------------------------------------------


def poses(ids, xyz):
    points = np.zeros(len(ids), dtype=POSE_POINT)
    points["drone"] = ids
    for k, name in enumerate("xyz"):
        points[name] = np.asarray(xyz, dtype=float).reshape(-1, 3)[:, k]
    return points


def through_rclpy(msg):
    return deserialize_message(serialize_message(msg), PointCloud2)


@pytest.mark.parametrize("ns", STAMPS)
def test_host_answer_round_trips_through_rclpy(ns):
    xyz = [(12.5, -3.25, 10.0), (-999.0, 1000.0, 0.0), (0.0, 0.0, 0.1)]
    msg = through_rclpy(cloud_message(poses([7, 2, 99], xyz), time_of(ns)))
    stamp, ids, decoded = read_poses(msg, 100, BOUND)
    assert stamp == ns and ids.tolist() == [7, 2, 99] and np.array_equal(decoded, xyz)
    assert msg.header.frame_id == "world" and msg.point_step == 32 and msg.width == 3
    assert [(f.name, f.offset, f.datatype) for f in msg.fields] == [
        ("x", 0, 8),
        ("y", 8, 8),
        ("z", 16, 8),
        ("drone", 24, 6),
    ]  # FLOAT64, UINT32


def test_a_host_answer_for_no_drone_is_well_formed():
    stamp, ids, xyz = read_poses(cloud_message(poses([], []), time_of(5)), 100, BOUND)
    assert stamp == 5 and ids.shape == (0,) and xyz.shape == (0, 3)


@pytest.mark.parametrize(
    "xyz",
    [
        (np.nan, 0.0, 0.0),
        (0.0, np.nan, 0.0),
        (0.0, 0.0, np.nan),
        (np.inf, 0.0, 0.0),
        (0.0, -np.inf, 0.0),
        (1000.5, 0.0, 0.0),
        (0.0, -1001.0, 0.0),
        (0.0, 0.0, 2000.0),
    ],
)
def test_host_answer_rejects_non_finite_and_out_of_bound(xyz):
    assert (
        read_poses(cloud_message(poses([0, 1], [(1.0, 2.0, 3.0), xyz]), Time()), 100, BOUND)
        is None
    )


def test_host_answer_on_the_bound_is_accepted():
    assert read_poses(cloud_message(poses([3], [(-BOUND, BOUND, 0.0)]), Time()), 100, BOUND)[
        2
    ].tolist() == [[-BOUND, BOUND, 0.0]]


def test_host_answer_rejects_unknown_and_repeated_drones():
    assert read_poses(cloud_message(poses([100], [(1.0, 2.0, 3.0)]), Time()), 100, BOUND) is None
    assert (
        read_poses(cloud_message(poses([4, 4], [(1.0, 2.0, 3.0)] * 2), Time()), 100, BOUND) is None
    )


def test_host_answer_rejects_other_layouts_and_frames():
    good = cloud_message(poses([1], [(1.0, 2.0, 3.0)]), Time())
    assert read_poses(good, 100, BOUND) is not None
    assert read_poses(drops_message(np.ones((1, 3)), Time()), 100, BOUND) is None
    for change in (
        lambda m: setattr(m.header, "frame_id", "map"),
        lambda m: setattr(m.fields[3], "datatype", 7),
        lambda m: setattr(m.fields[0], "offset", 8),
        lambda m: setattr(m, "is_bigendian", True),
        lambda m: setattr(m, "data", bytes(m.data)[:-1]),
        lambda m: setattr(m, "width", 2),
        lambda m: setattr(m, "point_step", 24),
    ):
        msg = through_rclpy(good)
        change(msg)
        assert read_poses(msg, 100, BOUND) is None


@pytest.mark.parametrize("dims", [2, 3])
def test_the_worlds_tick_round_trips_through_rclpy_with_each_drones_flags(dims):
    position = np.array([[1.5, -2.25, 3.0], [99.0, 0.0, 0.0], [0.1, 0.2, 12.0]])[:, :dims]
    airborne, asked = np.array([True, False, True]), np.array([True, True, False])
    raw = clouds.encode_field(np.array([2, 5, 40]), position, airborne, asked, 10.0, 77)
    msg = deserialize_message(raw, PointCloud2)
    assert msg.header.frame_id == "world" and msg.point_step == 32 and msg.width == 3
    assert [(f.name, f.offset, f.datatype) for f in msg.fields] == [
        ("x", 0, 8),
        ("y", 8, 8),
        ("z", 16, 8),
        ("drone", 24, 6),
        ("flags", 28, 6),
    ]
    for form in (raw, msg):
        stamp, ids, read_position, read_airborne, read_asked = clouds.read_field(
            form, 41, dims, BOUND
        )
        assert stamp == 77 and ids.tolist() == [2, 5, 40]
        assert np.array_equal(read_position, position)
        assert read_airborne.tolist() == airborne.tolist()
        assert read_asked.tolist() == asked.tolist()
    z = clouds.read_cloud(raw, clouds.FIELD_POINT)[1]
    z = np.frombuffer(z, dtype=clouds.FIELD_POINT)["z"]
    assert z.tolist() == ([10.0, 0.0, 10.0] if dims == 2 else [3.0, 0.0, 12.0])  # a pose's z


def test_the_worlds_tick_is_refused_out_of_order_out_of_bound_or_with_unknown_flags():
    def field(ids=(1, 2), x=0.0, flags=None):
        raw = clouds.encode_field(
            np.array(ids),
            np.array([[x, 0.0], [1.0, 1.0]]),
            np.ones(2, bool),
            np.ones(2, bool),
            10.0,
            0,
        )
        if flags is None:
            return raw
        msg = deserialize_message(raw, PointCloud2)
        points = np.frombuffer(bytes(msg.data), dtype=clouds.FIELD_POINT).copy()
        points["flags"][0] = flags
        msg.data = points.tobytes()
        return msg

    assert clouds.read_field(field(), 10, 2, BOUND) is not None
    for bad in (
        field(ids=(2, 1)),  # not in drone order: the field's sums would round otherwise
        field(ids=(1, 1)),
        field(ids=(1, 10)),  # no such drone
        field(x=np.nan),
        field(x=BOUND * 2),
        field(flags=4),
    ):
        assert clouds.read_field(bad, 10, 2, BOUND) is None
    assert (
        clouds.read_field(cloud_message(poses([1], [(1.0, 2.0, 3.0)]), Time()), 10, 2, BOUND)
        is None
    )


# ---- ticks --------------------------------------------------------------------------------------
# ------------


@pytest.mark.parametrize("freq", [30.0, 40.0, 50.0, 80.0, 100.0])
def test_tick_stamps_round_trip(freq):
    exact = Fraction(NANOSECONDS) / Fraction(freq)
    previous = -1
    for tick in range(100_001):
        ns = tick_nanoseconds(tick, freq)
        assert nanoseconds_tick(ns, freq) == tick
        assert ns > previous
        previous = ns
    # tick k is stamped k / f rounded to the nanosecond
    for tick in (0, 1, 2, 3, 7, 999, 12_345, 99_999, 100_000):
        assert tick_nanoseconds(tick, freq) == round(tick * exact)


@pytest.mark.parametrize("freq", [30.0, 40.0, 50.0, 80.0, 100.0])
@pytest.mark.parametrize("tick", [0, 1, 29, 30, 31, 3599, 100_000])
def test_tick_stamp_messages_round_trip(freq, tick):
    stamp = tick_stamp(tick, freq)
    assert 0 <= stamp.nanosec < NANOSECONDS
    assert stamp.sec * NANOSECONDS + stamp.nanosec == tick_nanoseconds(tick, freq)
    assert nanoseconds_tick(stamp.sec * NANOSECONDS + stamp.nanosec, freq) == tick


def test_encoded_tick_stamps_decode_to_the_tick():
    freq = 30.0
    for tick in (0, 1, 2, 29, 30, 31, 100_000):
        ns, _ = decode_stencil(encode_stencil(np.ones((3, 3)), tick_nanoseconds(tick, freq)))
        assert nanoseconds_tick(ns, freq) == tick


@pytest.mark.parametrize("fill", [0x00, 0xFF, 0x5A])
def test_decoders_ignore_the_content_of_padding_bytes(fill):
    values = samples(4)
    raw = bytearray(encode_stencil(values, 17))
    for at in STENCIL_PADDING:
        raw[at] = fill
    stamp, decoded = decode_stencil(bytes(raw))
    assert stamp == 17 and np.array_equal(decoded, values)


@pytest.mark.parametrize("at", [0, 1, 12, 16, 20, 21, 24, 28, 32, 36, 40, 41, 42, 44, 48])
def test_stencil_rejects_a_changed_fixed_byte(at):
    raw = bytearray(encode_stencil(samples(5), 0))
    raw[at] ^= 0x01
    assert decode_stencil(bytes(raw)) is None


# ---- the mission's streams
# -------------------------------------------------------------------------------


def test_fire_field_round_trip_matches_rclpy_and_rejects_what_is_not_kelvin():
    codec = ImageCodec(200, 200)
    field = np.random.default_rng(1).uniform(290.0, 1200.0, (200, 200))
    raw = codec.encode(field, 3_333_366_666_667)
    assert same_but_padding(
        raw, serialize_message(image_message(field, time_of(3_333_366_666_667))), STENCIL_PADDING
    )
    stamp, values = decode_temperature(raw, codec)
    assert stamp == 3_333_366_666_667 and np.array_equal(values, field)
    for bad in (np.nan, np.inf, 0.0, -5.0):
        spoilt = field.copy()
        spoilt[7, 9] = bad
        assert decode_temperature(codec.encode(spoilt, 0), codec) is None
    assert decode_temperature(encode_stencil(samples(), 0), codec) is None  # another size


def test_the_image_codec_computes_the_padding_rclpy_leaves():
    codec = ImageCodec(3, 3)
    compared = np.zeros(len(codec.template.data), dtype=bool)
    for start, stop, _ in codec.template.fixed_spans:
        compared[start:stop] = True
    compared[4:12] = compared[codec.data_at :] = True  # the stamp and the data, written by encode
    assert np.flatnonzero(~compared).tolist() == STENCIL_PADDING


def report_rows(n, seed=2):
    rows = np.zeros(n, dtype=REPORT)
    for k, name in enumerate(REPORT_FIELDS):
        rows[name] = np.random.default_rng(seed + k).uniform(0.0, 900.0, n)
    return rows


def through_rclpy_table(msg):
    return deserialize_message(serialize_message(msg), Float64MultiArray)


@pytest.mark.parametrize("n", [0, 1, 25])
def test_report_tables_round_trip_through_rclpy_by_field_name(n):
    rows = report_rows(n)
    msg = through_rclpy_table(table_message(rows))
    assert [(d.label, d.size) for d in msg.layout.dim] == [
        ("drone", n),
        (",".join(REPORT_FIELDS), len(REPORT_FIELDS)),
    ]
    decoded = read_reports(msg)
    assert decoded.dtype.names == REPORT_FIELDS and np.array_equal(decoded, rows)
    if n:
        assert decoded["best_k"][-1] == rows["best_k"][-1]  # read by name


def test_report_tables_reject_non_finite_values_and_other_layouts():
    rows = report_rows(3)
    spoilt = rows.copy()
    spoilt["battery"][1] = np.nan
    assert read_reports(table_message(spoilt)) is None
    assert read_reports(command_message(np.zeros(1, dtype=COMMAND), np.zeros(3))) is None
    for change in (
        lambda m: setattr(m.layout.dim[1], "label", ",".join(reversed(REPORT_FIELDS))),
        lambda m: setattr(m.layout.dim[0], "size", 2),
        lambda m: setattr(m.layout, "data_offset", 1),
        lambda m: setattr(m, "data", list(m.data)[:-1]),
    ):
        msg = through_rclpy_table(table_message(rows))
        change(msg)
        assert read_reports(msg) is None


def test_commands_round_trip_with_one_landing_flag_per_drone():
    command = np.zeros(1, dtype=COMMAND)
    command["tick"], command["phase"], command["swarm_best_k"] = 12, 3, 812.5
    land = np.array([0.0, 1.0, 1.0, 0.0])
    decoded, flags = read_command(through_rclpy_table(command_message(command, land)), 4)
    assert decoded.dtype.names == COMMAND_FIELDS and decoded == command[0]
    assert decoded["phase"] == 3 and decoded["swarm_best_k"] == 812.5
    assert np.array_equal(flags, land)
    assert read_command(command_message(command, land), 5) is None  # another swarm size
    spoilt = command.copy()
    spoilt["swarm_best_x"] = np.inf
    assert read_command(command_message(spoilt, land), 4) is None
    assert read_command(table_message(report_rows(1)), 4) is None


def test_drops_round_trip_and_reject_other_layouts_and_non_finite_values():
    drops = np.array([[10.0, 20.0, 1.0], [30.5, 40.25, 2.0]])
    stamp, decoded = read_drops(
        deserialize_message(
            serialize_message(drops_message(drops, tick_stamp(7, 30.0))), PointCloud2
        )
    )
    assert nanoseconds_tick(stamp, 30.0) == 7 and np.array_equal(decoded, drops)
    assert read_drops(drops_message(np.zeros((0, 3)), Time()))[1].shape == (
        0,
        3,
    )  # a tick without drops
    assert read_drops(drops_message(np.array([[np.nan, 1.0, 1.0]]), Time())) is None
    other = drops_message(drops, Time())
    other.fields[2].name = "z"
    assert read_drops(other) is None


def test_readings_round_trip_through_rclpy_and_reject_what_is_not_kelvin():
    ids, temperature = np.array([7, 2, 99]), np.array([300.0, 1234.5678, 293.15])
    msg = through_rclpy(readings_message(ids, temperature, tick_stamp(9, 30.0)))
    stamp, got_ids, got = read_readings(msg)
    assert nanoseconds_tick(stamp, 30.0) == 9 and got_ids.tolist() == [7, 2, 99]
    assert np.array_equal(got, temperature) and msg.point_step == 16
    for bad in (0.0, -1.0, np.nan, np.inf):
        assert read_readings(readings_message(ids[:1], np.array([bad]), Time())) is None
    assert read_readings(cloud_message(poses([1], [(0.0, 0.0, 0.0)]), Time())) is None


@pytest.mark.parametrize("n", [0, 1, 2, 25])
def test_messages_encoded_without_objects_are_those_rclpy_serializes(n):
    """encode_* write what serialize_message writes for the message object
    (padding zeroed), and the graph reads them in place."""
    rng = np.random.default_rng(n)
    ids = np.arange(n)
    points = poses(ids, rng.uniform(-100.0, 100.0, (n, 3)))
    temperature, drops = rng.uniform(290.0, 900.0, n), rng.uniform(0.0, 50.0, (n, 3))
    command = np.zeros(1, dtype=COMMAND)
    command["tick"], command["swarm_best_k"] = 9, 701.25
    land = (rng.random(n + 3) > 0.5).astype(float)
    stamp = 12 * NANOSECONDS + 345
    cases = [
        (encode_cloud(points, stamp), cloud_message(points, time_of(stamp)), POSE_POINT),
        (
            encode_readings(ids, temperature, stamp),
            readings_message(ids, temperature, time_of(stamp)),
            clouds.READING_POINT,
        ),
        (
            encode_drops(drops, stamp),
            drops_message(drops, time_of(stamp)),
            clouds.DROP_POINT,
        ),
        (encode_table(report_rows(n)), table_message(report_rows(n)), REPORT),
        (encode_command(command, land), command_message(command, land), None),
    ]
    for raw, msg, _ in cases:
        assert raw == with_padding(msg, 0x00)
    for raw, msg, point in cases[:3]:
        assert clouds.cloud_codec(point).payload(raw) == (stamp, bytes(msg.data))
    assert tables.table_codec(REPORT).payload(cases[3][0])[1] == report_rows(n).tobytes()
    assert tables.command_codec(n + 3).payload(cases[4][0]) is not None


def test_bytes_that_are_not_a_message_read_as_none():
    for raw in (b"", b"\x00\x01\x00\x00garbage", bytes(3)):
        assert clouds.read_poses(raw, 100, BOUND) is None
        assert tables.read_reports(raw) is None
        assert tables.read_command(raw, 4) is None


def test_phase_messages_round_trip_and_others_are_not_phases():
    stamp, phase, finished = read_phase(
        phase_message(tick_stamp(90, 30.0), "landing", 41.2, False)
    )
    assert (nanoseconds_tick(stamp, 30.0), phase, finished) == (90, "landing", False)
    assert read_phase(phase_message(Time(), "landed", 1.0, True))[2] is True
    assert read_phase(DiagnosticArray()) is None
