"""One row per repeat of an episode: :class:`RunRecord`, table ``allibot_runs``.

A run links to Optuna by ``study_name`` + ``trial_number`` (no foreign key: Optuna's tables are
Optuna's). ``point_number`` is the number of the trial that first proposed the parameter point;
a trial that re-evaluates the point after a crash keeps it, so the repeat seeds stay the same
and completed repeats can be reused. Runs made outside a study (``kind`` other than ``tune``)
leave the study columns empty.

The terrain YAML is stored as used (``terrain_text`` and its SHA-256), so that a later replay can
tell that the terrain file has changed since.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import JSON, DateTime, Float, Index, Integer, String, Text, func, select
from sqlalchemy.orm import Mapped, Session, mapped_column

from allibot_cli.store.base import Base

# Outcomes that are measurements of the gait; ``aborted`` and ``error`` are not.
MEASURED_OUTCOMES = ("reached", "timeout", "fell", "lost_tracking")


class RunRecord(Base):
    __tablename__ = "allibot_runs"
    __table_args__ = (
        Index(None, "study_name", "trial_number"),
        Index(None, "study_name", "point_number", "repeat_index"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    kind: Mapped[str] = mapped_column(String(16), default="tune", server_default="tune")
    study_name: Mapped[str | None] = mapped_column(String(512))
    trial_number: Mapped[int | None] = mapped_column(Integer)
    point_number: Mapped[int | None] = mapped_column(Integer)
    repeat_index: Mapped[int] = mapped_column(Integer)
    backend: Mapped[str] = mapped_column(String(64))
    terrain_name: Mapped[str] = mapped_column(String(256))
    terrain_sha256: Mapped[str] = mapped_column(String(64))
    terrain_text: Mapped[str] = mapped_column(Text)
    params: Mapped[dict[str, float]] = mapped_column(JSON)  # every gait symbol, config units
    seed: Mapped[int] = mapped_column(Integer)
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    ended_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    outcome: Mapped[str] = mapped_column(String(32))
    travel_time_s: Mapped[float] = mapped_column(Float)
    distance_m: Mapped[float] = mapped_column(Float)
    progress_m: Mapped[float] = mapped_column(Float)
    speed_cm_s: Mapped[float | None] = mapped_column(Float)  # NULL when not a measurement
    trajectory: Mapped[dict[str, list[float]]] = mapped_column(JSON)
    recording: Mapped[dict[str, Any]] = mapped_column(JSON)
    calibration_id: Mapped[int | None] = mapped_column(Integer)  # allibot_calibrations.id
    allibot_version: Mapped[str] = mapped_column(String(64))
    message: Mapped[str] = mapped_column(Text, default="")

    @property
    def is_measurement(self) -> bool:
        return self.outcome in MEASURED_OUTCOMES

    def __repr__(self) -> str:
        return (
            f"RunRecord(id={self.id}, study={self.study_name!r}, trial={self.trial_number}, "
            f"repeat={self.repeat_index}, outcome={self.outcome!r}, speed={self.speed_cm_s})"
        )


def terrain_sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def json_safe(value: Any) -> Any:
    """``value`` with numpy scalars and arrays made plain, and non-finite floats as None."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return json_safe(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def record_from_result(
    result: Any,
    *,
    repeat_index: int,
    backend: str,
    terrain_name: str,
    terrain_text: str,
    params: Mapping[str, float],
    study_name: str | None = None,
    trial_number: int | None = None,
    point_number: int | None = None,
    kind: str = "tune",
    calibration_id: int | None = None,
) -> RunRecord:
    """A new (unsaved) row for one :class:`~allibot_cli.core.episode.EpisodeResult`."""
    from allibot_cli import __version__

    return RunRecord(
        kind=kind,
        study_name=study_name,
        trial_number=trial_number,
        point_number=point_number,
        repeat_index=repeat_index,
        backend=backend,
        terrain_name=terrain_name,
        terrain_sha256=terrain_sha256(terrain_text),
        terrain_text=terrain_text,
        params={k: float(v) for k, v in params.items()},
        seed=int(result.seed),
        started_at=result.started_at,
        ended_at=result.ended_at,
        outcome=result.outcome,
        travel_time_s=float(result.travel_time_s),
        distance_m=float(result.distance_m),
        progress_m=float(result.progress_m),
        speed_cm_s=_finite_or_none(result.speed_cm_s),
        trajectory=json_safe(result.trajectory.to_dict()),
        recording=json_safe(result.recording or {}),
        calibration_id=calibration_id,
        allibot_version=__version__,
        message=result.message or "",
    )


def result_from_record(record: RunRecord) -> Any:
    """The :class:`~allibot_cli.core.episode.EpisodeResult` a stored row describes."""
    from allibot_cli.core.episode import EpisodeResult, Trajectory

    def aware(t: datetime) -> datetime:  # SQLite gives naive datetimes back; they were UTC
        return t if t.tzinfo is not None else t.replace(tzinfo=UTC)

    trajectory = {
        k: [math.nan if x is None else x for x in v] for k, v in record.trajectory.items()
    }
    return EpisodeResult(
        outcome=record.outcome,
        seed=record.seed,
        travel_time_s=record.travel_time_s,
        distance_m=record.distance_m,
        progress_m=record.progress_m,
        speed_cm_s=math.nan if record.speed_cm_s is None else record.speed_cm_s,
        trajectory=Trajectory.from_dict(trajectory),
        started_at=aware(record.started_at),
        ended_at=aware(record.ended_at),
        message=record.message,
        recording=dict(record.recording or {}),
    )


def runs_of_study(session: Session, study_name: str) -> Sequence[RunRecord]:
    """Every run of a study, in the order they were stored."""
    stmt = select(RunRecord).where(RunRecord.study_name == study_name).order_by(RunRecord.id)
    return session.scalars(stmt).all()


def runs_of_trial(session: Session, study_name: str, trial_number: int) -> Sequence[RunRecord]:
    """The runs of one Optuna trial, by repeat index."""
    stmt = (
        select(RunRecord)
        .where(RunRecord.study_name == study_name, RunRecord.trial_number == trial_number)
        .order_by(RunRecord.repeat_index, RunRecord.id)
    )
    return session.scalars(stmt).all()


def measured_repeats(session: Session, study_name: str, point_number: int) -> dict[int, RunRecord]:
    """The completed measurements of a parameter point, by repeat index (first one wins)."""
    stmt = (
        select(RunRecord)
        .where(
            RunRecord.study_name == study_name,
            RunRecord.point_number == point_number,
            RunRecord.outcome.in_(MEASURED_OUTCOMES),
        )
        .order_by(RunRecord.id)
    )
    out: dict[int, RunRecord] = {}
    for record in session.scalars(stmt):
        out.setdefault(record.repeat_index, record)
    return out


def count_measured_runs(session: Session, study_name: str, trial_numbers: Sequence[int]) -> int:
    """How many measured repeats the given trials of a study hold."""
    stmt = select(func.count(RunRecord.id)).where(
        RunRecord.study_name == study_name,
        RunRecord.trial_number.in_(list(trial_numbers)),
        RunRecord.outcome.in_(MEASURED_OUTCOMES),
    )
    return int(session.scalar(stmt) or 0)


def study_names_with_runs(session: Session) -> list[str]:
    stmt = select(RunRecord.study_name).where(RunRecord.study_name.is_not(None)).distinct()
    return sorted(n for n in session.scalars(stmt) if n is not None)
