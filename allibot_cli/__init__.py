"""allibot: Bayesian-optimisation gait tuning for the Alli-bot amphibious robot."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("allibot")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
