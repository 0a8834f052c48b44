"""The emulator's HTTP server on 127.0.0.1: the camera stream plus a small control API.

Camera (as an IP camera serves it): ``GET /stream.mjpg``, ``GET /frame.jpg``.

Control, for ``--operator command:`` and for tests (every answer is JSON)::

    POST /reset            the operator puts the robot back at the start (teleport)
    POST /board/on|off     show the chessboard tour instead of the robot (for calibrate)
    POST /camera/off|on    unplug / plug back the camera (a dropout until plugged back)
    POST /link/cut|restore the radio goes out of range / comes back
    GET  /status           mode, walks, the robot's log, fault counters, physics timing
    GET  /truth?since=T    true marker positions of every robot frame rendered since T

Without curl: ``allibot emulate-reset --port PORT``, or
``python -c "import urllib.request as u; u.urlopen(u.Request('http://127.0.0.1:PORT/reset',
method='POST'))"``.
"""

from __future__ import annotations

import json
from typing import Any
from urllib.parse import parse_qs, urlparse

from allibot_cli.emulator.camera_view import CameraView
from allibot_cli.emulator.virtual_robot import VirtualAlliBot
from allibot_cli.vision.mjpeg import MjpegServer

EVENTS_IN_STATUS = 2000


def status_of(robot: VirtualAlliBot, view: CameraView) -> dict[str, Any]:
    inbound, outbound = robot.serial.fault_counts()
    fw = robot.serial.firmware
    stats = robot.stats
    return {
        "pty": robot.path,
        "mode": fw.mode,
        "servo_targets_cdeg": list(fw.servo_targets_cdeg),
        "frames_accepted": fw.frames_accepted,
        "frames_ignored": fw.frames_ignored,
        "frames_rejected": fw.frames_rejected,
        "watchdog_trips": fw.watchdog_trips,
        "walks": [w.to_dict() for w in robot.walks()],
        "events": [
            {
                "time_s": robot.serial.boot_s + e.time_s,
                "kind": e.kind,
                "seq": e.seq,
                "detail": e.detail,
            }
            for e in robot.events()[-EVENTS_IN_STATUS:]
        ],
        "faults": str(robot.faults),
        "fault_counts": {"host_to_robot": vars(inbound), "robot_to_host": vars(outbound)},
        "camera_dropouts": view.dropouts,
        "board": view.board,
        "marker_height_m": robot.marker_height_m,
        "goal_xy_m": list(robot.goal_xy),
        "physics": {
            "real_time_factor": round(stats.real_time_factor, 4),
            "dropped_s": stats.dropped_s,
            "worst_chunk_ms": round(stats.worst_chunk_ms, 3),
            "resets": stats.resets,
        },
    }


class EmulatorServer(MjpegServer):
    """:class:`MjpegServer` serving ``view``, with the control API above."""

    def __init__(self, robot: VirtualAlliBot, view: CameraView, *, port: int = 0, fps: float = 30):
        self.robot = robot
        self.view = view
        super().__init__(view, host="127.0.0.1", port=port, fps=fps)

    def stop(self) -> None:
        self.view.close()  # release stream threads held by a dropout
        super().stop()

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def _control(self, path: str) -> dict[str, Any] | None:
        robot, view = self.robot, self.view
        actions = {
            "/reset": robot.reset,
            "/board/on": lambda: view.set_board(True),
            "/board/off": lambda: view.set_board(False),
            "/camera/on": lambda: view.set_camera(True),
            "/camera/off": lambda: view.set_camera(False),
            "/link/cut": robot.serial.cut_link,
            "/link/restore": robot.serial.restore_link,
        }
        action = actions.get(path)
        if action is None:
            return None
        action()
        return {"ok": True, "action": path.strip("/"), "resets": robot.stats.resets}

    def _handler_class(self):
        base = super()._handler_class()
        server = self

        class Handler(base):
            def _json(self, code: int, body: Any) -> None:
                data = json.dumps(body).encode()
                self.send_response(code)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length") or 0)
                if length:
                    self.rfile.read(length)
                answer = server._control(urlparse(self.path).path)
                if answer is None:
                    self._json(404, {"error": f"no such control {self.path}"})
                else:
                    self._json(200, answer)

            def do_GET(self) -> None:
                url = urlparse(self.path)
                if url.path == "/status":
                    self._json(200, status_of(server.robot, server.view))
                elif url.path == "/truth":
                    since = float(parse_qs(url.query).get("since", ["0"])[0])
                    self._json(200, {"frames": server.view.truth(since)})
                else:
                    if url.path.startswith("/stream.mjpg"):
                        server.view.client_connected()
                    super().do_GET()

        return Handler
