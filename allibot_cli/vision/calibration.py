"""A floor calibration: the camera model that maps image pixels to floor metres, with the errors
measured when it was made. Stored in the trial database and exported/imported as YAML.

``pixel_to_floor`` undistorts each pixel and cuts its viewing ray with the plane at the marker's
height, which corrects the parallax of markers carried above the floor. That needs the focal
length and the camera's pose, which only views of a tilted board (or a given camera height) pin
down; ``parallax_corrected`` says whether this calibration has them.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from allibot_cli.errors import ConfigError

CALIBRATION_METHODS = ("board", "board-floor-only", "points")


class FloorCalibration(BaseModel):
    """Camera intrinsics, distortion and floor pose (floor -> camera), plus quality figures.

    Errors are measured on held-out corners/points: ``rms_px`` is their reprojection error,
    ``floor_error_mean_mm``/``floor_error_max_mm`` their distance on the floor.
    """

    model_config = ConfigDict(extra="forbid")

    id: int | None = None
    created_at: str = Field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))
    method: Literal["board", "board-floor-only", "points"]
    image_width_px: int = Field(gt=0)
    image_height_px: int = Field(gt=0)
    camera_matrix: list[list[float]]
    dist_coeffs: list[float]
    rvec: list[float]
    tvec: list[float]
    marker_height_m: float = Field(ge=0.0)
    parallax_corrected: bool
    rms_px: float = Field(ge=0.0)
    fit_rms_px: float = Field(ge=0.0)
    floor_error_mean_mm: float = Field(ge=0.0)
    floor_error_max_mm: float = Field(ge=0.0)
    views: int = Field(ge=0)
    points: int = Field(ge=0)
    grid: str | None = None
    square_mm: float | None = None
    notes: list[str] = []

    @field_validator("camera_matrix")
    @classmethod
    def _three_by_three(cls, v: list[list[float]]) -> list[list[float]]:
        if len(v) != 3 or any(len(row) != 3 for row in v):
            raise ValueError("must be a 3x3 matrix (three rows of three numbers)")
        return v

    @field_validator("rvec", "tvec")
    @classmethod
    def _three(cls, v: list[float]) -> list[float]:
        if len(v) != 3:
            raise ValueError(f"must have 3 numbers, got {len(v)}")
        return v

    @field_validator("dist_coeffs")
    @classmethod
    def _five(cls, v: list[float]) -> list[float]:
        if len(v) not in (4, 5, 8):
            raise ValueError(f"must have 4, 5 or 8 numbers (OpenCV's model), got {len(v)}")
        return v

    @property
    def camera(self):
        """The :class:`~allibot_cli.vision.pinhole.PinholeCamera` of this calibration."""
        from allibot_cli.vision.pinhole import PinholeCamera

        return PinholeCamera(
            np.array(self.camera_matrix),
            np.array(self.dist_coeffs),
            np.array(self.rvec),
            np.array(self.tvec),
            (self.image_width_px, self.image_height_px),
        )

    @property
    def camera_height_m(self) -> float:
        return float(self.camera.centre_m[2])

    def pixel_to_floor(self, points_px: np.ndarray, height_m: float | None = None) -> np.ndarray:
        """Pixels (N, 2) -> floor positions (N, 2) m of points ``height_m`` above the floor
        (default: the marker height the calibration was made for)."""
        h = self.marker_height_m if height_m is None else height_m
        return self.camera.pixel_to_floor(points_px, h)

    def floor_to_pixel(self, points_xyz: np.ndarray) -> np.ndarray:
        """Floor-frame points (N, 3) m -> pixels (N, 2), e.g. to draw the floor grid."""
        return self.camera.project(points_xyz)

    def summary(self) -> str:
        """One line with the figures a user judges a calibration by."""
        ident = f"#{self.id} " if self.id is not None else ""
        return (
            f"calibration {ident}({self.method}, {self.views} views, {self.points} points): "
            f"reprojection {self.rms_px:.3f} px RMS, floor error {self.floor_error_mean_mm:.2f} mm "
            f"mean / {self.floor_error_max_mm:.2f} mm max (held out); camera "
            f"{self.camera_height_m:.3f} m above the floor; "
            f"markers at {self.marker_height_m * 1000:g} mm"
            + ("" if self.parallax_corrected else " (parallax not corrected)")
        )

    @classmethod
    def of_known_camera(
        cls, camera, marker_height_m: float, calibration_id: int | None = None
    ) -> FloorCalibration:
        """The exact calibration of a camera whose model is known (a PinholeCamera), e.g. the
        virtual camera's: tracking can then be judged apart from calibration fitting."""
        return cls(
            id=calibration_id,
            method="points",
            image_width_px=camera.image_size[0],
            image_height_px=camera.image_size[1],
            camera_matrix=camera.camera_matrix.tolist(),
            dist_coeffs=camera.dist_coeffs.tolist(),
            rvec=camera.rvec.tolist(),
            tvec=camera.tvec.tolist(),
            marker_height_m=marker_height_m,
            parallax_corrected=True,
            rms_px=0.0,
            fit_rms_px=0.0,
            floor_error_mean_mm=0.0,
            floor_error_max_mm=0.0,
            views=0,
            points=0,
        )

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json", exclude={"id"}), sort_keys=False)


def parse_calibration(text: str, source: str) -> FloorCalibration:
    """A calibration from YAML text; a bad or incomplete file is a :class:`ConfigError`."""
    from allibot_cli.config.loading import format_validation_error

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(
            f"{source}: not a YAML calibration file ({exc.__class__.__name__})"
        ) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: a calibration file must be a YAML mapping of fields")
    try:
        return FloorCalibration.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(source, exc)) from None


def load_calibration_file(path: Path) -> FloorCalibration:
    if not path.is_file():
        raise ConfigError(f"calibration file {path} does not exist")
    return parse_calibration(path.read_text(encoding="utf-8"), str(path))
