"""The test vectors at the end of docs/protocol.md, checked against the code both ways."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from allibot_cli.link import protocol
from allibot_cli.link.protocol import (
    HOST_TO_ROBOT,
    ROBOT_TO_HOST,
    FrameDecoder,
    Hello,
    JointTargets,
    RobotInfo,
    Status,
    Stop,
    crc16_ccitt_false,
    decode_frame,
    encode,
)
from allibot_cli.link.sequence import seq_newer
from allibot_cli.robot import ALLI_BOT

DOC = Path(__file__).resolve().parents[2] / "docs" / "protocol.md"
CLASSES = {cls.TYPE.name: cls for cls in (Hello, Stop, JointTargets, RobotInfo, Status)}


def blocks(kind: str) -> list[str]:
    text = DOC.read_text()
    return re.findall(rf"^```{kind}\n(.*?)^```", text, flags=re.S | re.M)


def field(block: str, name: str) -> str:
    """The value after ``name:``, running on over following lines until the next field."""
    match = re.search(rf"^{name}:(.*?)(?=^\w+:|\Z)", block, flags=re.S | re.M)
    assert match, (name, block)
    return match.group(1).strip()


def hex_bytes(text: str) -> bytes:
    return bytes.fromhex(" ".join(text.split()))


def message(obj: dict):
    obj = dict(obj)
    cls = CLASSES[obj.pop("type")]
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in obj.items()})


VECTORS = blocks("vector")


def test_the_page_has_vectors_for_every_message_type():
    types = {json.loads(field(b, "message"))["type"] for b in VECTORS}
    assert types == set(CLASSES)
    assert blocks("stream") and blocks("seq") and blocks("crc")


@pytest.mark.parametrize("block", VECTORS, ids=lambda b: json.loads(field(b, "message"))["type"])
def test_vector_encodes_and_decodes(block):
    msg = message(json.loads(field(block, "message")))
    frame = hex_bytes(field(block, "frame"))
    assert encode(msg).hex(" ") == frame.hex(" ")
    assert decode_frame(frame) == msg
    assert len(frame) == protocol.frame_length(msg.TYPE)


def test_joint_targets_vector_is_in_the_robots_joint_order_and_limits():
    # The ROBOT_INFO vector must describe the robot the code drives.
    (info,) = [b for b in VECTORS if '"ROBOT_INFO"' in b]
    decoded = decode_frame(hex_bytes(field(info, "frame")))
    assert decoded.joint_names == ALLI_BOT.names
    assert decoded.limits_cdeg == tuple(round(v * 100) for v in ALLI_BOT.limit_deg)


@pytest.mark.parametrize("block", blocks("stream"))
def test_stream_vector(block):
    accept = {"to_robot": HOST_TO_ROBOT, "to_host": ROBOT_TO_HOST}[field(block, "direction")]
    data = hex_bytes(field(block, "input"))
    expected = [message(m) for m in json.loads(field(block, "decodes"))]
    assert FrameDecoder(accept=accept).feed(data) == expected
    # Byte by byte, the same.
    decoder = FrameDecoder(accept=accept)
    assert [m for b in data for m in decoder.feed(bytes([b]))] == expected


def test_crc_check_value():
    (block,) = blocks("crc")
    crc = hex_bytes(field(block, "crc"))
    assert crc16_ccitt_false(hex_bytes(field(block, "input"))).to_bytes(2, "big") == crc
    assert crc == b"\x29\xb1"


def test_crc_over_an_intact_frame_including_its_crc_is_zero():
    # The doc promises this shortcut to firmware authors.
    for block in VECTORS:
        assert crc16_ccitt_false(hex_bytes(field(block, "frame"))[1:]) == 0


def test_sequence_comparison_table():
    lines = [ln for ln in blocks("seq")[0].splitlines() if ln.strip()]
    assert len(lines) >= 8
    for line in lines:
        a, b, want = re.fullmatch(r"newer\((\d+), (\d+)\) = (true|false)", line.strip()).groups()
        assert seq_newer(int(a), int(b)) is (want == "true"), line


def test_message_table_lengths_match_the_code():
    text = DOC.read_text()
    for msg_type, payload_len in protocol.PAYLOAD_LEN.items():
        row = re.search(rf"^\| `0x{msg_type:02X}` \| {msg_type.name} \|.*$", text, flags=re.M)
        assert row, msg_type
        cells = [c.strip() for c in row.group(0).strip("|").split("|")]
        assert int(cells[3]) == payload_len and int(cells[4]) == payload_len + 8
