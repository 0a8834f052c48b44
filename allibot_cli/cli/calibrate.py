"""`allibot calibrate`: calibrate the overhead camera to the floor and store the result."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from allibot_cli.errors import UsageError

DbOption = Annotated[
    str | None, typer.Option("--db", help="The SQLite trial database (default allibot.db).")
]
StorageOption = Annotated[
    str | None,
    typer.Option(
        "--storage", help="A database URL instead of --db (e.g. postgresql+psycopg://...)."
    ),
]

RigOption = Annotated[
    str, typer.Option("--rig", help="A built-in rig name or a rig YAML file (marker colours...).")
]


def _size(text: str, flag: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UsageError(
            f"{flag} {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 1280x960"
        ) from None
    if w <= 0 or h <= 0:
        raise UsageError(f"{flag} {text}: width and height must be positive")
    return w, h


def _pair(text: str, flag: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"{flag} {text!r}: expected X,Y in metres, e.g. 0,0") from None
    return x, y


def _positive_mm(value: float | None, flag: str) -> float | None:
    if value is not None and value < 0:
        raise UsageError(f"{flag} {value:g}: must be zero or positive (millimetres)")
    return value


def calibrate(
    grid: Annotated[
        str | None, typer.Option(help="Chessboard inner corners COLSxROWS, e.g. 9x6.")
    ] = None,
    square_mm: Annotated[float | None, typer.Option(help="Chessboard square size (mm).")] = None,
    source: Annotated[
        str | None,
        typer.Option(help="Capture views live: a device index, video file or http/rtsp URL."),
    ] = None,
    images: Annotated[
        Path | None, typer.Option(help="A folder of images of the board instead of --source.")
    ] = None,
    points: Annotated[
        Path | None,
        typer.Option(help="A CSV of measured pixel <-> floor pairs (u_px,v_px,x_m,y_m[,z_m])."),
    ] = None,
    image_size: Annotated[
        str | None, typer.Option(help="WIDTHxHEIGHT of the camera's frames (with --points).")
    ] = None,
    import_file: Annotated[
        Path | None, typer.Option("--import", help="Store a calibration exported as YAML.")
    ] = None,
    marker_height_mm: Annotated[
        float, typer.Option(help="Height of the robot's markers above the floor (mm).")
    ] = 0.0,
    camera_height_mm: Annotated[
        float | None,
        typer.Option(help="Lens height above the floor (mm); needed when no tilted views exist."),
    ] = None,
    board_origin_m: Annotated[
        str,
        typer.Option(help="Floor X,Y (m) of the first inner corner in the first floor view."),
    ] = "0,0",
    views: Annotated[int, typer.Option(help="Views to capture from --source.")] = 15,
    duration: Annotated[float, typer.Option(help="Give up capturing after this many s.")] = 120.0,
    rig: RigOption = "default",
    force: Annotated[
        bool, typer.Option(help="Keep a calibration worse than the rig's limits.")
    ] = False,
    export: Annotated[Path | None, typer.Option(help="Also write the calibration as YAML.")] = None,
    list_: Annotated[bool, typer.Option("--list", help="List the stored calibrations.")] = False,
    db: DbOption = None,
    storage: StorageOption = None,
) -> None:
    """Calibrate the camera with a chessboard on the floor (or measured points) and store it.

    Add views of the board held tilted, or give --camera-height-mm, for raised markers.
    """
    from allibot_cli.store import open_store, storage_url
    from allibot_cli.store.calibrations import list_calibrations, save_calibration

    if list_:
        with open_store(storage_url(db, storage)) as store, store.session() as session:
            rows = list_calibrations(session)
            if not rows:
                typer.echo("no calibrations stored")
            for r in rows:
                typer.echo(
                    f"#{r.id}  {r.created_at:%Y-%m-%d %H:%M}  {r.method:<16} "
                    f"{r.image_width_px}x{r.image_height_px}  {r.rms_px:.3f} px  "
                    f"{r.floor_error_mean_mm:.2f} mm  markers {r.marker_height_m * 1000:g} mm"
                )
        return

    if export is not None and not export.parent.is_dir():
        raise UsageError(f"--export {export}: directory {export.parent} does not exist")
    modes = [m for m, v in (("--grid", grid), ("--points", points), ("--import", import_file)) if v]
    if len(modes) != 1:
        raise UsageError(
            "give exactly one of --grid COLSxROWS (a chessboard), --points FILE.csv or "
            f"--import FILE.yaml (got {', '.join(modes) or 'none'})"
        )
    _positive_mm(marker_height_mm, "--marker-height-mm")
    if camera_height_mm is not None and camera_height_mm <= marker_height_mm:
        raise UsageError(
            f"--camera-height-mm {camera_height_mm:g}: must be above the markers "
            f"({marker_height_mm:g} mm)"
        )
    marker_h = marker_height_mm / 1000
    camera_h = None if camera_height_mm is None else camera_height_mm / 1000

    from allibot_cli.vision.rig import load_rig

    rig_cfg = load_rig(rig)
    described = ""
    if import_file is not None:
        from allibot_cli.vision.calibration import load_calibration_file

        cal = load_calibration_file(import_file)
        described = f"imported from {import_file}"
    elif points is not None:
        from allibot_cli.vision.calibration_fit import check_quality, fit_points
        from allibot_cli.vision.points_csv import read_points_csv

        if image_size is None:
            raise UsageError("--points needs --image-size WIDTHxHEIGHT of the camera's frames")
        px, xyz = read_points_csv(points)
        cal = fit_points(
            px,
            xyz,
            _size(image_size, "--image-size"),
            marker_height_m=marker_h,
            camera_height_m=camera_h,
        )
        check_quality(
            cal, rig_cfg.calibration.max_rms_px, rig_cfg.calibration.max_floor_error_mm, force
        )
        described = f"points {points}"
    else:
        from allibot_cli.vision.board_capture import views_from_images, views_from_stream
        from allibot_cli.vision.calibration_fit import check_quality, fit_board
        from allibot_cli.vision.chessboard import parse_grid
        from allibot_cli.vision.source import iter_frames

        cols, rows = parse_grid(grid)
        origin_xy = _pair(board_origin_m, "--board-origin-m")
        if square_mm is None or square_mm <= 0:
            raise UsageError("--grid needs --square-mm, the board's square size in mm (> 0)")
        if (source is None) == (images is None):
            raise UsageError("--grid needs exactly one of --source SRC (live) or --images DIR")
        if images is not None:
            got = views_from_images(images, cols, rows)
            typer.echo(f"board found in {len(got.views)} of {got.frames_seen} images")
            if got.without_board:
                typer.echo("no board in: " + ", ".join(got.without_board))
            described = f"images {images}"
        else:
            if views < 3:
                raise UsageError(f"--views {views}: at least 3 views are needed")
            cam = rig_cfg.camera
            frames = iter_frames(
                source, open_timeout_s=cam.open_timeout_s, read_timeout_s=cam.read_timeout_s
            )
            typer.echo(
                f"capturing up to {views} views from {source}: move the board around "
                "the floor, then hold it at varied tilts"
            )
            try:
                got = views_from_stream(
                    frames,
                    cols,
                    rows,
                    views,
                    duration,
                    on_view=lambda n, t: typer.echo(f"  view {n}/{views} accepted at {t:.1f} s"),
                )
            finally:
                frames.close()  # stop the camera as soon as the views are taken
            described = f"source {source}"
        cal = fit_board(
            got.views,
            got.image_size,
            cols,
            rows,
            square_mm / 1000,
            marker_height_m=marker_h,
            camera_height_m=camera_h,
            board_origin_xy=origin_xy,
        )
        for note in cal.notes:
            typer.echo(note)
        check_quality(
            cal, rig_cfg.calibration.max_rms_px, rig_cfg.calibration.max_floor_error_mm, force
        )

    url = storage_url(db, storage)
    with open_store(url) as store, store.session() as session:
        cal = cal.model_copy(update={"id": save_calibration(session, cal, described)})
    typer.echo(cal.summary())
    from allibot_cli.store import display_url

    typer.echo(f"stored as calibration #{cal.id} in {display_url(url)} (the default from now on)")
    if export is not None:
        export.write_text(cal.to_yaml(), encoding="utf-8")
        typer.echo(f"wrote {export}")
