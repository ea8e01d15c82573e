"""The repository's own references hold: every file path that the README, the docs, the
docstrings, comments and notebooks name exists, and every `docs/method.md` section they cite is a
heading of it. Moving a module or renumbering a section without its references fails here.

Nothing is imported: the files are read as text.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("mission", "diagrams", "benchmarks", "tests", "notebooks", "docs", "sdf_models")
SUFFIXES = {".py", ".md", ".yaml", ".ipynb", ".sdf", ".urdf", ".xml", ".toml"}
# The shipped models' bytes are part of every stored leg's key (mission/legs/store.py,
# `model_sha256`): a comment fixed there would make every user's stored legs solve again. Their
# comments are read, not enforced.
MODEL_FILES = {".sdf", ".urdf"}

PATH = re.compile(
    r"\b((?:mission|diagrams|tests|benchmarks|notebooks|sdf_models|docs)/[A-Za-z0-9_./-]*"
    r"[A-Za-z0-9_]\.(?:py|md|yaml|sdf|urdf|ipynb|xml))\b"
)
# "docs/method.md, section 14.3", "docs/method.md sections 4.4 and 5.6", "(docs/method.md 5.6)"
SECTION = re.compile(
    r"docs/method\.md,?\s+(?:sections?\s+)?(\d+(?:\.\d+)?)(?:\s+and\s+(\d+(?:\.\d+)?))?"
)


def text_files() -> list[Path]:
    files = [ROOT / "README.md", ROOT / "Makefile", ROOT / "pyproject.toml"]
    for folder in FOLDERS:
        files += sorted(p for p in (ROOT / folder).rglob("*") if p.suffix in SUFFIXES)
    return [p for p in files if p.is_file() and "__pycache__" not in p.parts]


def method_sections() -> set[str]:
    """The numbers of docs/method.md's headings: "7" of "## 7. ...", "14.3" of "### 14.3 ..."."""
    headings = re.findall(
        r"^#{2,3} (\d+(?:\.\d+)?)\.? ", (ROOT / "docs/method.md").read_text(), re.M
    )
    return set(headings)


def test_every_path_named_exists():
    missing = []
    for path in text_files():
        if path.suffix in MODEL_FILES:
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for name in PATH.findall(line):
                if not (ROOT / name).exists():
                    missing.append(f"{path.relative_to(ROOT)}:{number}: {name}")
    assert not missing, "\n".join(missing)


def test_every_method_section_cited_is_a_heading():
    sections, missing = method_sections(), []
    assert {"2", "4.4", "5.6", "14.5"} <= sections  # the reader found the headings
    for path in text_files():
        text = " ".join(path.read_text(encoding="utf-8").split())  # citations broken over lines
        for match in SECTION.finditer(text):
            for number in filter(None, match.groups()):
                if number not in sections:
                    missing.append(f"{path.relative_to(ROOT)}: docs/method.md {number}")
    assert not missing, "\n".join(missing)
