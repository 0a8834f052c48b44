"""Overhead-camera vision: camera sources, the virtual camera, floor calibration, markers.

Modules (each imports OpenCV itself; importing this package does not):

- :mod:`.pinhole` — the camera model (intrinsics, distortion, pose above the floor);
- :mod:`.virtual_camera` — synthesised frames with known ground truth;
- :mod:`.mjpeg` — serve frames as an HTTP MJPEG stream;
- :mod:`.source` — live sources through a newest-frame grabber thread, recorded files in order;
- :mod:`.chessboard`, :mod:`.calibration_fit`, :mod:`.calibration` — calibrate and store;
- :mod:`.rig` — the rig configuration (marker colours, thresholds);
- :mod:`.markers`, :mod:`.tracker` — detect the markers and turn them into a robot pose;
- :mod:`.overlay`, :mod:`.video_file` — draw what was tracked onto frames; write videos.
"""

import os

# OpenCV and FFmpeg print warnings for a camera that does not open; allibot reports those
# itself, in one line. Read when cv2 is first imported, so set here, before any submodule.
os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
