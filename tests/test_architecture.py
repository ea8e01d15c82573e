"""The package's dependencies point one way (STYLE.md, Layout): no import circle among the
project's modules, the vehicles never import the leg solver, the library never imports the CLI,
and `mission` never imports `diagrams` outside its CLI.

Every module of `mission/` and `diagrams/` is parsed with `ast` (nothing is imported). Every
import counts, at module level or inside a function, a method or an `if`/`try`:
- `import a.b.c` is a dependency on `a.b.c`;
- `from pkg import name` is a dependency on `pkg`, and on `pkg.name` when that is a module;
  relative imports are resolved against the importing module's package;
- a package's `lazy_exports(__name__, {name: "module", ...})` table is a dependency on each module
  it hands out, except the package's own submodules (those are its API, imported on first use).
A module importing itself (`from . import x` in a package's `__init__`) is not an edge.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mission", "diagrams")


@dataclass(frozen=True)
class Import:
    importer: str  # module name
    target: str  # dotted name imported
    line: int

    def __str__(self) -> str:
        return f"{self.importer} -> {self.target} (line {self.line})"


# --- the import graph ----------------------------------------------------------------------


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules(root: Path = ROOT, packages: Iterable[str] = PACKAGES) -> dict[str, Path]:
    """{module name: file} of every module of `packages` under `root`."""
    modules = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            modules[module_name(path, root)] = path
    return modules


def imports_of(
    module: str, source: str, modules: Iterable[str], *, is_package: bool
) -> list[Import]:
    """Every dependency `module` declares in `source` (see the module docstring)."""
    modules = set(modules)
    package = module if is_package else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [Import(module, alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: up level - 1 packages from this module's package
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(anchor + ([node.module] if node.module else []))
            found.append(Import(module, base, node.lineno))
            for alias in node.names:
                if f"{base}.{alias.name}" in modules:
                    found.append(Import(module, f"{base}.{alias.name}", node.lineno))
        elif (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", getattr(node.func, "attr", None)) == "lazy_exports"
            and len(node.args) >= 2
            and isinstance(node.args[1], ast.Dict)
        ):
            for value in node.args[1].values:
                target = value.value if isinstance(value, ast.Constant) else None
                if isinstance(target, str) and not target.startswith(module + "."):
                    found.append(Import(module, target, node.lineno))
    return [i for i in found if i.target != module]


def project_imports(root: Path = ROOT) -> tuple[dict[str, Path], list[Import]]:
    modules = project_modules(root)
    found = []
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        found += imports_of(name, path.read_text(), modules, is_package=is_package)
    return modules, found


def import_graph(modules: Iterable[str], found: Iterable[Import]) -> dict[str, set[str]]:
    """Edges between project modules only (pydrake, numpy, ... are leaves outside the graph)."""
    graph = {name: set() for name in modules}
    for edge in found:
        if edge.target in graph:
            graph[edge.importer].add(edge.target)
    return graph


def find_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle [a, b, ..., a] per strongly connected component with a cycle (Tarjan's
    algorithm, iterative), in a deterministic order."""
    index, low, on_stack, stack, components = {}, {}, set(), [], []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    components.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = counter
                counter += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph.get(child, ())))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    circles = []
    for component in sorted(components):
        first = component[0]
        if len(component) == 1 and first not in graph.get(first, ()):
            continue
        circles.append(_circle_through(graph, first, set(component)))
    return circles


def _circle_through(graph, first: str, members: set[str]) -> list[str]:
    """A shortest path first -> ... -> first inside the component (breadth first)."""
    parents, frontier = {}, [first]
    while frontier:
        following = []
        for node in frontier:
            for child in sorted(graph[node] & members):
                if child == first:
                    path = [node]
                    while path[-1] != first:
                        path.append(parents[path[-1]])
                    return [*reversed(path), first]
                if child not in parents:
                    parents[child] = node
                    following.append(child)
        frontier = following
    raise AssertionError(f"no circle through {first}")


# --- the detector on synthetic graphs and sources ----------------------------------------------


def test_circle_detector_on_small_graphs():
    assert find_circles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    assert find_circles({"a": {"b", "c"}, "b": {"d"}, "c": {"d"}, "d": set()}) == []  # a diamond
    assert find_circles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]
    assert find_circles({"a": {"a"}}) == [["a", "a"]]
    two = find_circles(
        {"a": {"b"}, "b": {"a", "c"}, "c": {"d"}, "d": {"e"}, "e": {"c", "f"}, "f": set()}
    )
    assert two == [["a", "b", "a"], ["c", "d", "e", "c"]]
    # a long chain into a circle: the circle, not the chain
    chain = {str(i): {str(i + 1)} for i in range(50)}
    chain["50"] = {"40"}
    assert find_circles(chain) == [[str(i) for i in range(40, 51)] + ["40"]]


