"""Terrain configuration: pydantic models and the loader for built-in names and YAML files."""

from allibot_cli.config.loading import builtin_terrain_names, load_terrain
from allibot_cli.config.terrain import TerrainConfig

__all__ = ["TerrainConfig", "builtin_terrain_names", "load_terrain"]
