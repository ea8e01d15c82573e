"""Output whose reader may leave: `mission plan ... | head -1` must still write its report.

Python ignores SIGPIPE, so a print after the reader of a pipe has gone raises BrokenPipeError
wherever it happens: in the middle of a command, before the files it was asked for are written.
Within `readers_may_leave()` the standard streams take that as the reader's choice instead: from
the first write that finds the pipe closed, the stream's descriptor points at /dev/null, so the
rest of the output (and the interpreter's last flush) is dropped and the command carries on to
its end, files and exit status included. A character the stream's encoding cannot show (a
scenario named in Greek, PYTHONIOENCODING=ascii) is written escaped, not raised.
"""

from __future__ import annotations

import contextlib
import os
import sys


class ReaderMayLeave:
    """A text stream (sys.stdout, sys.stderr) whose writes after a closed pipe are dropped."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._drop_the_rest()
            return len(text)
        except UnicodeEncodeError:  # PYTHONIOENCODING=ascii and a task named in Greek: escaped
            encoding = self._stream.encoding
            return self.write(text.encode(encoding, "backslashreplace").decode(encoding))

    def writelines(self, lines) -> None:
        for line in lines:
            self.write(line)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._drop_the_rest()

    def __getattr__(self, name):  # isatty, fileno, encoding, ...: the stream's own
        return getattr(self._stream, name)

    def _drop_the_rest(self) -> None:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, self._stream.fileno())
        finally:
            os.close(devnull)
        with contextlib.suppress(BrokenPipeError):  # what was buffered goes to /dev/null now
            self._stream.flush()


@contextlib.contextmanager
def readers_may_leave():
    """sys.stdout and sys.stderr as `ReaderMayLeave` streams within the block (streams without a
    descriptor, such as pytest's captures, are left as they are)."""
    saved = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = (_wrapped(stream) for stream in saved)
    try:
        yield
    finally:
        sys.stdout, sys.stderr = saved


def _wrapped(stream):
    try:
        stream.fileno()
    except (AttributeError, OSError, ValueError):  # io.UnsupportedOperation is an OSError
        return stream
    return ReaderMayLeave(stream)
