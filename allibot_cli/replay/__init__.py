"""`allibot replay` and `allibot runs`: find a stored run, simulate it again or draw its
recording, and film it.

- :func:`replay` (:mod:`.service`): replay one run, report its deviation from the stored one;
- :func:`list_runs` (:mod:`.listing`): the stored runs with their ids;
- :mod:`.plot`, :mod:`.video`: the replay figure and the video.

Importing this package imports neither a simulator nor matplotlib; the functions do.
"""

from allibot_cli.replay.listing import find_run, list_runs, run_lines
from allibot_cli.replay.service import ReplayRequest, ReplayResult, replay

__all__ = ["ReplayRequest", "ReplayResult", "find_run", "list_runs", "replay", "run_lines"]
