"""Floor calibrations in the trial database: :class:`CalibrationRecord`, table
``allibot_calibrations``.

A row keeps the figures a user compares calibrations by in columns, and the whole calibration
(camera matrix, distortion, floor pose) as JSON, exactly as ``allibot calibrate --export``
writes it. The newest row is the default calibration; runs point at the one they used through
``allibot_runs.calibration_id``.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import JSON, Boolean, DateTime, Float, Integer, String, Text, select
from sqlalchemy.orm import Mapped, Session, mapped_column

from allibot_cli.errors import StorageError
from allibot_cli.store.base import Base
from allibot_cli.vision.calibration import FloorCalibration


class CalibrationRecord(Base):
    __tablename__ = "allibot_calibrations"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    method: Mapped[str] = mapped_column(String(32))
    image_width_px: Mapped[int] = mapped_column(Integer)
    image_height_px: Mapped[int] = mapped_column(Integer)
    marker_height_m: Mapped[float] = mapped_column(Float)
    parallax_corrected: Mapped[bool] = mapped_column(Boolean)
    rms_px: Mapped[float] = mapped_column(Float)
    floor_error_mean_mm: Mapped[float] = mapped_column(Float)
    floor_error_max_mm: Mapped[float] = mapped_column(Float)
    views: Mapped[int] = mapped_column(Integer)
    points: Mapped[int] = mapped_column(Integer)
    source: Mapped[str] = mapped_column(Text, default="")
    data: Mapped[dict[str, Any]] = mapped_column(JSON)


def save_calibration(session: Session, cal: FloorCalibration, source: str = "") -> int:
    """Store ``cal``; returns its id."""
    record = CalibrationRecord(
        created_at=datetime.now(UTC),
        method=cal.method,
        image_width_px=cal.image_width_px,
        image_height_px=cal.image_height_px,
        marker_height_m=cal.marker_height_m,
        parallax_corrected=cal.parallax_corrected,
        rms_px=cal.rms_px,
        floor_error_mean_mm=cal.floor_error_mean_mm,
        floor_error_max_mm=cal.floor_error_max_mm,
        views=cal.views,
        points=cal.points,
        source=source,
        data=cal.model_dump(mode="json", exclude={"id"}),
    )
    session.add(record)
    session.flush()
    return record.id


def _to_calibration(record: CalibrationRecord) -> FloorCalibration:
    return FloorCalibration.model_validate({**record.data, "id": record.id})


def load_calibration(session: Session, calibration_id: int | None = None) -> FloorCalibration:
    """The calibration with ``calibration_id``, or the newest one when it is ``None``."""
    if calibration_id is None:
        record = session.scalars(
            select(CalibrationRecord).order_by(CalibrationRecord.id.desc()).limit(1)
        ).first()
        if record is None:
            raise StorageError(
                "no calibration in the database yet; run `allibot calibrate` first, "
                "or give --calibration FILE.yaml"
            )
        return _to_calibration(record)
    record = session.get(CalibrationRecord, calibration_id)
    if record is None:
        known = session.scalars(select(CalibrationRecord.id).order_by(CalibrationRecord.id)).all()
        raise StorageError(
            f"--calibration {calibration_id}: no such calibration; stored ids: "
            + (", ".join(map(str, known)) if known else "none")
        )
    return _to_calibration(record)


def list_calibrations(session: Session) -> list[CalibrationRecord]:
    """Every stored calibration, oldest first."""
    return list(session.scalars(select(CalibrationRecord).order_by(CalibrationRecord.id)))
