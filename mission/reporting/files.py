"""Writing the files a user asks for: whole or not at all.

`write_json_atomic` writes a JSON file so that a reader never sees half of it: the data go to a
temporary file in the same folder, which then replaces the target in one `os.replace`. A run that is
interrupted leaves either the previous file or the new one, never a truncated one. A path that
cannot be written raises `mission.errors.OutputError`, one line naming the path and the reason.
A symbolic link is written through (its target is replaced); a path that exists and is no
regular file (a FIFO, a device), or that is a loop of symbolic links, is refused, as an output that is also an input or another output
of the same command is (`ensure_distinct`).
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

from mission.errors import OutputError


def ensure_writable(path: str | Path) -> Path:
    """Checks, before any long computation, that `path` can be written; creates its folder.

    Returns:
        The path, as a Path.

    Raises:
        OutputError: the folder cannot be created or written, or the path is a folder.
    """
    path = Path(path)
    refuse_link_loop(path)
    if path.is_dir():
        raise OutputError(f"{path}: is a folder, expected a file path")
    _check_regular(path)
    folder = _through_link(path).parent
    existing = next(p for p in (folder, *folder.parents) if p.exists() or p == p.parent)
    if existing.exists() and not existing.is_dir():
        raise OutputError(f"{path}: cannot write there ({existing} is a file, not a folder)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise OutputError(f"{path}: cannot write there ({error.strerror or error})") from None
    return path


def ensure_distinct(outputs: dict[str, str | Path | None], inputs: dict | None = None) -> None:
    """Refuses two outputs of one command that are the same file, or an output that is one of
    its inputs (`{flag: path}`, None for a flag not given), before anything runs.

    Raises:
        OutputError: naming both flags and the file, or the flag and a path that is a loop of
            symbolic links.
    """
    inputs = {flag: path for flag, path in (inputs or {}).items() if path is not None}
    seen = {Path(path).resolve(): flag for flag, path in inputs.items()}  # inputs may coincide
    for flag, path in outputs.items():
        if path is None:
            continue
        try:
            refuse_link_loop(path)
        except OutputError as error:
            raise OutputError(f"{flag} {error}") from None
        resolved = Path(path).resolve()
        if resolved in seen:
            role = "an input of this command" if seen[resolved] in inputs else "written"
            raise OutputError(
                f"{flag} {path}: the same file as {seen[resolved]} ({role}); give another path"
            )
        seen[resolved] = flag


def convergence_path(plot_path) -> Path:
    """Where `mission plan --plot out/plan.png` writes the convergence figure: out/plan_convergence.png."""
    path = Path(plot_path)
    return path.with_name(f"{path.stem}_convergence{path.suffix}")


def refuse_link_loop(path: str | Path) -> None:
    """OutputError, one line naming the path, when it leads into a loop of symbolic links
    (a -> b -> a): no write can follow one, Path.resolve raises RuntimeError on it (before
    Python 3.13) and os.path.realpath stops inside it, so that the link would be replaced."""
    try:
        os.stat(path)
    except OSError as error:
        if error.errno == errno.ELOOP:
            raise OutputError(f"{path}: cannot write ({error.strerror})") from None
    # any other error (no such file yet) is the writing checks' to name


def _through_link(path: Path) -> Path:
    """The file a path names: a symbolic link's target (written in its place), else the path."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _check_regular(path: Path, *, follow_links: bool = True) -> None:
    target = _through_link(path) if follow_links else path
    if target.is_symlink():  # not followed: the link itself is replaced
        return
    if target.is_dir():
        raise OutputError(f"{path}: is a folder, not a file")
    if target.exists() and not target.is_file():
        raise OutputError(f"{path}: exists and is not a regular file (a FIFO or device?)")


def write_json_atomic(path: str | Path, data, *, indent: int | None = 2) -> Path:
    """Writes `data` as JSON to `path` atomically, creating the folder.

    NumPy arrays and scalars become lists and numbers; non-finite floats (NaN, inf) become null,
    so the file is strict JSON. Mappings are indented by `indent`; a list of numbers or strings
    stays on one line (a knot's [x, y, theta]), so trajectories remain readable.

    Returns:
        The path written, as a Path.

    Raises:
        OutputError: the file cannot be written (the message names the path and the reason).
    """
    return write_text_atomic(path, dumps(to_json_ready(data), indent=indent) + "\n")


NEEDS_TEX = frozenset({"pgf"})  # matplotlib writes it only through a LaTeX installation


