"""``--apply FILE.yaml``: a copy of the terrain file with the recommended K_E and K_S.

The copy keeps the original's text and comments, changing only ``optimiser.budget`` and
``optimiser.seed_points`` in place; when the file is laid out so that this cannot be done
safely (for example the keys are absent), the terrain is written out again as plain YAML.
Either way the copy is parsed back and checked before it is written.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from allibot_cli.errors import UsageError

KEYS = ("budget", "seed_points")


def _edit_block(text: str, values: dict[str, int]) -> str | None:
    lines = text.splitlines(keepends=True)
    start = next((i for i, ln in enumerate(lines) if re.match(r"optimiser:\s*(#.*)?$", ln)), None)
    if start is not None:
        done = set()
        for i in range(start + 1, len(lines)):
            line = lines[i]
            if line.strip() and not line[0].isspace() and not line.lstrip().startswith("#"):
                break  # the next top-level key
            for key in KEYS:
                m = re.match(rf"(\s+{key}:\s*)(\d+)(.*)", line, re.DOTALL)
                if m:
                    lines[i] = f"{m.group(1)}{values[key]}{m.group(3)}"
                    done.add(key)
        return "".join(lines) if done == set(KEYS) else None
    for i, line in enumerate(lines):
        if re.match(r"optimiser:\s*\{", line):
            edited = line
            for key in KEYS:
                edited, n = re.subn(rf"(\b{key}:\s*)\d+", rf"\g<1>{values[key]}", edited)
                if n != 1:
                    return None
            lines[i] = edited
            return "".join(lines)
    return None


def recommended_terrain_text(text: str, source: str, budget: int, seed_points: int) -> str:
    from allibot_cli.config.loading import parse_terrain

    values = {"budget": budget, "seed_points": seed_points}
    header = (
        f"# K_E (optimiser.budget) = {budget} and K_S (optimiser.seed_points) = {seed_points} "
        f"recommended by `allibot bench` for {source}\n"
    )
    edited = _edit_block(text, values)
    if edited is not None:
        terrain = parse_terrain(edited, source)
        if (terrain.optimiser.budget, terrain.optimiser.seed_points) == (budget, seed_points):
            return header + edited
    data = yaml.safe_load(text)
    data.setdefault("optimiser", {}).update(values)
    out = header + yaml.safe_dump(data, sort_keys=False)
    terrain = parse_terrain(out, source)
    assert (terrain.optimiser.budget, terrain.optimiser.seed_points) == (budget, seed_points)
    return out


def check_apply_path(path: Path, terrain: str) -> None:
    """Refuse to overwrite the terrain file the bench reads (the copy is a copy)."""
    source = Path(terrain)
    if source.is_file() and path.exists() and path.resolve() == source.resolve():
        raise UsageError(
            f"--apply {path}: that is the terrain file itself; give another path for the copy"
        )
    if not path.parent.is_dir():
        raise UsageError(f"--apply {path}: directory {path.parent} does not exist")


def write_recommendation(terrain: str, path: Path, budget: int, seed_points: int) -> Path:
    from allibot_cli.config.loading import terrain_text

    text = recommended_terrain_text(terrain_text(terrain), terrain, budget, seed_points)
    path.write_text(text, encoding="utf-8")
    return path
