"""`allibot terrains`: list the built-in terrains, or show one resolved."""

from __future__ import annotations

from typing import Annotated

import typer
import yaml

from allibot_cli.config import builtin_terrain_names, load_terrain

app = typer.Typer(help="List the built-in terrains, or show one fully resolved.")


@app.callback(invoke_without_command=True)
def list_terrains(ctx: typer.Context) -> None:
    """List the built-in terrains with a one-line description each."""
    if ctx.invoked_subcommand is not None:
        return
    names = builtin_terrain_names()
    width = max(len(n) for n in names)
    for name in names:
        typer.echo(f"{name:<{width}}  {load_terrain(name).description}")


@app.command("show")
def show(
    name: Annotated[str, typer.Argument(help="A built-in terrain name or a YAML file path.")],
) -> None:
    """Print the terrain with every default filled in, as YAML."""
    terrain = load_terrain(name)
    typer.echo(yaml.safe_dump(terrain.model_dump(mode="json"), sort_keys=False).rstrip())
