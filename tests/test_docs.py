"""The repository's own references hold: every file path that the README, the docs, the
docstrings, comments and notebooks name exists, and every section of `docs/method.md` they cite
(by number, list or range, or by a README link's anchor) is one of its headings, as are the
sections `docs/method.md` cites itself. Moving a module or renumbering a section without its
references fails here.

Nothing is imported: the repository's files are read as text (dot-folders, such as a notebook's
checkpoints, are not the repository's).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("mission", "diagrams", "benchmarks", "tests", "notebooks", "docs", "sdf_models")
SUFFIXES = {".py", ".md", ".yaml", ".ipynb", ".sdf", ".urdf", ".xml", ".toml"}
PATH = re.compile(
    r"\b((?:mission|diagrams|tests|benchmarks|notebooks|sdf_models|docs)/[A-Za-z0-9_./-]*"
    r"[A-Za-z0-9_]\.(?:py|md|yaml|sdf|urdf|ipynb|xml))\b"
)
NUMBER = r"\d+(?:\.\d+)?"
NUMBERS = rf"{NUMBER}(?:(?:\s*,\s*|\s+and\s+|\s*-\s*){NUMBER})*"
# "docs/method.md, section 14.3", "`docs/method.md` sections 2, 10.3 and 14.1", "(method.md 5.6)"
CITATION = re.compile(rf"\bmethod\.md`?,?\s+(?:sections?\s+)?({NUMBERS})")
# inside docs/method.md: "section 13.4", "sections 4.4 and 5.6" (not a book's: "Williams 2006,
# section 2.7")
OWN_CITATION = re.compile(rf"(?<!\d\d\d\d, )\bsections?\s+({NUMBERS})")
ANCHOR = re.compile(r"docs/method\.md#([a-z0-9_-]+)")


def text_files() -> list[Path]:
    files = [ROOT / "README.md", ROOT / "Makefile", ROOT / "pyproject.toml"]
    for folder in FOLDERS:
        files += sorted(p for p in (ROOT / folder).rglob("*") if p.suffix in SUFFIXES)
    return [
        p
        for p in files
        if p.is_file()
        and not any(part.startswith(".") for part in p.relative_to(ROOT).parts)
        and "__pycache__" not in p.parts
    ]


def headings() -> list[tuple[str, str]]:
    """(number, title) of docs/method.md's numbered headings: ("14.3", "Warm starts (...)")."""
    text = (ROOT / "docs/method.md").read_text(encoding="utf-8")
    return re.findall(rf"^#{{2,3}} ({NUMBER})\.? (.+)$", text, re.M)


def anchor(number: str, title: str) -> str:
    """A heading's anchor as GitHub makes it: lower case, punctuation dropped, spaces -> '-'."""
    text = f"{number} {title}".lower()
    return re.sub(r"[^a-z0-9 _-]", "", text).replace(" ", "-")


def cited(numbers: str) -> list[str]:
    """The section numbers of "2, 10.3 and 14.1" or "4-5", the range's ends."""
    return re.findall(NUMBER, numbers)


def test_the_readme_says_when_the_convergence_figure_is_written():
    """`mission plan --plot` writes X_convergence only when the evolution runs (mission/cli/plan.py)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    sentences = re.split(r"(?<=\.)\s+", readme)
    (sentence,) = [s for s in sentences if re.search(r"_convergence\.png`", s)]
    assert "evolution" in sentence, sentence


def test_every_path_named_exists():
    missing = []
    for path in text_files():
        name_of_file = str(path.relative_to(ROOT))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for name in PATH.findall(line):
                if not (ROOT / name).exists():
                    missing.append(f"{name_of_file}:{number}: {name}")
    assert not missing, "\n".join(missing)


def test_every_method_section_cited_is_a_heading():
    sections, missing = {number for number, _ in headings()}, []
    assert {"2", "4.4", "5.6", "14.5"} <= sections  # the reader found the headings
    method = ROOT / "docs/method.md"
    for path in text_files():
        text = " ".join(path.read_text(encoding="utf-8").split())  # citations broken over lines
        found = [m.group(1) for m in CITATION.finditer(text)]
        if path == method:
            found += [m.group(1) for m in OWN_CITATION.finditer(text)]
        for numbers in found:
            missing += [
                f"{path.relative_to(ROOT)}: section {n}"
                for n in cited(numbers)
                if n not in sections
            ]
    assert not missing, "\n".join(missing)


def test_every_link_into_the_method_has_its_heading():
    anchors = {anchor(number, title) for number, title in headings()}
    assert "44-the-learned-leg-model-plannerestimate-learned" in anchors  # GitHub's form
    missing = []
    for path in text_files():
        for name in ANCHOR.findall(path.read_text(encoding="utf-8")):
            if name not in anchors:
                missing.append(f"{path.relative_to(ROOT)}: #{name}")
    assert not missing, "\n".join(missing)
