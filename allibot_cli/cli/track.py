"""`allibot track`: follow the robot's markers on the floor from a camera or a recording."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Annotated

import typer

from allibot_cli.cli.calibrate import DbOption, RigOption, StorageOption
from allibot_cli.cli.options import TerrainOption
from allibot_cli.errors import StorageError, UsageError

CSV_COLUMNS = [
    "t_s",
    "front_x_m",
    "front_y_m",
    "rear_x_m",
    "rear_y_m",
    "centroid_x_m",
    "centroid_y_m",
    "heading_deg",
    "goal_x_m",
    "goal_y_m",
    "goal_seen",
]


def _load_calibration(calibration: str | None, db: str | None, storage: str | None):
    from allibot_cli.vision.calibration import load_calibration_file

    if calibration is not None and not calibration.isdigit():
        return load_calibration_file(Path(calibration))
    from allibot_cli.store import open_store, storage_url
    from allibot_cli.store.calibrations import load_calibration

    url = storage_url(db, storage)
    if storage is None and not Path(db or "allibot.db").is_file():
        raise StorageError(
            f"no calibration: {db or 'allibot.db'} does not exist; run `allibot calibrate` "
            "first, or give --calibration FILE.yaml (or --db FILE)"
        )
    with open_store(url) as store, store.session() as session:
        return load_calibration(session, None if calibration is None else int(calibration))


def _fmt(v) -> str:
    return "" if v is None else f"{v:.5f}"


def _row(tr) -> list[str]:
    f, r, c, g = tr.front_xy, tr.rear_xy, tr.centroid_xy, tr.goal_xy
    heading = tr.heading_rad
    return [
        f"{tr.time_s:.4f}",
        *(_fmt(None if p is None else p[i]) for p in (f, r, c) for i in (0, 1)),
        "" if heading is None else f"{math.degrees(heading):.3f}",
        _fmt(None if g is None else g[0]),
        _fmt(None if g is None else g[1]),
        str(int(tr.goal_seen)),
    ]


def _line(tr) -> str:
    def xy(p):
        return "-" if p is None else f"({p[0]:+.4f}, {p[1]:+.4f})"

    heading = "-" if tr.heading_rad is None else f"{math.degrees(tr.heading_rad):+7.2f}°"
    return (
        f"t={tr.time_s:7.3f} s  front {xy(tr.front_xy)}  rear {xy(tr.rear_xy)}  "
        f"centroid {xy(tr.centroid_xy)}  heading {heading}  goal {xy(tr.goal_xy)}"
        + ("" if tr.goal_seen else " (course)")
    )


def track(
    source: Annotated[
        str | None,
        typer.Option(
            help="Device index, video file, image folder or http/rtsp URL "
            "(default: the rig's camera.source)."
        ),
    ] = None,
    calibration: Annotated[
        str | None,
        typer.Option(
            help="A stored calibration id, or a calibration YAML (default: the newest stored)."
        ),
    ] = None,
    csv_path: Annotated[
        Path | None, typer.Option("--csv", help="Write one row per frame to this CSV file.")
    ] = None,
    show: Annotated[
        Path | None, typer.Option(help="Write an annotated video (markers, heading, floor grid).")
    ] = None,
    frames: Annotated[int | None, typer.Option(help="Stop after this many frames.")] = None,
    duration: Annotated[float | None, typer.Option(help="Stop after this many seconds.")] = None,
    rig: RigOption = "default",
    terrain: TerrainOption = "flat-high-friction",
    db: DbOption = None,
    storage: StorageOption = None,
) -> None:
    """Follow the robot: per frame its markers, centroid, heading and goal on the floor.

    Prints a line per frame (or writes --csv), then the detection rate and frames per second.
    """
    from allibot_cli.config import load_terrain
    from allibot_cli.vision.rig import load_rig

    if frames is not None and frames < 1:
        raise UsageError(f"--frames {frames}: must be at least 1")
    if duration is not None and duration <= 0:
        raise UsageError(f"--duration {duration:g}: must be positive (seconds)")
    for path, flag in ((csv_path, "--csv"), (show, "--show")):
        if path is not None and not path.parent.is_dir():
            raise UsageError(f"{flag} {path}: directory {path.parent} does not exist")
    rig_cfg = load_rig(rig)
    course = load_terrain(terrain).course
    cal = _load_calibration(calibration, db, storage)

    from allibot_cli.vision.overlay import annotate
    from allibot_cli.vision.source import iter_frames
    from allibot_cli.vision.tracker import Tracker
    from allibot_cli.vision.tracking_run import run_tracking
    from allibot_cli.vision.video_file import VideoFileWriter

    src = source if source is not None else rig_cfg.camera.source
    cam = rig_cfg.camera
    stream = iter_frames(
        src,
        open_timeout_s=cam.open_timeout_s,
        read_timeout_s=cam.read_timeout_s,
        max_age_s=cam.max_frame_age_s,
    )
    tracker = Tracker(cal, rig_cfg, course.goal_xy_m)
    ident = f"#{cal.id}" if cal.id is not None else str(calibration)
    typer.echo(f"tracking {src} with calibration {ident} ({cal.method})")

    csv_file = open(csv_path, "w", newline="", encoding="utf-8") if csv_path else None  # noqa: SIM115
    writer = csv.writer(csv_file) if csv_file else None
    if writer:
        writer.writerow(CSV_COLUMNS)
    video = VideoFileWriter(show) if show else None

    def on_frame(tr, frame) -> None:
        if writer:
            writer.writerow(_row(tr))
        else:
            typer.echo(_line(tr))
        if video:
            video.write(annotate(frame, tr, cal, rig_cfg.arena))

    try:
        summary = run_tracking(
            stream, tracker, max_frames=frames, max_duration_s=duration, on_frame=on_frame
        )
    finally:
        stream.close()
        if csv_file:
            csv_file.close()
        if video:
            video.close()
    typer.echo(summary.describe())
    if csv_path:
        typer.echo(f"wrote {summary.frames} rows to {csv_path}")
    if show:
        typer.echo(f"wrote {video.frames} annotated frames to {show}")
