"""Find the colour markers in a frame: HSV thresholds, morphological clean-up, the largest blob,
a sub-pixel centroid and a quality figure.

Speed matters (the hardware plant detects every control tick), so the full frame is only ever
searched at reduced resolution to find a coarse position; the centroid is always measured at
full resolution in a small window. Once a marker has been seen, the next frame is first searched
in a window around its last position.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from allibot_cli.vision.rig import MarkerSpec, RigConfig


@dataclass(frozen=True)
class MarkerDetection:
    """One marker in one frame. ``xy_px`` is ``None`` when nothing was found; ``seen`` is false
    when the blob is too small or not round enough. ``quality`` in [0, 1] combines both."""

    name: str
    xy_px: np.ndarray | None
    area_px: float = 0.0
    roundness: float = 0.0
    quality: float = 0.0
    seen: bool = False
    windowed: bool = False


# The coarse full-frame search runs on a frame about this wide: a marker stays a few pixels
# across in it at the usual resolutions, and the cost no longer grows with the camera's.
COARSE_WIDTH_PX = 320


class MarkerDetector:
    """Detects the rig's markers (``front``, ``rear`` and ``goal`` when configured).

    Keeps the last position of each marker for the search window; call :meth:`reset` when the
    scene jumps (a new run). Not thread safe: one detector per camera.
    """

    def __init__(self, rig: RigConfig):
        self.settings = rig.detection
        self.specs: dict[str, MarkerSpec] = {"front": rig.markers.front, "rear": rig.markers.rear}
        if rig.markers.goal is not None:
            self.specs["goal"] = rig.markers.goal
        self._ranges = {
            name: [
                (
                    np.array([r.h[0], r.s[0], r.v[0]], np.uint8),
                    np.array([r.h[1], r.s[1], r.v[1]], np.uint8),
                )
                for r in spec.hsv
            ]
            for name, spec in self.specs.items()
        }
        k = self.settings.opening_px
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)) if k > 1 else None
        self._last: dict[str, np.ndarray] = {}

    def reset(self) -> None:
        self._last.clear()

    def _mask(self, name: str, hsv: np.ndarray) -> np.ndarray:
        ranges = self._ranges[name]
        mask = cv2.inRange(hsv, *ranges[0])
        for lo, hi in ranges[1:]:
            mask |= cv2.inRange(hsv, lo, hi)
        return mask

    def _coarse(
        self, name: str, hsv_small: np.ndarray, scale: int
    ) -> tuple[int, int, int, int] | None:
        """Bounding box (full-resolution px) of the largest blob in the downscaled frame."""
        mask = self._mask(name, hsv_small)
        bx, by, bw, bh = cv2.boundingRect(mask)
        if bw == 0:
            return None
        # Labelling only the box around the set pixels keeps this cheap when the frame holds
        # nothing but the marker, the usual case.
        _n, _, stats, _ = cv2.connectedComponentsWithStats(
            mask[by : by + bh, bx : bx + bw], connectivity=8
        )
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        x, y, w, h = stats[best, :4]
        x, y = x + bx, y + by
        return (x * scale, y * scale, (x + w) * scale, (y + h) * scale)

    def _measure(
        self, name: str, frame: np.ndarray, box: tuple[int, int, int, int], windowed: bool
    ):
        fh, fw = frame.shape[:2]
        x0, y0 = max(box[0], 0), max(box[1], 0)
        x1, y1 = min(box[2], fw), min(box[3], fh)
        if x1 - x0 < 2 or y1 - y0 < 2:
            return None
        roi = cv2.cvtColor(frame[y0:y1, x0:x1], cv2.COLOR_BGR2HSV)
        mask = self._mask(name, roi)
        if self._kernel is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._kernel)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n < 2:
            return None
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        bx, by, bw, bh = stats[best, :4]
        clipped = (
            (bx == 0 and x0 > 0)
            or (by == 0 and y0 > 0)
            or (bx + bw == x1 - x0 and x1 < fw)
            or (by + bh == y1 - y0 and y1 < fh)
        )
        if clipped:  # the marker ran past the window: its centroid would be biased
            return None
        m = cv2.moments((labels == best).astype(np.uint8), binaryImage=True)
        area = m["m00"]
        cx, cy = m["m10"] / area, m["m01"] / area
        mu20, mu02, mu11 = m["mu20"] / area, m["mu02"] / area, m["mu11"] / area
        spread = np.sqrt(((mu20 - mu02) / 2) ** 2 + mu11**2)
        major, minor = (mu20 + mu02) / 2 + spread, (mu20 + mu02) / 2 - spread
        roundness = float(np.sqrt(max(minor, 0.0) / major)) if major > 0 else 0.0
        s = self.settings
        seen = area >= s.min_area_px and roundness >= s.min_roundness
        quality = roundness * min(1.0, area / (2 * s.min_area_px))
        return MarkerDetection(
            name, np.array([x0 + cx, y0 + cy]), float(area), roundness, quality, seen, windowed
        )

    def detect(self, frame: np.ndarray) -> dict[str, MarkerDetection]:
        """Every configured marker in a BGR frame, by name."""
        out: dict[str, MarkerDetection] = {}
        hsv_small = None
        scale = self.settings.downscale or max(1, round(frame.shape[1] / COARSE_WIDTH_PX))
        win = self.settings.search_window_px
        for name in self.specs:
            found = None
            last = self._last.get(name)
            if last is not None:
                x, y = int(last[0]), int(last[1])
                found = self._measure(
                    name, frame, (x - win, y - win, x + win + 1, y + win + 1), True
                )
                if found is not None and not found.seen:
                    found = None
            if found is None:
                if hsv_small is None:
                    fh, fw = frame.shape[:2]
                    small = (
                        cv2.resize(
                            frame, (fw // scale, fh // scale), interpolation=cv2.INTER_NEAREST
                        )
                        if scale > 1
                        else frame
                    )
                    hsv_small = cv2.cvtColor(small, cv2.COLOR_BGR2HSV)
                box = self._coarse(name, hsv_small, scale)
                if box is not None:
                    pad = scale + 2 + self.settings.opening_px
                    found = self._measure(
                        name, frame, (box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad), False
                    )
            if found is None:
                found = MarkerDetection(name, None)
            if found.seen:
                self._last[name] = found.xy_px
            else:
                self._last.pop(name, None)
            out[name] = found
        return out
