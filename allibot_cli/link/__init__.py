"""The serial link between the host and the robot (``docs/protocol.md``).

- :mod:`~allibot_cli.link.messages`: the messages and their payload layouts (pure);
- :mod:`~allibot_cli.link.protocol`: framing, CRC, the streaming decoder (pure);
- :mod:`~allibot_cli.link.sequence`: 16-bit sequence numbers with wrap-around (pure);
- :mod:`~allibot_cli.link.serial_link`: the host end over pyserial (imports ``serial`` when
  a link is opened, so importing this package stays light).
"""

from allibot_cli.link.protocol import (
    JOINT_TARGETS_FRAME_LEN,
    PROTOCOL_VERSION,
    FrameDecoder,
    Hello,
    JointTargets,
    Message,
    MessageType,
    RobotInfo,
    Status,
    Stop,
    decode_frame,
    encode,
)
from allibot_cli.link.sequence import seq_newer, seq_next

__all__ = [
    "JOINT_TARGETS_FRAME_LEN",
    "PROTOCOL_VERSION",
    "FrameDecoder",
    "Hello",
    "JointTargets",
    "Message",
    "MessageType",
    "RobotInfo",
    "Status",
    "Stop",
    "decode_frame",
    "encode",
    "seq_newer",
    "seq_next",
]
