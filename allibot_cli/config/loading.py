"""Find and load terrain files: a built-in name or a path to a YAML file."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import yaml
from pydantic import ValidationError

from allibot_cli.config.terrain import TerrainConfig
from allibot_cli.errors import ConfigError

BUILTIN_PACKAGE = "allibot_cli.terrains"


def _builtin_dir() -> resources.abc.Traversable:
    return resources.files(BUILTIN_PACKAGE)


def builtin_terrain_names() -> list[str]:
    return sorted(
        p.name.removesuffix(".yaml") for p in _builtin_dir().iterdir() if p.name.endswith(".yaml")
    )


def format_validation_error(source: str, err: ValidationError) -> str:
    """One line: ``source: field.path: message (got value)`` for each problem."""
    parts = []
    for e in err.errors():
        loc = ".".join(str(x) for x in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key; check the spelling against the terrain file reference"
        got = e.get("input")
        show_got = e["type"] != "extra_forbidden" and not isinstance(got, dict)
        where = f"{loc}: " if loc else ""
        parts.append(f"{where}{msg}" + (f" (got {got!r})" if show_got else ""))
    return f"{source}: " + "; ".join(parts)


def parse_terrain(text: str, source: str) -> TerrainConfig:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{source}: YAML syntax error{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: a terrain file must be a YAML mapping of fields")
    try:
        return TerrainConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(source, exc)) from None


def load_terrain(name_or_path: str) -> TerrainConfig:
    """A built-in terrain by name, or a terrain file by path."""
    path = Path(name_or_path)
    looks_like_path = path.suffix in {".yaml", ".yml"} or "/" in name_or_path
    if looks_like_path:
        if not path.is_file():
            raise ConfigError(f"terrain file {name_or_path} does not exist")
        return parse_terrain(path.read_text(encoding="utf-8"), str(path))
    names = builtin_terrain_names()
    if name_or_path not in names:
        raise ConfigError(
            f"unknown terrain {name_or_path!r}; built-in terrains: {', '.join(names)} "
            "(or give a path to a .yaml file)"
        )
    resource = _builtin_dir() / f"{name_or_path}.yaml"
    return parse_terrain(resource.read_text(encoding="utf-8"), f"{name_or_path}.yaml")


def terrain_text(name_or_path: str) -> str:
    """The raw text of a terrain, for storing beside a run so a replay can detect changes."""
    path = Path(name_or_path)
    if path.suffix in {".yaml", ".yml"} or "/" in name_or_path:
        return path.read_text(encoding="utf-8")
    return (_builtin_dir() / f"{name_or_path}.yaml").read_text(encoding="utf-8")
