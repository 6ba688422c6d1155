"""The JointState CDR decoder takes any bytes: a JointStateData or a CdrError, nothing else.

Random bytes, and random corruptions (flipped, cut, lengthened) of valid messages, from a fixed
seed so that a failure reproduces.
"""

from __future__ import annotations

import random

import numpy as np

from exo_core.joint_state_cdr import CdrError, JointStateEncoder, decode_joint_state

SEED = 14
CASES = 3000


def _valid(rng: random.Random) -> bytes:
    n = rng.randrange(0, 8)
    names = [f"j{i}" * rng.randrange(1, 4) for i in range(n)]
    values = [[rng.uniform(-1e3, 1e3) for _ in range(rng.choice((0, n)))] for _ in range(3)]
    frame = "x" * rng.randrange(0, 12)
    return JointStateEncoder(names).encode(rng.randrange(0, 10**12), *values, frame)


def _corrupt(data: bytes, rng: random.Random) -> bytes:
    b = bytearray(data)
    kind = rng.randrange(4)
    if kind == 0 and b:
        for _ in range(rng.randrange(1, 6)):
            b[rng.randrange(len(b))] = rng.randrange(256)
    elif kind == 1:
        b = b[: rng.randrange(len(b) + 1)]
    elif kind == 2:
        b += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
    else:  # a huge length field where a count is
        at = rng.randrange(4, max(5, len(b) - 4))
        b[at : at + 4] = rng.choice((b"\xff\xff\xff\x7f", b"\x00\x00\x00\x80"))
    return bytes(b)


def test_random_and_corrupted_bytes_give_a_state_or_a_cdr_error() -> None:
    rng = random.Random(SEED)
    decoded = refused = 0
    for i in range(CASES):
        if i % 3 == 0:
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 120)))
        else:
            data = _corrupt(_valid(rng), rng)
        try:
            msg = decode_joint_state(data)
        except CdrError:
            refused += 1
            continue
        decoded += 1
        assert isinstance(msg.names, tuple)
        for values in (msg.position, msg.velocity, msg.effort):
            assert isinstance(values, np.ndarray) and values.dtype == np.float64
    assert decoded and refused  # both kinds occurred


def test_valid_messages_round_trip() -> None:
    rng = random.Random(SEED + 1)
    for _ in range(500):
        data = _valid(rng)
        msg = decode_joint_state(data)
        assert (
            JointStateEncoder(list(msg.names)).encode(
                msg.t_ns,
                msg.position.tolist(),
                msg.velocity.tolist(),
                msg.effort.tolist(),
                msg.frame_id,
            )
            == data
        )
