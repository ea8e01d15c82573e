"""The errors a user sees: each is one line that names the file, field, argument or path at fault.

`mission` (the command line) prints any `MissionError` as `mission: error: <message>` and exits
with status 2, without a traceback; library callers catch the subclass they care about.
"""

from __future__ import annotations


class MissionError(Exception):
    """A user error (a bad file, field, argument or path); the message is one line naming it."""


class ScenarioError(MissionError, ValueError):
    """A scenario file or field is invalid; the message names the file, the field and the value."""


class OutputError(MissionError):
    """A file the user asked for cannot be written (or read back); the message names the path."""
