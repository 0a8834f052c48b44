"""A virtual overhead camera: renders what a known, distorted pinhole camera above the floor would
see — the floor, a chessboard (flat on the floor or held tilted), colour markers at given floor
positions and heights — with sensor noise, blur and uneven lighting.

Its ground truth is :attr:`VirtualCamera.camera` (a :class:`PinholeCamera`): a floor point X
appears at ``camera.project(X)``. Objects are rendered by casting rays through supersampled
pixel positions (undistorted exactly, see :data:`~allibot_cli.vision.pinhole.UNDISTORT_CRITERIA`)
and cutting them with the object's plane, so edges are anti-aliased and sub-pixel positions are
right; only each object's bounding box is ray-cast, which keeps a frame cheap enough to serve at
30 fps from the robot emulator.

Usage::

    cam = VirtualCamera.overhead(640, 480, noise_sigma=2.0, lighting=0.3, seed=1)
    frame = cam.render([RenderedMarker((0.2, 0.1), 0.05, (0, 0, 220)), ...])
    board = Chessboard.on_floor(9, 6, 0.04, origin_xy=(0.0, 0.0))
    frame = cam.render(board=board)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from allibot_cli.vision.pinhole import PinholeCamera

RED_BGR = (18, 18, 200)  # hue 0: with any noise, pixels fall either side of 0/180
GREEN_BGR = (40, 170, 30)
BLUE_BGR = (190, 70, 10)


@dataclass(frozen=True)
class RenderedMarker:
    """A flat colour disc parallel to the floor: centre ``xy_m`` at ``height_m`` above it."""

    xy_m: tuple[float, float]
    height_m: float = 0.0
    bgr: tuple[int, int, int] = RED_BGR
    radius_m: float = 0.025


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], float)


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], float)


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], float)


@dataclass(frozen=True)
class Chessboard:
    """A printed chessboard with ``cols`` x ``rows`` inner corners of pitch ``square_m``.

    Its own frame has the first inner corner at the origin, x along a row of corners, y to the
    next row, z out of the printed face. ``rotation`` (board -> floor) and ``origin_m`` (floor
    position of the first inner corner) place it in the world.
    """

    cols: int
    rows: int
    square_m: float
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def on_floor(
        cls, cols: int, rows: int, square_m: float, origin_xy: Sequence[float], yaw_deg: float = 0
    ) -> Chessboard:
        """Lying flat on the floor, first inner corner at ``origin_xy``, rows at ``yaw_deg``."""
        return cls(cols, rows, square_m, _rot_z(math.radians(yaw_deg)), (*origin_xy, 0.0))

    @classmethod
    def held(
        cls,
        cols: int,
        rows: int,
        square_m: float,
        centre_m: Sequence[float],
        tilt_deg: float,
        tilt_axis_deg: float = 0.0,
        yaw_deg: float = 0.0,
    ) -> Chessboard:
        """Held with its centre at ``centre_m`` (x, y, z), tilted ``tilt_deg`` from flat about a
        horizontal axis at ``tilt_axis_deg`` from x — the views that pin the focal length."""
        axis = math.radians(tilt_axis_deg)
        tilt = _rot_z(axis) @ _rot_x(math.radians(tilt_deg)) @ _rot_z(-axis)
        rot = tilt @ _rot_z(math.radians(yaw_deg))
        half = np.array([(cols - 1) * square_m / 2, (rows - 1) * square_m / 2, 0.0])
        origin = np.asarray(centre_m, float) - rot @ half
        return cls(cols, rows, square_m, rot, tuple(origin))

    def corners_board(self) -> np.ndarray:
        """Inner corners (N, 3) in the board frame, row by row (OpenCV's object points)."""
        j, i = np.mgrid[0 : self.rows, 0 : self.cols]
        return np.column_stack([i.ravel(), j.ravel(), np.zeros(i.size)]) * self.square_m

    def corners_floor(self) -> np.ndarray:
        """Inner corners (N, 3) in the floor frame."""
        return self.corners_board() @ self.rotation.T + np.asarray(self.origin_m)

    def outline_floor(self) -> np.ndarray:
        """The printed sheet's four corners (4, 3) in the floor frame (one square of margin)."""
        s = self.square_m
        lo, hx, hy = -1.5 * s, (self.cols + 0.5) * s, (self.rows + 0.5) * s
        pts = np.array([[lo, lo, 0], [hx, lo, 0], [hx, hy, 0], [lo, hy, 0]], float)
        return pts @ self.rotation.T + np.asarray(self.origin_m)


def overhead_camera(
    width: int = 640,
    height: int = 480,
    *,
    height_m: float = 2.0,
    centre_xy: Sequence[float] = (0.5, 0.0),
    hfov_deg: float = 62.0,
    dist_coeffs: Sequence[float] = (-0.18, 0.05, 0.0005, -0.0003, 0.0),
    pitch_deg: float = 2.0,
    roll_deg: float = -1.5,
    principal_offset_px: Sequence[float] = (3.0, -2.0),
) -> PinholeCamera:
    """A camera ``height_m`` above ``centre_xy`` looking down (slightly off nadir by default),
    image right = floor +x, image up = floor +y."""
    f = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
    k = np.array(
        [
            [f, 0, (width - 1) / 2 + principal_offset_px[0]],
            [0, f, (height - 1) / 2 + principal_offset_px[1]],
            [0, 0, 1],
        ]
    )
    looking_down = np.array([[1, 0, 0], [0, -1, 0], [0, 0, -1]], float)
    rot = _rot_x(math.radians(pitch_deg)) @ _rot_y(math.radians(roll_deg)) @ looking_down
    centre = np.array([centre_xy[0], centre_xy[1], height_m])
    rvec = cv2.Rodrigues(rot)[0].ravel()
    return PinholeCamera(k, np.asarray(dist_coeffs, float), rvec, -rot @ centre, (width, height))


class VirtualCamera:
    """Renders BGR frames of the scene seen by ``camera``.

    ``noise_sigma`` is the per-pixel Gaussian noise (grey levels), ``blur_sigma_px`` a defocus
    blur, ``lighting`` the depth of uneven lighting (0 = even; 0.3 = 30 % darker at the worst
    spot), ``supersample`` the rays per pixel edge. Noise is drawn from ``seed``; the same seed
    and the same calls give the same frames.
    """

    def __init__(
        self,
        camera: PinholeCamera,
        *,
        floor_bgr: tuple[int, int, int] = (135, 140, 140),
        noise_sigma: float = 0.0,
        blur_sigma_px: float = 0.0,
        lighting: float = 0.0,
        supersample: int = 3,
        seed: int = 0,
    ):
        self.camera = camera
        self.noise_sigma = float(noise_sigma)
        self.blur_sigma_px = float(blur_sigma_px)
        self.supersample = int(supersample)
        self._rng = np.random.default_rng(seed)
        self._noise_bank: np.ndarray | None = None
        self._nmap: np.ndarray | None = None
        w, h = camera.image_size
        self._floor = np.empty((h, w, 3), np.float32)
        self._floor[:] = np.asarray(floor_bgr, np.float32)
        self._gain = self._lighting_gain(w, h, float(lighting))
        self._lit_floor = self._floor * self._gain + 0.5  # +0.5: round when cast to uint8

    @classmethod
    def overhead(cls, width: int = 640, height: int = 480, **kwargs) -> VirtualCamera:
        """:func:`overhead_camera` geometry (its keyword arguments) plus rendering options."""
        geometry_keys = {
            "height_m",
            "centre_xy",
            "hfov_deg",
            "dist_coeffs",
            "pitch_deg",
            "roll_deg",
            "principal_offset_px",
        }
        geometry = {k: kwargs.pop(k) for k in list(kwargs) if k in geometry_keys}
        return cls(overhead_camera(width, height, **geometry), **kwargs)

    @staticmethod
    def _lighting_gain(w: int, h: int, depth: float) -> np.ndarray:
        # A lamp off to one side: a linear fall-off plus vignetting, normalised to [1-depth, 1].
        y, x = np.mgrid[0:h, 0:w].astype(np.float32)
        xn, yn = x / (w - 1) - 0.5, y / (h - 1) - 0.5
        shade = 0.6 * (xn * 0.8 + yn * 0.6 + 0.5) + 0.4 * (xn**2 + yn**2) * 2
        shade = (shade - shade.min()) / max(float(np.ptp(shade)), 1e-9)
        return (1.0 - depth * shade).astype(np.float32)[:, :, None]

    def _bbox(self, points_xyz: np.ndarray, pad: int = 2) -> tuple[int, int, int, int] | None:
        px = self.camera.project(points_xyz)
        w, h = self.camera.image_size
        x0 = max(math.floor(px[:, 0].min()) - pad, 0)
        y0 = max(math.floor(px[:, 1].min()) - pad, 0)
        x1 = min(math.ceil(px[:, 0].max()) + pad + 1, w)
        y1 = min(math.ceil(px[:, 1].max()) + pad + 1, h)
        return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None

    def _normalized_map(self) -> np.ndarray:
        """Undistorted normalized coordinates (H+2, W+2, 2) of every pixel centre, with a
        one-pixel border; computed once."""
        if self._nmap is None:
            w, h = self.camera.image_size
            vv, uu = np.mgrid[-1 : h + 1, -1 : w + 1].astype(float)
            n = self.camera.normalized(np.column_stack([uu.ravel(), vv.ravel()]))
            self._nmap = n.reshape(h + 2, w + 2, 2).astype(np.float32)
        return self._nmap

    def _rays(self, box: tuple[int, int, int, int]) -> np.ndarray:
        """Floor-frame ray directions (H*ss, W*ss, 3) for supersampled points of ``box``.

        The undistortion is smooth on the scale of a pixel, so the supersampled points are
        interpolated from the per-pixel map (to ~1e-4 px) instead of undistorted one by one.
        """
        x0, y0, x1, y1 = box
        ss = self.supersample
        # cv2.resize puts destination pixel i at source (i + 0.5) / ss - 0.5: exactly the
        # supersample positions. The map's border keeps the interpolation inside real data.
        src = self._normalized_map()[y0 : y1 + 2, x0 : x1 + 2]
        big = cv2.resize(
            src, ((x1 - x0 + 2) * ss, (y1 - y0 + 2) * ss), interpolation=cv2.INTER_LINEAR
        )
        n = big[ss : ss * (y1 - y0 + 1), ss : ss * (x1 - x0 + 1)].astype(float)
        rot = self.camera.rotation
        return n[..., :1] * rot[0] + n[..., 1:] * rot[1] + rot[2]

    def _pool(self, values: np.ndarray) -> np.ndarray:
        ss = self.supersample
        h, w = values.shape[0] // ss, values.shape[1] // ss
        return values.reshape(h, ss, w, ss, *values.shape[2:]).mean(axis=(1, 3))

    def _paint_board(self, img: np.ndarray, board: Chessboard) -> tuple[int, int, int, int] | None:
        box = self._bbox(board.outline_floor())
        if box is None:
            return None
        d = self._rays(box)
        c = self.camera.centre_m
        n = board.rotation[:, 2]
        o = np.asarray(board.origin_m)
        s = ((o - c) @ n) / (d @ n)
        local = (c + s[..., None] * d - o) @ board.rotation  # floor -> board frame
        q = local[..., :2] / board.square_m
        on_sheet = (
            (s > 0)
            & (q[..., 0] >= -1.5)
            & (q[..., 0] <= board.cols + 0.5)
            & (q[..., 1] >= -1.5)
            & (q[..., 1] <= board.rows + 0.5)
        )
        in_squares = (
            (q[..., 0] >= -1)
            & (q[..., 0] <= board.cols)
            & (q[..., 1] >= -1)
            & (q[..., 1] <= board.rows)
        )
        # The square diagonally outside the first inner corner is black, as on OpenCV's pattern.
        black = in_squares & ((np.floor(q[..., 0]) + np.floor(q[..., 1])) % 2 == 0)
        value = np.where(black, 35.0, 225.0)
        cover = self._pool(on_sheet.astype(np.float32))
        shade = self._pool(np.where(on_sheet, value, 0.0).astype(np.float32))
        x0, y0, x1, y1 = box
        region = img[y0:y1, x0:x1]
        region *= (1.0 - cover)[..., None]
        region += shade[..., None]
        return box

    def _paint_marker(
        self, img: np.ndarray, marker: RenderedMarker
    ) -> tuple[int, int, int, int] | None:
        a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
        r = marker.radius_m
        rim = np.column_stack(
            [
                marker.xy_m[0] + r * np.cos(a),
                marker.xy_m[1] + r * np.sin(a),
                np.full(a.size, marker.height_m),
            ]
        )
        box = self._bbox(rim)
        if box is None:
            return None
        d = self._rays(box)
        c = self.camera.centre_m
        s = (marker.height_m - c[2]) / d[..., 2]
        p = c[:2] + s[..., None] * d[..., :2]
        inside = np.hypot(p[..., 0] - marker.xy_m[0], p[..., 1] - marker.xy_m[1]) <= r
        cover = self._pool(inside.astype(np.float32))[..., None]
        x0, y0, x1, y1 = box
        region = img[y0:y1, x0:x1]
        region *= 1.0 - cover
        region += cover * np.asarray(marker.bgr, np.float32)
        return box

    def _noise(self, shape: tuple[int, ...]) -> np.ndarray:
        """A frame of Gaussian noise: a window at a random offset into a bank of two frames'
        worth, drawn once — drawing a fresh frame of normals would cost more than the rest of
        the rendering, and neighbouring frames still get unrelated noise at each pixel."""
        size = int(np.prod(shape))
        if self._noise_bank is None:
            bank = self._rng.standard_normal(2 * size, dtype=np.float32)
            self._noise_bank = bank * np.float32(self.noise_sigma)
        offset = int(self._rng.integers(size))
        return self._noise_bank[offset : offset + size].reshape(shape)

    def _merged_regions(self, boxes: list[tuple[int, int, int, int]]) -> list[list[int]]:
        """Painted boxes grown by the blur's reach, overlapping ones merged (so no pixel is
        blurred twice)."""
        pad = int(np.ceil(3 * self.blur_sigma_px)) + 1 if self.blur_sigma_px > 0 else 0
        w, h = self.camera.image_size
        regions = [
            [max(x0 - pad, 0), max(y0 - pad, 0), min(x1 + pad, w), min(y1 + pad, h)]
            for x0, y0, x1, y1 in boxes
        ]
        merged = True
        while merged:
            merged = False
            for i in range(len(regions)):
                for j in range(i + 1, len(regions)):
                    a, b = regions[i], regions[j]
                    if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
                        regions[i] = [
                            min(a[0], b[0]),
                            min(a[1], b[1]),
                            max(a[2], b[2]),
                            max(a[3], b[3]),
                        ]
                        del regions[j]
                        merged = True
                        break
                if merged:
                    break
        return regions

    def render(
        self, markers: Sequence[RenderedMarker] = (), board: Chessboard | None = None
    ) -> np.ndarray:
        """One BGR uint8 frame of the floor with ``board`` (if any) and ``markers`` on it."""
        albedo = self._floor.copy()
        boxes = [self._paint_board(albedo, board)] if board is not None else []
        boxes += [self._paint_marker(albedo, m) for m in markers]
        out = self._lit_floor.copy()
        # The bare floor is uniform, so blur and lighting only need redoing where objects are.
        for x0, y0, x1, y1 in self._merged_regions([b for b in boxes if b is not None]):
            region = albedo[y0:y1, x0:x1]
            if self.blur_sigma_px > 0:
                region = cv2.GaussianBlur(
                    region, (0, 0), self.blur_sigma_px, borderType=cv2.BORDER_REPLICATE
                )
            out[y0:y1, x0:x1] = region * self._gain[y0:y1, x0:x1] + 0.5
        if self.noise_sigma > 0:
            out += self._noise(out.shape)
        np.clip(out, 0, 255, out=out)
        return out.astype(np.uint8)
