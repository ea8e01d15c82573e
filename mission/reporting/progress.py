"""Progress bars on stderr (tqdm), or a silent stand-in when progress is off."""

from __future__ import annotations

import sys


class NoProgress:
    """The tqdm calls this project makes, doing nothing."""

    def update(self, n=1):
        pass

    def set_postfix_str(self, text):
        pass

    def close(self):
        pass


def progress_bar(enabled: bool, description: str, total):
    """A tqdm bar on stderr when `enabled`, else a NoProgress."""
    if not enabled:
        return NoProgress()
    from tqdm import tqdm

    return tqdm(total=total, desc=description, file=sys.stderr, leave=False, unit="it")
