"""The command line: one thin Typer module per command group, wired up in :mod:`.app`."""