def test_every_kind_of_import_is_a_dependency():
    source = """
import os
import pkg.alpha
from pkg import beta, CONSTANT
from pkg.gamma import thing
from . import delta
from .epsilon import other

def later():
    from pkg.zeta import function
    import pkg.eta

class Shell:
    def method(self):
        try:
            from pkg import theta
        except ImportError:
            pass

__getattr__, __dir__, __all__ = lazy_exports(
    __name__, {"A": "pkg.iota", "B": "pkg.sub.own_submodule"}
)
"""
    modules = ["pkg", "pkg.sub", "pkg.sub.delta", "pkg.sub.epsilon", "pkg.sub.own_submodule"]
    modules += [f"pkg.{name}" for name in ("alpha", "beta", "gamma", "zeta", "eta", "theta")]
    found = imports_of("pkg.sub", source, modules, is_package=True)
    assert {i.target for i in found} == {
        "os",
        "pkg.alpha",
        "pkg",  # from pkg import ...
        "pkg.beta",  # ... beta, a module (CONSTANT is not)
        "pkg.gamma",
        "pkg.sub.delta",  # from . import delta, in the package pkg.sub (pkg.sub itself: no edge)
        "pkg.sub.epsilon",
        "pkg.zeta",  # inside a function
        "pkg.eta",
        "pkg.theta",  # inside a method, inside try
        "pkg.iota",  # lazily exported from outside the package (its own submodule is not)
    }
    assert [i.line for i in found if i.target == "pkg.zeta"] == [10]
    # in a plain module, relative imports start from its package
    relative = "from . import delta\nfrom .. import beta\n"
    plain = imports_of("pkg.sub.mod", relative, modules, is_package=False)
    assert {i.target for i in plain} == {"pkg.sub", "pkg.sub.delta", "pkg", "pkg.beta"}


def test_the_tree_is_parsed():
    modules, found = project_imports()
    assert {
        "mission.legs.solver",
        "mission.vehicles.planar",
        "diagrams",
        "mission.cli.main",
    } <= set(modules)
    assert len(modules) > 60 and len(found) > 200
    graph = import_graph(modules, found)
    assert "mission.legs.transcriptions" in graph["mission.legs.solver"]
    assert "mission.vehicles.registry" in graph["mission.legs.solver"]


# --- the rules on the project ------------------------------------------------------------------


def test_no_import_circle_among_the_project_modules():
    modules, found = project_imports()
    circles = find_circles(import_graph(modules, found))
    assert not circles, "import circles:\n" + "\n".join(" -> ".join(c) for c in circles)


def inside(name: str, *prefixes: str) -> bool:
    """`name` is one of the packages or modules `prefixes` or inside one of them."""
    return any(name == prefix or name.startswith(prefix + ".") for prefix in prefixes)


def library(name: str) -> bool:
    """mission outside its CLI, and diagrams. `mission.__main__` (what `python -m mission` runs,
    imported by nothing) is the command line's entry point, so it belongs to the CLI."""
    return inside(name, *PACKAGES) and not inside(name, "mission.cli", "mission.__main__")


RULES = [
    pytest.param(
        lambda name: inside(name, "mission.vehicles"),
        "mission.legs",
        id="the vehicles never import the leg solver",
    ),
    pytest.param(library, "mission.cli", id="the library never imports the CLI"),
    pytest.param(
        lambda name: library(name) and inside(name, "mission"),
        "diagrams",
        id="mission imports diagrams only from its CLI",
    ),
]


@pytest.mark.parametrize("importers, forbidden", RULES)
def test_dependency_rule(importers, forbidden):
    _, found = project_imports()
    broken = [str(i) for i in found if importers(i.importer) and inside(i.target, forbidden)]
    assert not broken, f"imports of {forbidden}:\n" + "\n".join(broken)


def test_dependency_rules_see_function_level_imports():
    """The rules are not vacuous: each would catch an import of its forbidden package."""
    modules = project_modules()
    cases = [
        ("mission.vehicles.planar", "mission.legs.solver"),
        ("diagrams.builder", "mission.cli.common"),
        ("mission.planning.planner", "diagrams.scene"),
    ]
    for (importer, target), rule in zip(cases, RULES):
        importers, forbidden = rule.values
        source = f"def f():\n    from {target} import something\n"
        found = imports_of(importer, source, modules, is_package=False)
        assert any(importers(i.importer) and inside(i.target, forbidden) for i in found)
    assert not library("mission.cli.plan") and not library("mission.__main__")
    assert library("mission.execution.campaign") and library("diagrams.simulate")


def test_the_command_line_parses_its_arguments_without_pydrake():
    """docs/architecture.md: `import mission` and the command line's argument parsing load no
    pydrake (a mistyped flag fails at once; pydrake takes about a second to import)."""
    import subprocess
    import sys

    code = (
        "import sys, mission\n"
        "from mission.cli.main import build_parser\n"
        "build_parser().parse_args(['plan', '--method', 'evolution', '--workers', '2'])\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pydrake'))\n"
    )
    completed = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert completed.stdout.strip() == "[]", completed.stdout


def test_the_entry_points_module_runs_as_a_script():
    """`python -m mission.cli.main`, the module pyproject's entry point names, runs the command."""
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "mission.cli.main", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0 and result.stdout.startswith("usage: mission ")
