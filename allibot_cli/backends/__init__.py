"""Backend plugins, found through the ``allibot.backends`` entry-point group.

The built-in ``sim`` (and later ``hw``) backends register through the same group as a third
party's would, in ``pyproject.toml``::

    [project.entry-points."allibot.backends"]
    mybackend = "mypackage.backend:MyBackend"

The entry point names a :class:`~allibot_cli.core.plant.Backend` subclass; allibot builds it
with no arguments and calls ``create_plant(terrain, **options)``.
"""

from __future__ import annotations

from importlib.metadata import entry_points

from allibot_cli.core.plant import Backend
from allibot_cli.errors import UsageError

ENTRY_POINT_GROUP = "allibot.backends"


def available_backends() -> list[str]:
    return sorted({ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)})


def load_backend(name: str) -> Backend:
    matches = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not matches:
        raise UsageError(
            f"unknown backend {name!r}; available: {', '.join(available_backends()) or 'none'}"
        )
    cls = matches[0].load()
    backend = cls()
    if not isinstance(backend, Backend):
        raise UsageError(f"backend {name!r} ({matches[0].value}) is not an allibot Backend")
    return backend
