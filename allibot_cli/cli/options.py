"""Option types and parsers shared by several commands."""

from __future__ import annotations

from typing import Annotated

import typer

from allibot_cli.errors import UsageError

TerrainOption = Annotated[
    str,
    typer.Option(
        "--terrain",
        "-t",
        help="A built-in terrain name (see `allibot terrains`) or a path to a terrain YAML file.",
    ),
]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="A gait parameter, SYMBOL=VALUE in degrees or seconds (A_H, A_K, A_B, T, N_dphi). "
        "Repeat for several.",
    ),
]


def parse_assignments(items: list[str] | None, flag: str = "--set") -> dict[str, float]:
    """``["A_K=30", "T=3"]`` (or ``["A_K=30,T=3"]``) -> ``{"A_K": 30.0, "T": 3.0}``."""
    out: dict[str, float] = {}
    for item in items or []:
        for part in item.split(","):
            part = part.strip()
            if not part:
                continue
            key, sep, value = part.partition("=")
            if not sep or not key.strip():
                raise UsageError(f"{flag} {part!r}: expected SYMBOL=VALUE, for example A_K=30")
            try:
                out[key.strip()] = float(value)
            except ValueError:
                raise UsageError(f"{flag} {part!r}: {value.strip()!r} is not a number") from None
    return out
