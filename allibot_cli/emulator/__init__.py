"""The virtual Alli-bot: the robot's firmware logic behind a pseudo-terminal, driving the
simulated robot in real time, seen by a virtual overhead camera.

- :mod:`~allibot_cli.emulator.firmware`: the protocol handler a C firmware implements
  (decoding, sequence rules, watchdog, STATUS, battery), driven by a clock;
- :mod:`~allibot_cli.emulator.serial_emulator`: the firmware on a pty in real time, with
  baud pacing and seeded fault injection (:mod:`~allibot_cli.emulator.faults`);
- :mod:`~allibot_cli.emulator.virtual_robot`: the firmware's servo targets drive the ``sim``
  backend's PyBullet robot, paced to the wall clock; ground truth of every walk;
- :mod:`~allibot_cli.emulator.camera_view`: what the overhead camera sees (the robot's
  markers, the goal, or a chessboard tour), with camera dropouts;
- :mod:`~allibot_cli.emulator.control_server`: the camera as HTTP MJPEG plus a small control
  API (reset, board, camera and link switches, status, ground truth) — ``allibot emulate``.
"""
