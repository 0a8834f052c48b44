"""Replay a stored run: simulate it again, or draw it from its recording.

- A ``sim`` run is simulated again with the terrain text, parameters and seed stored with it;
  the largest absolute difference from the stored trajectory over every field (time, centroid,
  heading, error angle, gamma_B, gamma_L) is reported. The simulator is deterministic for a
  seed, so it is 0.0 for the same allibot (and the same simulator model).
- A run from any other backend (the robot) is drawn from its recording; with ``backend="sim"``
  its parameters are also run in simulation, from its stored seed on its stored terrain, and
  both paths are drawn together: the reality gap.

The terrain text stored with the run is always what is replayed. It is compared with the terrain
file as it is now (``terrain`` if given, else the built-in terrain of that name, else
``<name>.yaml`` in the working directory); a difference is reported, not silently used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from allibot_cli.errors import UsageError

SIM = "sim"
VIDEO_SUFFIXES = (".mp4", ".gif")


@dataclass(frozen=True)
class ReplayRequest:
    url: str
    run_id: int | None = None
    study: str | None = None
    trial: int | None = None
    repeat: int = 0
    backend: str | None = None  # "sim": also simulate a hardware run
    terrain: str | None = None  # the terrain file (or built-in name) to compare with
    plot: Path | None = None
    video: Path | None = None
    video_fps: float = 15.0
    video_size: tuple[int, int] = (480, 360)


@dataclass
class TerrainCheck:
    status: str  # "unchanged", "changed" or "unknown"
    compared_with: str | None
    stored_sha256: str
    current_sha256: str | None

    def describe(self, name: str) -> str:
        if self.status == "unchanged":
            return f"terrain {name!r}: unchanged since the run ({self.compared_with})"
        if self.status == "changed":
            return (
                f"terrain {name!r} HAS CHANGED since this run: {self.compared_with} now has "
                f"sha256 {self.current_sha256[:12]}, the run was made with "
                f"{self.stored_sha256[:12]}; replayed with the terrain text stored with the run"
            )
        return (
            f"terrain {name!r}: no terrain file found to compare with (not a built-in, no "
            f"{name}.yaml here); give --terrain FILE to check it; replayed with the stored text"
        )


@dataclass
class RunSummary:
    outcome: str
    speed_cm_s: float | None
    travel_time_s: float
    samples: int


@dataclass
class ReplayResult:
    run_id: int
    study: str | None
    trial: int | None
    repeat: int
    backend: str
    terrain_name: str
    params: dict[str, float]
    seed: int
    stored: RunSummary
    terrain: TerrainCheck
    simulated: RunSummary | None = None
    max_deviation: float | None = None  # stored sim run vs its replay
    deviation_by_field: dict[str, float] = field(default_factory=dict)
    stored_version: str = ""
    version: str = ""
    plot: Path | None = None
    video: Path | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def reproduced(self) -> bool | None:
        if self.backend != SIM or self.max_deviation is None:
            return None
        return self.max_deviation == 0.0

    def to_json(self) -> dict[str, Any]:
        from dataclasses import asdict

        from allibot_cli.store import json_safe

        data = asdict(self)
        data["plot"] = str(self.plot) if self.plot else None
        data["video"] = str(self.video) if self.video else None
        data["reproduced"] = self.reproduced
        if self.max_deviation is not None and math.isinf(self.max_deviation):
            data["max_deviation"] = "inf"
        return json_safe(data)

    def lines(self) -> list[str]:
        def summary(s: RunSummary) -> str:
            speed = "-" if s.speed_cm_s is None else f"{s.speed_cm_s:.4f} cm/s"
            return f"{s.outcome}, {speed}, {s.travel_time_s:.3f} s, {s.samples} samples"

        where = (
            f"study {self.study} trial {self.trial} repeat {self.repeat}"
            if self.study
            else "outside a study"
        )
        params = ", ".join(f"{k}={v:.4g}" for k, v in sorted(self.params.items()))
        out = [
            f"run {self.run_id} ({where}): backend {self.backend}, terrain {self.terrain_name}, "
            f"seed {self.seed}",
            f"parameters: {params}",
            self.terrain.describe(self.terrain_name),
            f"stored:     {summary(self.stored)}",
        ]
        if self.simulated is not None:
            label = "replayed: " if self.backend == SIM else "simulated:"
            out.append(f"{label}  {summary(self.simulated)}")
        if self.backend == SIM and self.max_deviation is not None:
            verdict = "reproduced exactly" if self.reproduced else "NOT reproduced"
            out.append(
                f"max deviation from the stored trajectory: {self.max_deviation:.6g} ({verdict})"
            )
        out += [f"note: {n}" for n in self.notes]
        if self.plot is not None:
            out.append(f"wrote plot to {self.plot}")
        if self.video is not None:
            out.append(f"wrote video to {self.video}")
        return out


def check_terrain(record: Any, terrain: str | None) -> TerrainCheck:
    from allibot_cli.config.loading import builtin_terrain_names, terrain_text
    from allibot_cli.store import terrain_sha256

    candidates: list[str] = []
    if terrain is not None:
        names = builtin_terrain_names()
        is_path = Path(terrain).suffix in {".yaml", ".yml"} or "/" in terrain
        if not is_path and terrain not in names:
            raise UsageError(
                f"--terrain {terrain!r}: not a terrain file (.yaml) nor a built-in terrain; "
                f"built-in: {', '.join(names)}"
            )
        candidates = [terrain]
    elif record.terrain_name in builtin_terrain_names():
        candidates = [record.terrain_name]
    elif Path(f"{record.terrain_name}.yaml").is_file():
        candidates = [f"{record.terrain_name}.yaml"]
    if not candidates:
        return TerrainCheck("unknown", None, record.terrain_sha256, None)
    source = candidates[0]
    try:
        text = terrain_text(source)
    except FileNotFoundError:
        raise UsageError(f"--terrain {source}: no such terrain file") from None
    sha = terrain_sha256(text)
    label = (
        f"built-in terrain {source}"
        if terrain is None and "/" not in source and not source.endswith(".yaml")
        else source
    )
    status = "unchanged" if sha == record.terrain_sha256 else "changed"
    return TerrainCheck(status, label, record.terrain_sha256, sha)


def _summary(result: Any) -> RunSummary:
    speed = result.speed_cm_s
    return RunSummary(
        result.outcome,
        float(speed) if speed is not None and math.isfinite(speed) else None,
        float(result.travel_time_s),
        len(result.trajectory.t_s),
    )


def _check_request(request: ReplayRequest) -> None:
    if request.run_id is not None and (request.study is not None or request.trial is not None):
        raise UsageError("give either RUN_ID or --study NAME --trial N, not both")
    if request.run_id is None and (request.study is None or request.trial is None):
        raise UsageError("give a RUN_ID, or --study NAME and --trial N (see `allibot runs`)")
    if request.backend is not None and request.backend != SIM:
        raise UsageError(
            f"--backend {request.backend!r}: a stored run can only be replayed in simulation; "
            "allowed: sim"
        )
    if request.plot is not None and request.plot.suffix.lower() != ".png":
        raise UsageError(f"--plot {request.plot}: the plot is a PNG; give a FILE.png")
    if request.video is not None and request.video.suffix.lower() not in VIDEO_SUFFIXES:
        raise UsageError(f"--video {request.video}: allowed: FILE.mp4 or FILE.gif")
    for flag, path in (("--plot", request.plot), ("--video", request.video)):
        if path is not None and not path.parent.resolve().is_dir():
            raise UsageError(f"{flag} {path}: directory {path.parent} does not exist")
    if request.repeat < 0:
        raise UsageError(f"--repeat {request.repeat}: must be 0 or more")


def replay(request: ReplayRequest) -> ReplayResult:
    """Replay the run ``request`` names; see the module docstring."""
    from allibot_cli import __version__
    from allibot_cli.config.loading import parse_terrain
    from allibot_cli.replay.listing import find_run, open_existing
    from allibot_cli.store import result_from_record

    _check_request(request)
    with open_existing(request.url) as store, store.session() as session:
        record = find_run(session, request.run_id, request.study, request.trial, request.repeat)
        session.expunge(record)
    stored = result_from_record(record)
    result = ReplayResult(
        run_id=record.id,
        study=record.study_name,
        trial=record.trial_number,
        repeat=record.repeat_index,
        backend=record.backend,
        terrain_name=record.terrain_name,
        params=dict(record.params),
        seed=record.seed,
        stored=_summary(stored),
        terrain=check_terrain(record, request.terrain),
        stored_version=record.allibot_version,
        version=__version__,
    )
    if record.allibot_version != __version__:
        result.notes.append(
            f"the run was made by allibot {record.allibot_version}, this is {__version__}: "
            "a different simulator may not reproduce it exactly"
        )
    terrain = parse_terrain(record.terrain_text, f"terrain text stored with run {record.id}")

    simulate = record.backend == SIM or request.backend == SIM
    replayed = None
    if simulate:
        replayed = _simulate(record, terrain, request)
        result.simulated = _summary(replayed)
        if record.backend == SIM:
            compared = replayed.trajectory
            n = len(stored.trajectory.t_s)
            if record.outcome == "aborted" and len(compared.t_s) > n:
                # Ctrl-C cut the stored run short; the replay runs to the end, so only the
                # samples both have can be compared.
                compared = _prefix(compared, n)
                result.notes.append(
                    f"the run was aborted after {n} samples; compared over those, the replay "
                    f"went on to {replayed.outcome}"
                )
            result.max_deviation = stored.trajectory.max_deviation(compared)
            result.deviation_by_field = _deviation_by_field(stored.trajectory, compared)
            if len(compared.t_s) != n:
                result.notes.append(
                    f"the replay has {len(compared.t_s)} samples, the stored run {n}"
                )
            if result.max_deviation != 0.0 and record.allibot_version == __version__:
                result.notes.append(
                    "the simulation did not reproduce the stored run although the allibot "
                    "version is the same: the simulator or its model changed since"
                )
    elif request.video is not None:
        from allibot_cli.replay.video import recorded_video

        recorded_video(
            stored,
            terrain,
            request.video,
            request.video_fps,
            request.video_size,
            f"run {record.id}: recorded on {record.backend}",
        )
    if request.video is not None:
        result.video = request.video
    if not simulate and request.plot is None:
        result.notes.append(
            "a recorded run is not simulated: give --plot FILE.png to draw it, "
            "--backend sim to set it beside its simulation"
        )
    if request.plot is not None:
        from allibot_cli.replay.plot import plot_replay

        result.plot = plot_replay(record, stored, replayed, terrain, request.plot)
    return result


def _simulate(record: Any, terrain: Any, request: ReplayRequest) -> Any:
    from allibot_cli.backends import load_backend
    from allibot_cli.core.episode import run_episode
    from allibot_cli.core.params import GaitParams

    params = GaitParams.from_symbols(record.params)
    plant = load_backend(SIM).create_plant(terrain)
    try:
        if request.video is None:
            return run_episode(plant, terrain, params, record.seed)
        from allibot_cli.replay.video import SimFilm

        film = SimFilm(plant, terrain, request.video_fps, request.video_size)
        replayed = run_episode(film, terrain, params, record.seed)
        film.write(request.video, f"run {record.id}: {record.study_name or record.kind}")
        return replayed
    finally:
        plant.close()


def _prefix(trajectory: Any, n: int) -> Any:
    from dataclasses import fields, replace

    return replace(
        trajectory, **{f.name: getattr(trajectory, f.name)[:n] for f in fields(trajectory)}
    )


def _deviation_by_field(a: Any, b: Any) -> dict[str, float]:
    import numpy as np

    from allibot_cli.core.episode import TRAJECTORY_FIELDS

    if len(a.t_s) != len(b.t_s):
        return {}
    return {
        n: float(np.max(np.abs(getattr(a, n) - getattr(b, n)), initial=0.0))
        for n in TRAJECTORY_FIELDS
    }
