"""Progress bars: tqdm's text bar on stderr in a terminal, its widget in Jupyter, or a silent
stand-in when progress is off.

In a Jupyter kernel (an IPython kernel) the bar is `tqdm.notebook`'s widget when ipywidgets is
installed, else the text bar, which Jupyter also draws in place; a terminal gets the text bar on
stderr.
"""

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
    """A tqdm bar when `enabled` (the notebook's widget in Jupyter, text on stderr otherwise),
    else a NoProgress."""
    if not enabled:
        return NoProgress()
    if in_notebook() and _has_widgets():
        from tqdm.notebook import tqdm

        return tqdm(total=total, desc=description, leave=False, unit="it")
    from tqdm import tqdm

    return tqdm(total=total, desc=description, file=sys.stderr, leave=False, unit="it")


def in_notebook() -> bool:
    """Whether this process is a Jupyter (IPython) kernel."""
    shell = sys.modules.get("IPython")
    if shell is None:
        return False
    ipython = shell.get_ipython()
    return ipython is not None and "IPKernelApp" in getattr(ipython, "config", {})


def close_bars() -> None:
    """Closes every tqdm bar still open (an interrupted run's), so the next line starts clean."""
    tqdm = sys.modules.get("tqdm")
    if tqdm is None:
        return
    for bar in list(getattr(tqdm.tqdm, "_instances", ())):
        bar.close()


def _has_widgets() -> bool:
    try:
        import ipywidgets  # noqa: F401
    except ImportError:
        return False
    return True
