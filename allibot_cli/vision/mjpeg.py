"""Serve frames as an MJPEG stream over HTTP, the way IP cameras and ``mjpg-streamer`` do, so
that ``cv2.VideoCapture("http://127.0.0.1:PORT/stream.mjpg")`` reads them like a real camera.

Usage::

    server = MjpegServer(lambda: camera.render(markers_now()), fps=30).start()
    ... server.url ...        # http://127.0.0.1:PORT/stream.mjpg
    server.stop()

``frame_provider`` is called once per frame per client, from the client's thread: it must be
thread safe and return a BGR uint8 image. ``/frame.jpg`` serves a single frame.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import cv2
import numpy as np

BOUNDARY = "allibotframe"


class MjpegServer:
    """A small threaded HTTP server on ``host:port`` (port 0 picks a free one)."""

    def __init__(
        self,
        frame_provider: Callable[[], np.ndarray],
        host: str = "127.0.0.1",
        port: int = 0,
        fps: float = 30.0,
        jpeg_quality: int = 90,
    ):
        self.frame_provider = frame_provider
        self.fps = fps
        self.jpeg_quality = jpeg_quality
        self._stopping = threading.Event()
        self.frames_sent = 0
        self._httpd = ThreadingHTTPServer((host, port), self._handler_class())
        self._httpd.daemon_threads = True
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        return self._httpd.server_address[1]

    @property
    def url(self) -> str:
        return f"http://{self._httpd.server_address[0]}:{self.port}/stream.mjpg"

    def _encode(self) -> bytes:
        frame = self.frame_provider()
        ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if not ok:
            raise RuntimeError("JPEG encoding failed")
        return buf.tobytes()

    def _handler_class(self):
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args) -> None:  # keep the test output clean
                pass

            def do_GET(self) -> None:
                if self.path.startswith("/frame.jpg"):
                    data = server._encode()
                    self.send_response(200)
                    self.send_header("Content-Type", "image/jpeg")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                    return
                if not self.path.startswith("/stream.mjpg"):
                    self.send_error(404, "try /stream.mjpg or /frame.jpg")
                    return
                self.send_response(200)
                self.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={BOUNDARY}")
                self.send_header("Cache-Control", "no-cache")
                self.end_headers()
                period = 1.0 / server.fps
                due = time.monotonic()
                try:
                    while not server._stopping.is_set():
                        data = server._encode()
                        self.wfile.write(
                            f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\n"
                            f"Content-Length: {len(data)}\r\n\r\n".encode()
                            + data
                            + b"\r\n"
                        )
                        self.wfile.flush()
                        server.frames_sent += 1
                        due += period
                        wait = due - time.monotonic()
                        if wait > 0:
                            server._stopping.wait(wait)
                        else:
                            due = time.monotonic()  # behind: do not burst to catch up
                except (BrokenPipeError, ConnectionResetError):
                    return

        return Handler

    def start(self) -> MjpegServer:
        self._thread = threading.Thread(
            target=self._httpd.serve_forever, name="mjpeg server", daemon=True
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopping.set()
        self._httpd.shutdown()
        self._httpd.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5)

    def __enter__(self) -> MjpegServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
