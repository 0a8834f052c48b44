"""Test-made variants of the built-in terrains (shorter timeouts, other goals, other water)."""

from __future__ import annotations

from typing import Any

import yaml

from allibot_cli.config import load_terrain
from allibot_cli.config.loading import terrain_text
from allibot_cli.config.terrain import TerrainConfig


def variant_data(name: str, **sections: dict[str, Any]) -> dict[str, Any]:
    """The built-in terrain's YAML data with some fields of some sections replaced.

    ``water={...}`` edits ``surface.water``; any other keyword names a top-level section.
    """
    data = yaml.safe_load(terrain_text(name))
    for section, fields in sections.items():
        target = data["surface"]["water"] if section == "water" else data.setdefault(section, {})
        target.update(fields)
    data["name"] = f"{name}-test"
    return data


def variant(name: str, **sections: dict[str, Any]) -> TerrainConfig:
    if not sections:
        return load_terrain(name)
    return TerrainConfig.model_validate(variant_data(name, **sections))
