"""The virtual Alli-bot: the robot's firmware logic, run behind a pseudo-terminal.

- :mod:`~allibot_cli.emulator.firmware`: the protocol handler a C firmware implements
  (decoding, sequence rules, watchdog, STATUS, battery), driven by a clock;
- :mod:`~allibot_cli.emulator.serial_emulator`: the firmware on a pty in real time, with
  baud pacing and seeded fault injection (:mod:`~allibot_cli.emulator.faults`).
"""
