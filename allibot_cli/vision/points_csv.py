"""Read measured pixel <-> floor point pairs from a CSV file (``allibot calibrate --points``).

The file has a header naming the columns ``u_px, v_px, x_m, y_m`` and optionally ``z_m``
(the point's height above the floor, 0 when absent)::

    u_px,v_px,x_m,y_m
    102.4,88.0,-0.5,0.75
    ...
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from allibot_cli.errors import UsageError

REQUIRED = ("u_px", "v_px", "x_m", "y_m")


def read_points_csv(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(pixels (N, 2), floor points (N, 3))`` from ``path``."""
    if not path.is_file():
        raise UsageError(f"--points {path}: no such file")
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        header = [h.strip() for h in reader.fieldnames or []]
        missing = [c for c in REQUIRED if c not in header]
        if missing:
            raise UsageError(
                f"--points {path}: missing column(s) {', '.join(missing)}; the header must name "
                "u_px, v_px, x_m, y_m and optionally z_m"
            )
        px, xyz = [], []
        for line, row in enumerate(reader, start=2):
            row = {k.strip(): v for k, v in row.items() if k is not None}
            try:
                px.append([float(row["u_px"]), float(row["v_px"])])
                xyz.append([float(row["x_m"]), float(row["y_m"]), float(row.get("z_m") or 0.0)])
            except (TypeError, ValueError):
                raise UsageError(
                    f"--points {path}: line {line}: every value must be a number"
                ) from None
    return np.array(px, float).reshape(-1, 2), np.array(xyz, float).reshape(-1, 3)
