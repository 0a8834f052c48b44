"""The one exception root of allibot.

Everything a user can cause (a bad file, a bad flag, a camera that does not open) raises a
subclass of :class:`AllibotError`. The CLI turns it into one line on standard error and the
exit code the class carries; anything else is a bug and keeps its traceback.
"""


class AllibotError(Exception):
    """A problem the user can fix; the message says what was wrong and what is allowed."""

    exit_code = 1


class UsageError(AllibotError):
    """Bad input: a config file, a flag, a parameter value."""

    exit_code = 2


class ConfigError(UsageError):
    """A terrain or rig file that does not validate."""


class BackendError(AllibotError):
    """A plant failed while running (physics, link, camera)."""


class StorageError(AllibotError):
    """The trial database cannot be used as asked."""

    exit_code = 2


class Interrupted(AllibotError):
    """The user pressed Ctrl-C; work done so far is kept."""

    exit_code = 130