def figure_format(path: str | Path, canvas=None) -> str:
    """The figure format that `path`'s suffix names (png, pdf, svg, jpg, ...: what matplotlib
    writes, on `canvas` when given, without LaTeX).

    Raises:
        OutputError: a name without a suffix, or with one matplotlib writes no figure as.
    """
    if canvas is None:
        from matplotlib.backend_bases import FigureCanvasBase as canvas
    supported = sorted(set(canvas.get_supported_filetypes()) - NEEDS_TEX)
    kind = Path(path).suffix.lstrip(".").lower()
    if kind not in supported:
        raise OutputError(
            f"{path}: name a figure file by its format's suffix (.png, .pdf, .svg, or another "
            f"of {', '.join(supported)})"
        )
    return kind


def check_recording_name(path: str | Path) -> None:
    """A Meshcat recording (standalone HTML) is named .html or .htm (OutputError otherwise: a
    page named .txt would open as text)."""
    if Path(path).suffix.lower() not in (".html", ".htm"):
        raise OutputError(f"{path}: a Meshcat recording is an HTML page; name it .html")


def save_figure_atomic(fig, path: str | Path, *, dpi: int = 110) -> Path:
    """Saves a matplotlib figure to `path` atomically, in the format its suffix names (OutputError
    for a name without one or of no figure format), and closes the figure if pyplot holds it (a
    `matplotlib.figure.Figure` made without pyplot needs no closing); returns the path."""
    try:
        kind = figure_format(path, fig.canvas)
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=dpi, format=kind)
    finally:
        pyplot = sys.modules.get("matplotlib.pyplot")  # imported by whoever made a pyplot figure
        if pyplot is not None and pyplot.fignum_exists(getattr(fig, "number", -1)):
            pyplot.close(fig)
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Writes `text` to `path` atomically (see `atomic_path`); returns the path."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return Path(path)


def temporary_name_pattern(name_pattern: str, suffix: str) -> str:
    """A regular expression of the temporary names `atomic_path` gives files whose names match
    `name_pattern` (a regular expression) and end in `suffix`: ".<name>.<random><suffix>"."""
    return rf"\.{name_pattern}\..+{re.escape(suffix)}"


@contextlib.contextmanager
def atomic_path(path: str | Path, *, follow_links: bool = True):
    """A temporary path next to `path` to write to; on success it replaces `path` in one
    os.replace (fsynced, usual permissions), on any error it is removed and `path` is untouched.
    A symbolic link at `path` is written through (a user's output names the file the link
    names), or, with follow_links=False (a cache's own files), replaced by the file.

    Raises:
        OutputError: the folder or file cannot be written (naming the path and the reason).
    """
    if follow_links:
        refuse_link_loop(path)
    path = _through_link(Path(path)) if follow_links else Path(path)
    _check_regular(path, follow_links=follow_links)
    temporary = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # the names temporary_name_pattern describes
        handle, name = tempfile.mkstemp(
            dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix
        )
        os.close(handle)
        temporary = Path(name)
        yield temporary
        with open(temporary, "rb+") as written:
            os.fsync(written.fileno())
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
        temporary = None
    except OSError as error:
        raise OutputError(f"{path}: cannot write ({error.strerror or error})") from None
    finally:
        if temporary is not None:
            temporary.unlink(missing_ok=True)


def to_json_ready(value):
    """Plain JSON data from nested dicts, lists, tuples, NumPy arrays and scalars."""
    if isinstance(value, dict):
        return {str(key): to_json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json_ready(item) for item in value]
    if isinstance(value, np.ndarray):
        return to_json_ready(value.tolist())
    if isinstance(value, np.generic):
        return to_json_ready(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value, *, indent: int | None = 2, level: int = 0) -> str:
    """JSON text of plain data, indented, with lists of scalars on one line."""
    if indent is None or not isinstance(value, (dict, list)) or _is_flat(value):
        return json.dumps(value, allow_nan=False, separators=(", ", ": "))
    inner, outer = " " * (indent * (level + 1)), " " * (indent * level)
    if isinstance(value, dict):
        items = [
            f"{inner}{json.dumps(key)}: {dumps(item, indent=indent, level=level + 1)}"
            for key, item in value.items()
        ]
        return "{\n" + ",\n".join(items) + f"\n{outer}}}" if items else "{}"
    items = [f"{inner}{dumps(item, indent=indent, level=level + 1)}" for item in value]
    return "[\n" + ",\n".join(items) + f"\n{outer}]"


def _is_flat(value) -> bool:
    if isinstance(value, dict):
        return not value
    return all(not isinstance(item, (dict, list)) for item in value)


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current
