"""Progress on long runs: tqdm's text bar on stderr in a terminal, its widget in Jupyter, a line
every `LOG_INTERVAL` seconds when stderr is a file or a pipe (a batch job's log), or a silent
stand-in when progress is off.

In a Jupyter kernel (an IPython kernel) the bar is `tqdm.notebook`'s widget when ipywidgets is
installed, else the text bar, which Jupyter also draws in place; a terminal gets the text bar on
stderr. A log gets no carriage returns: a run shorter than `LOG_INTERVAL` writes nothing, a
longer one a line per interval and one at its end.
"""

from __future__ import annotations

import sys
import time

LOG_INTERVAL = 30.0  # [s] between two progress lines in a log


class NoProgress:
    """The tqdm calls this project makes, doing nothing."""

    def update(self, n=1):
        pass

    def set_postfix_str(self, text):
        pass

    def set_postfix(self, **fields):
        pass

    def close(self):
        pass


class LogProgress:
    """The tqdm calls this project makes, as whole lines on `stream` at most every `interval`
    seconds: `description: done[/total] unit, elapsed[, postfix]`."""

    def __init__(self, description: str, total, unit: str, *, interval=LOG_INTERVAL, stream=None):
        self.description, self.total, self.unit = description, total, unit
        self.interval = interval
        self.stream = sys.stderr if stream is None else stream
        self.done = 0.0
        self.postfix = ""
        self.started = self._last = time.monotonic()
        self.lines = 0

    def update(self, n=1):
        self.done += n
        if time.monotonic() - self._last >= self.interval:
            self._write()

    def set_postfix_str(self, text):
        self.postfix = str(text)

    def set_postfix(self, **fields):
        self.postfix = ", ".join(f"{name}={value}" for name, value in fields.items())

    def close(self):
        if self.lines:  # a long run's log says it ended; a short run's stays quiet
            self._write(last=True)

    def _write(self, last: bool = False) -> None:
        now = time.monotonic()
        self._last = now
        self.lines += 1
        count = f"{self.done:g}" if self.total is None else f"{self.done:g}/{self.total:g}"
        parts = [f"{self.description}: {count} {self.unit}", _elapsed(now - self.started)]
        if self.postfix:
            parts.append(self.postfix)
        if last:
            parts.append("done")
        print(", ".join(parts), file=self.stream, flush=True)


def progress_bar(enabled: bool, description: str, total, unit: str = "it"):
    """Progress for one long run when `enabled`: the notebook's widget in Jupyter, tqdm's text
    bar when stderr is a terminal, a LogProgress otherwise; a NoProgress when not `enabled`."""
    if not enabled:
        return NoProgress()
    if in_notebook() and _has_widgets():
        from tqdm.notebook import tqdm

        return tqdm(total=total, desc=description, leave=False, unit=unit)
    if not _is_terminal(sys.stderr) and not in_notebook():
        return LogProgress(description, total, unit)
    from tqdm import tqdm

    return tqdm(
        total=total, desc=description, file=sys.stderr, leave=False, unit=unit, dynamic_ncols=True
    )


def in_notebook() -> bool:
    """Whether this process is a Jupyter (IPython) kernel."""
    shell = sys.modules.get("IPython")
    if shell is None:
        return False
    ipython = shell.get_ipython()
    return ipython is not None and "IPKernelApp" in getattr(ipython, "config", {})


def wants_progress() -> bool:
    """The default of an API call's `progress=None`: on in a terminal or a notebook (a script
    whose stderr is a log asks for it with progress=True)."""
    return _is_terminal(sys.stderr) or in_notebook()


def close_bars() -> None:
    """Closes every tqdm bar still open (an interrupted run's), so the next line starts clean."""
    tqdm = sys.modules.get("tqdm")
    if tqdm is None:
        return
    for bar in list(getattr(tqdm.tqdm, "_instances", ())):
        bar.close()


def _is_terminal(stream) -> bool:
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def _elapsed(seconds: float) -> str:
    minutes, seconds = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{seconds:02d}" if hours else f"{minutes}:{seconds:02d}"


def _has_widgets() -> bool:
    try:
        import ipywidgets  # noqa: F401
    except ImportError:
        return False
    return True
