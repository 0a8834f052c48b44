"""A pinhole camera with lens distortion, posed above the floor: the one geometric model that
both the virtual camera (to render) and a calibration (to measure) use.

Frames: the floor frame is x forward along the course, y left, z up (metres). The pose maps a
floor point X_f to the camera frame as ``X_c = R @ X_f + t`` (OpenCV's rvec/tvec convention);
the camera looks along its +z axis, image x to the right, image y down.

Lens distortion is OpenCV's radial-tangential model ``(k1, k2, p1, p2, k3)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

# undistortPoints runs 5 fixed iterations unless told otherwise; with a wide lens that leaves
# tenths of a pixel at the image corners, i.e. millimetres on the floor.
UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-10)


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics ``camera_matrix`` (3x3, px), ``dist_coeffs`` (5,), pose ``rvec``/``tvec``
    (floor -> camera, Rodrigues vector and metres) and ``image_size`` (width, height) px."""

    camera_matrix: np.ndarray
    dist_coeffs: np.ndarray
    rvec: np.ndarray
    tvec: np.ndarray
    image_size: tuple[int, int]

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "camera_matrix", np.asarray(self.camera_matrix, float).reshape(3, 3)
        )
        object.__setattr__(self, "dist_coeffs", np.asarray(self.dist_coeffs, float).ravel())
        object.__setattr__(self, "rvec", np.asarray(self.rvec, float).reshape(3))
        object.__setattr__(self, "tvec", np.asarray(self.tvec, float).reshape(3))

    @property
    def rotation(self) -> np.ndarray:
        """R of ``X_c = R X_f + t``."""
        return cv2.Rodrigues(self.rvec)[0]

    @property
    def centre_m(self) -> np.ndarray:
        """The lens centre in the floor frame (its z is the camera's height above the floor)."""
        return -self.rotation.T @ self.tvec

    def project(self, points_xyz: np.ndarray) -> np.ndarray:
        """Floor-frame points (N, 3) m -> distorted pixel positions (N, 2)."""
        pts = np.asarray(points_xyz, float).reshape(-1, 3)
        px, _ = cv2.projectPoints(pts, self.rvec, self.tvec, self.camera_matrix, self.dist_coeffs)
        return px.reshape(-1, 2)

    def normalized(self, points_px: np.ndarray) -> np.ndarray:
        """Distorted pixels (N, 2) -> undistorted normalized image coordinates (N, 2)."""
        pts = np.asarray(points_px, float).reshape(-1, 1, 2)
        out = cv2.undistortPoints(
            pts, self.camera_matrix, self.dist_coeffs, criteria=UNDISTORT_CRITERIA
        )
        return out.reshape(-1, 2)

    def rays_floor(self, points_px: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) -> viewing-ray directions (N, 3) in the floor frame (not unit length)."""
        n = self.normalized(points_px)
        rays_cam = np.column_stack([n, np.ones(len(n))])
        return rays_cam @ self.rotation  # row-wise R^T @ d

    def pixel_to_floor(
        self, points_px: np.ndarray, height_m: float | np.ndarray = 0.0
    ) -> np.ndarray:
        """Pixels (N, 2) -> floor positions (N, 2) m of points ``height_m`` above the floor.

        The ray through each undistorted pixel is cut with the plane z = height_m: this is the
        parallax correction a raised marker needs (a homography on the floor plane would place it
        too far from the camera's foot point).
        """
        d = self.rays_floor(points_px)
        c = self.centre_m
        h = np.broadcast_to(np.asarray(height_m, float), (len(d),))
        s = (h - c[2]) / d[:, 2]
        return c[:2] + s[:, None] * d[:, :2]
