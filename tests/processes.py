"""A `mission` command running in a subprocess, as a user runs it in a terminal: its output read
as it comes, signals sent to it (or to its whole process group, as Ctrl-C does), and the
processes it started found through /proc (shared by the interrupt and store tests)."""

from __future__ import annotations

import fcntl
import os
import pty
import signal
import struct
import subprocess
import sys
import tempfile
import termios
import threading
import time
from pathlib import Path

from tests.cli_helpers import ROOT

POLL = 0.05  # s between checks of a condition


class Running:
    """`python -m mission ARGS` (or `python SCRIPT ARGS`) started in `cwd`, in its own session (a
    process group of its own, as a terminal's foreground job). With `tty_stderr` its stderr is a
    pseudo-terminal, so that it draws its progress bars. Its temporary files go to a folder of
    its own, `tmpdir` (TMPDIR, beside `cwd`), so that what it leaves there can be seen."""

    def __init__(self, *args: str, cwd: Path, tty_stderr: bool = False, script: Path | None = None):
        path = [str(ROOT), os.environ.get("PYTHONPATH", "")]
        self.tmpdir = Path(tempfile.mkdtemp(prefix=f"{cwd.name}-tmpdir-", dir=cwd.parent))
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in path if p)}
        env["TMPDIR"] = str(self.tmpdir)
        self._tty = None
        stderr = subprocess.PIPE
        if tty_stderr:
            self._tty, stderr = pty.openpty()
            size = struct.pack("HHHH", 24, 100, 0, 0)  # rows, columns: tqdm draws nothing in 0
            fcntl.ioctl(stderr, termios.TIOCSWINSZ, size)
        self.process = subprocess.Popen(
            [sys.executable, *([str(script)] if script else ["-m", "mission"]), *args],
            cwd=cwd,
            env=env,
            stdout=subprocess.PIPE,
            stderr=stderr,
            start_new_session=True,
        )
        if tty_stderr:
            os.close(stderr)
        self.out: list[bytes] = []
        self.err: list[bytes] = []
        self._readers = [
            _reader(lambda: os.read(self.process.stdout.fileno(), 4096), self.out),
            _reader(self._read_err, self.err),
        ]

    def _read_err(self) -> bytes:
        try:
            return os.read(
                self._tty if self._tty is not None else self.process.stderr.fileno(), 4096
            )
        except OSError:  # the pseudo-terminal's other end closed
            return b""

    @property
    def stdout(self) -> str:
        return b"".join(self.out).decode()

    @property
    def stderr(self) -> str:
        return b"".join(self.err).decode()

    def wait_for(self, condition, what: str, timeout: float = 240) -> None:
        """Polls `condition()` until true; fails (killing the process) after `timeout` s or when
        the process ends first."""
        deadline = time.monotonic() + timeout
        while not condition():
            if self.process.poll() is not None:
                raise AssertionError(
                    f"the command ended (status {self.process.returncode}) before {what}:\n"
                    f"{self.stdout}\n{self.stderr}"
                )
            if time.monotonic() > deadline:
                self.process.kill()
                raise AssertionError(f"no {what} within {timeout} s")
            time.sleep(POLL)

    def interrupt(self, signum: int, *, group: bool) -> None:
        """Sends `signum` to the command, or to its whole process group (as Ctrl-C in a terminal)."""
        if group:
            os.killpg(self.process.pid, signum)
        else:
            self.process.send_signal(signum)

    def finish(self, timeout: float = 60) -> int:
        """Waits for the command to end; returns its exit status."""
        try:
            status = self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            raise AssertionError(f"the command did not end within {timeout} s") from None
        for reader in self._readers:
            reader.join(5)
        if self._tty is not None:
            os.close(self._tty)
        return status


def _reader(read, chunks: list[bytes]) -> threading.Thread:
    def run():
        while chunk := read():
            chunks.append(chunk)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def descendants(pid: int) -> set[int]:
    """The processes `pid` started, and theirs, that are alive now (from /proc)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if fields[0] != "Z":  # zombies have exited
            parents[int(stat.parent.name)] = int(fields[1])
    found, todo = set(), [pid]
    while todo:
        parent = todo.pop()
        for child, its_parent in parents.items():
            if its_parent == parent and child not in found:
                found.add(child)
                todo.append(child)
    return found


def alive(pids) -> list[int]:
    """Those of `pids` that still run (not exited, not zombies)."""
    running = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state != "Z":
            running.append(pid)
    return running


def in_session(session: int) -> list[int]:
    """The live processes of a session (a command started by Running leads its own: every
    process it starts stays in it, even once orphaned)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if fields[0] != "Z" and int(fields[3]) == session:
            members.append(int(stat.parent.name))
    return members
