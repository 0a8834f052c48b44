"""Property tests: the streaming decoder never raises, never accepts a corrupted frame, and
recovers every valid frame from between garbage."""

from __future__ import annotations

import itertools

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from allibot_cli.link.protocol import (
    MAX_FRAME_LEN,
    FrameDecoder,
    Hello,
    JointTargets,
    RobotInfo,
    Status,
    Stop,
    encode,
)
from allibot_cli.robot import N_JOINTS

PROPERTY = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])

seqs = st.integers(0, 65535)
u16 = st.integers(0, 65535)
ascii_text = st.text(st.characters(min_codepoint=1, max_codepoint=127), max_size=8)

messages = st.one_of(
    st.builds(Hello, seqs),
    st.builds(Stop, seqs),
    st.builds(
        JointTargets,
        seqs,
        st.lists(st.integers(-32768, 32767), min_size=N_JOINTS, max_size=N_JOINTS).map(tuple),
    ),
    st.builds(
        Status,
        seqs,
        u16,
        st.integers(0, 255),
        u16,
        u16,
        u16,
        u16,
        u16,
        st.integers(0, 2**32 - 1),
    ),
    st.builds(
        RobotInfo,
        seqs,
        st.integers(0, 255),
        st.text(st.characters(min_codepoint=1, max_codepoint=127), max_size=16),
        st.lists(ascii_text, min_size=N_JOINTS, max_size=N_JOINTS).map(tuple),
        st.lists(u16, min_size=N_JOINTS, max_size=N_JOINTS).map(tuple),
        u16,
        u16,
    ),
)


def feed_in_chunks(decoder: FrameDecoder, data: bytes, cuts: list[int]) -> list:
    out = []
    points = sorted({c % (len(data) + 1) for c in cuts} | {0, len(data)})
    for a, b in itertools.pairwise(points):
        out += decoder.feed(data[a:b])
    return out


@PROPERTY
@given(st.binary(max_size=2000), st.lists(st.integers(0, 10_000), max_size=30))
def test_random_bytes_never_raise_and_nothing_is_invented(data, cuts):
    decoder = FrameDecoder()
    out = feed_in_chunks(decoder, data, cuts)
    for msg in out:  # anything decoded really was in the input, byte for byte
        assert encode(msg) in data
    assert decoder.pending() < MAX_FRAME_LEN


@PROPERTY
@given(
    st.lists(st.tuples(st.binary(max_size=60), messages), min_size=1, max_size=8),
    st.binary(max_size=60),
    st.lists(st.integers(0, 10_000), max_size=20),
)
def test_junk_between_valid_frames_gives_exactly_the_valid_frames(pieces, tail, cuts):
    stream = b"".join(junk + encode(msg) for junk, msg in pieces) + tail
    out = feed_in_chunks(FrameDecoder(), stream, cuts)
    assert out == [msg for _, msg in pieces]


@PROPERTY
@given(messages, st.data())
def test_any_one_to_three_flipped_bits_are_rejected_and_the_next_frame_survives(msg, data):
    frame = bytearray(encode(msg))
    n_bits = data.draw(st.integers(1, 3))
    bits = data.draw(
        st.lists(st.integers(0, 8 * len(frame) - 1), min_size=n_bits, max_size=n_bits, unique=True)
    )
    for bit in bits:
        frame[bit // 8] ^= 0x80 >> (bit % 8)
    sentinel = Hello(12345)
    decoder = FrameDecoder()
    assert decoder.feed(bytes(frame) + encode(sentinel)) == [sentinel]


@PROPERTY
@given(messages, st.integers(0, 10_000), st.integers(1, 255))
def test_a_replaced_byte_is_always_rejected(msg, position, xor):
    frame = bytearray(encode(msg))
    frame[position % len(frame)] ^= xor
    assert FrameDecoder().feed(bytes(frame)) == []


@PROPERTY
@given(messages, st.integers(1, 40))
def test_a_truncated_frame_does_not_hold_up_the_next(msg, cut):
    frame = encode(msg)
    truncated = frame[: max(6, len(frame) - cut)]
    follow = Stop(7)
    stream = truncated + encode(follow)
    # When the bytes that follow happen to complete the frame exactly (its CRC ends in A5,
    # say), the stream really does hold that frame: no receiver could tell.
    assume(frame not in stream)
    assert FrameDecoder().feed(stream) == [follow]


def test_decoder_counts_what_it_rejected():
    decoder = FrameDecoder()
    good = encode(Stop(1))
    bad = bytearray(good)
    bad[-1] ^= 1
    assert decoder.feed(b"\x00\x01" + bytes(bad) + good) == [Stop(1)]
    assert decoder.stats.crc_errors == 1 and decoder.stats.frames == 1
    assert decoder.stats.bytes_discarded >= 2


def test_direction_filter_drops_frames_meant_for_the_other_end():
    robot_side = FrameDecoder(accept={Hello.TYPE, Stop.TYPE, JointTargets.TYPE})
    assert robot_side.feed(encode(Status(1, 2, 3, 4)) + encode(Hello(9))) == [Hello(9)]
