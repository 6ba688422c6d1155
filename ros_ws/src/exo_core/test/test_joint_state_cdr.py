"""The lockstep JointState codec against rclpy's own serializer, both directions."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from exo_core.joint_state_cdr import (
    CdrError,
    EffortReader,
    JointStateEncoder,
    decode_joint_state,
)

CASES = [
    (["a"], [1.0], [], []),
    (["phi_stance_leg", "theta1_swing_thigh", "x", "longer_name_here"], [0.1] * 4, [2.0] * 4, []),
    (["j1", "j22", "j333"], [], [], [-3.5, 1e-300, 7.0]),
    ([], [], [], []),
    (["ab", "abc", "abcd", "abcde", "abcdef"], [1.0, 2, 3, 4, 5], [5.0, 4, 3, 2, 1], [0.5] * 5),
]


@pytest.mark.parametrize("names, pos, vel, eff", CASES)
@pytest.mark.parametrize("t_ns", [0, 1_234_567_891, 7_000_000_001])
def test_encoder_matches_rclpy(
    names: list[str], pos: list[float], vel: list[float], eff: list[float], t_ns: int
) -> None:
    ours = JointStateEncoder(names).encode(t_ns, pos, vel, eff)
    msg = deserialize_message(ours, JointState)
    assert list(msg.name) == names
    assert list(msg.position) == pos and list(msg.velocity) == vel and list(msg.effort) == eff
    assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == t_ns
    # (rclpy's own bytes for it carry trailing slack and uninitialised padding, so they are not
    # compared byte for byte; what a subscriber reads is.)


@pytest.mark.parametrize("names, pos, vel, eff", CASES)
def test_decoder_reads_rclpy_bytes(
    names: list[str], pos: list[float], vel: list[float], eff: list[float]
) -> None:
    msg = JointState(name=names, position=pos, velocity=vel, effort=eff)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.header.frame_id = "odd_frame"
    out = decode_joint_state(serialize_message(msg))
    assert out.t_ns == 12_000_000_345 and list(out.names) == names
    assert out.frame_id == "odd_frame"
    assert out.position.tolist() == pos and out.velocity.tolist() == vel
    assert out.effort.tolist() == eff


def test_equal_messages_give_equal_bytes() -> None:
    enc = JointStateEncoder(["a", "b"])
    assert enc.encode(5, [1.0, 2.0], [], []) == enc.encode(5, [1.0, 2.0], [], [])


@pytest.mark.parametrize("junk", [b"", b"\x01\x02", b"\x00\x01\x00\x00\x01", bytes(range(40))])
def test_garbage_is_a_clear_error(junk: bytes) -> None:
    with pytest.raises(CdrError):
        decode_joint_state(junk)


def test_nan_survives_the_round_trip() -> None:
    data = JointStateEncoder(["a"]).encode(0, [], [], [float("nan")])
    assert np.isnan(decode_joint_state(data).effort[0])


@pytest.mark.parametrize("frame_id", ["", "pd", "fl_lqr", "a_longer_controller_name"])
def test_frame_id_round_trip(frame_id: str) -> None:
    enc = JointStateEncoder(["a", "bb"])
    data = enc.encode(3, [1.0, 2.0], [], [0.5, 0.25], frame_id=frame_id)
    msg = deserialize_message(data, JointState)
    assert msg.header.frame_id == frame_id and list(msg.effort) == [0.5, 0.25]
    assert decode_joint_state(data).frame_id == frame_id


def _same(a: object, b: object) -> bool:
    fields = ("t_ns", "frame_id", "names", "position", "velocity", "effort")
    return all(
        np.array_equal(getattr(a, f), getattr(b, f), equal_nan=f in fields[3:]) for f in fields
    )


def test_a_known_layout_is_read_as_a_full_parse_reads_it() -> None:
    """The fast path (a message laid out as one parsed before) gives what the full parse gives:
    other stamps and values, other counts at the same length (4 + 4 against 3 + 5 positions and
    velocities), other frames and names, an empty array; big-endian bytes are always parsed."""
    from exo_core import joint_state_cdr as cdr

    rng = np.random.default_rng(3)
    enc = JointStateEncoder(["a", "b", "c", "d"])
    cases = [
        enc.encode(int(t), *(rng.normal(size=(3, 4)).tolist()), frame)
        for t in rng.integers(0, 10**12, 20)
        for frame in ("", "lqr", "pd")
    ]
    cases += [
        enc.encode(5, [1.0, 2.0, 3.0], [4.0] * 5, [0.5] * 4, "lqr"),  # same length, other counts
        enc.encode(5, [], [], [1.0, 2.0, 3.0, 4.0], "lqr"),
        JointStateEncoder(["a", "x", "c", "d"]).encode(7, [1.0] * 4, [2.0] * 4, [3.0] * 4, "lqr"),
    ]
    for data in cases:
        got = decode_joint_state(data)
        assert _same(got, cdr._parse(data))
        assert _same(decode_joint_state(data), got)  # read again, now through its layout
    msg = JointState(name=["a"], position=[1.0], velocity=[2.0], effort=[3.0])
    little = serialize_message(msg)
    big = b"\x00\x00" + little[2:4] + bytes(little[4:])  # a big-endian header over LE bytes
    with pytest.raises(CdrError):  # read as big-endian, the counts are absurd
        decode_joint_state(big)
    assert sum(map(len, cdr._LAYOUTS.values())) <= cdr._MAX_LAYOUTS


@pytest.mark.parametrize("frame_id", ["", "lqr"])
def test_arrays_encode_as_their_lists_do(frame_id: str) -> None:
    """float64 arrays are written as their own bytes; any other values are packed: the same."""
    enc = JointStateEncoder(["a", "bb", "ccc", "d"])
    rng = np.random.default_rng(5)
    pos, vel = rng.normal(size=4), rng.normal(size=(4, 2))[:, 0]  # the second not contiguous
    eff = np.arange(4, dtype=np.float32)
    want = enc.encode(9, pos.tolist(), vel.tolist(), eff.tolist(), frame_id)
    assert enc.encode(9, pos, vel, eff, frame_id) == want
    assert enc.encode(9, tuple(pos), vel, (), frame_id) == enc.encode(
        9, pos.tolist(), vel.tolist(), [], frame_id
    )


def test_a_memoryview_decodes_as_its_bytes() -> None:
    """A reader's buffer (memoryview) reads as bytes do; the fast path compares in place."""
    data = JointStateEncoder(["a", "b"]).encode(5, [1.0, 2.0], [3.0, 4.0], [5.0, 6.0], "x")
    for _ in range(2):  # parsed, then at its layout
        assert _same(decode_joint_state(memoryview(data)), decode_joint_state(data))


