"""The rig configuration (``configs/rigs/*.yaml``): camera source, marker colours, detection
thresholds, arena bounds and calibration acceptance thresholds.

HSV is OpenCV's: hue 0-179, saturation and value 0-255. A marker may list several ranges; red
needs two, either side of hue 0.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from allibot_cli.errors import ConfigError

BUILTIN_PACKAGE = "allibot_cli.rigs"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class HsvRange(_Strict):
    h: tuple[int, int]
    s: tuple[int, int] = (0, 255)
    v: tuple[int, int] = (0, 255)

    @model_validator(mode="after")
    def _ordered(self) -> HsvRange:
        for name, (lo, hi), top in (("h", self.h, 179), ("s", self.s, 255), ("v", self.v, 255)):
            if not 0 <= lo <= hi <= top:
                raise ValueError(
                    f"{name} range [{lo}, {hi}] must satisfy 0 <= low <= high <= {top}"
                )
        return self


class MarkerSpec(_Strict):
    hsv: list[HsvRange] = Field(min_length=1)
    height_m: float | None = Field(None, ge=0.0, le=0.5)


class Markers(_Strict):
    front: MarkerSpec
    rear: MarkerSpec
    goal: MarkerSpec | None = None


class CameraSettings(_Strict):
    source: str = "0"
    max_frame_age_s: float = Field(0.1, gt=0.0)
    open_timeout_s: float = Field(5.0, gt=0.0)
    read_timeout_s: float = Field(2.0, gt=0.0)


class Detection(_Strict):
    min_area_px: float = Field(25.0, gt=0.0)
    min_roundness: float = Field(0.6, ge=0.0, le=1.0)
    search_window_px: int = Field(40, ge=8)
    # None: shrink to about COARSE_WIDTH_PX wide, whatever the camera resolution.
    downscale: int | None = Field(None, ge=1, le=8)
    opening_px: int = Field(3, ge=0, le=15)


class Arena(_Strict):
    x_m: tuple[float, float] = (-0.5, 1.5)
    y_m: tuple[float, float] = (-0.75, 0.75)


class CalibrationThresholds(_Strict):
    max_rms_px: float = Field(1.0, gt=0.0)
    max_floor_error_mm: float = Field(3.0, gt=0.0)


class RigConfig(_Strict):
    name: str
    description: str = ""
    camera: CameraSettings = CameraSettings()
    markers: Markers
    detection: Detection = Detection()
    arena: Arena = Arena()
    calibration: CalibrationThresholds = CalibrationThresholds()


def builtin_rig_names() -> list[str]:
    return sorted(
        p.name.removesuffix(".yaml")
        for p in resources.files(BUILTIN_PACKAGE).iterdir()
        if p.name.endswith(".yaml")
    )


def load_rig(name_or_path: str = "default") -> RigConfig:
    """A built-in rig by name, or a rig file by path; a bad file is a :class:`ConfigError`."""
    from allibot_cli.config.loading import format_validation_error

    path = Path(name_or_path)
    if path.suffix in {".yaml", ".yml"} or "/" in name_or_path:
        if not path.is_file():
            raise ConfigError(f"rig file {name_or_path} does not exist")
        text, source = path.read_text(encoding="utf-8"), str(path)
    else:
        names = builtin_rig_names()
        if name_or_path not in names:
            raise ConfigError(
                f"unknown rig {name_or_path!r}; built-in rigs: {', '.join(names)} "
                "(or give a path to a .yaml file)"
            )
        resource = resources.files(BUILTIN_PACKAGE) / f"{name_or_path}.yaml"
        text, source = resource.read_text(encoding="utf-8"), f"{name_or_path}.yaml"
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        raise ConfigError(f"{source}: YAML syntax error") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: a rig file must be a YAML mapping of fields")
    try:
        return RigConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(source, exc)) from None
