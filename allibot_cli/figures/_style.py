"""Matplotlib set-up shared by every figure: headless backend, one look."""

from __future__ import annotations


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display on lab servers or CI)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "figure.dpi": 110,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "font.size": 10,
        }
    )
    return plt


def save(fig, path) -> None:
    """Write ``fig`` as a PNG; fast zlib level (the default, 6, costs several times longer for
    files barely smaller), then close it."""
    import matplotlib.pyplot as plt

    fig.savefig(path, pil_kwargs={"compress_level": 1})
    plt.close(fig)