COMMAND = ("hip_vertical", "thigh", "knee")


@pytest.mark.parametrize("frame", ["lqr", "impedance", "a_longer_controller_name"])
def test_the_effort_reader_reads_what_the_decoder_reads(frame: str) -> None:
    """The asked controller's answers: the same stamp and efforts, NaN and inf included."""
    reader, encoder = EffortReader(COMMAND), JointStateEncoder(COMMAND)
    rng = np.random.default_rng(5)
    for t_ns in (0, 1_000_000, 7_000_000_001, 2**31 * 1_000_000_000 - 1):
        for eff in (rng.normal(0.0, 100.0, 3), np.array([np.nan, np.inf, -0.0])):
            data = encoder.encode(t_ns, (), (), eff, frame)
            got = reader.read(data, frame)
            msg = decode_joint_state(data)
            assert got is not None
            assert got[0] == msg.t_ns == t_ns
            assert np.array(got[1]).tobytes() == msg.effort.tobytes()


def test_the_effort_reader_leaves_every_other_layout_to_the_decoder() -> None:
    reader, encoder = EffortReader(COMMAND), JointStateEncoder(COMMAND)
    good = encoder.encode(5_000_000, (), (), [1.0, 2.0, 3.0], "lqr")
    assert reader.read(good, "lqr") is not None
    others = {
        "another signer": encoder.encode(5_000_000, (), (), [1.0, 2.0, 3.0], "pd"),
        "other names": JointStateEncoder(("a", "b", "c")).encode(
            5_000_000, (), (), [1.0] * 3, "lqr"
        ),
        "two names": JointStateEncoder(COMMAND[:2]).encode(5_000_000, (), (), [1.0] * 2, "lqr"),
        "positions too": encoder.encode(5_000_000, [0.0] * 3, (), [1.0] * 3, "lqr"),
        "an effort short": encoder.encode(5_000_000, (), (), [1.0] * 2, "lqr"),
        "truncated": good[:-1],
        "a byte more": good + b"\x00",
        "big endian": b"\x00\x00" + good[2:],
        "nonzero padding": good[:-25] + b"\x01" + good[-24:],
    }
    for why, data in others.items():
        assert reader.read(data, "lqr") is None, why
    serialized = serialize_message(
        JointState(name=list(COMMAND), effort=[1.0, 2.0, 3.0], header=Header(frame_id="lqr"))
    )
    got = reader.read(serialized, "lqr")  # rclpy's own bytes: read only where they agree
    if got is not None:
        assert got[1] == (1.0, 2.0, 3.0)
