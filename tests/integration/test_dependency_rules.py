"""The dependency rules of the design card, checked statically on the source.

Every ``.py`` file of every project package is parsed with ``ast`` (nothing is imported). Every
import statement counts: at module level, inside functions and under ``if TYPE_CHECKING:``. Each
import is mapped to its module and top-level project package (relative imports resolved), and

(a) every package-to-package edge must be an arrow of ``ALLOWED``;
(b) the package graph has no cycle;
(c) no package has a cycle of module-level imports between its own modules (an import inside a
    function, of a module of the same package, does not count here).

Each failure names the importing file, its line and the imported module. The scan sees import
statements only, so an import by computed name (``importlib.import_module``, ``__import__``) in
a package is a failure too; with none, importing the packages at run time would add nothing.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import pytest
from smacal_testing import REPO

# The allowed arrows: importer -> the project packages it may import (README.md, "Layout").
ALLOWED: Mapping[str, frozenset[str]] = {
    "models": frozenset(),
    "vision": frozenset(),
    "ingest": frozenset({"vision"}),
    "reports": frozenset(),
    "calib": frozenset({"models", "ingest", "vision", "reports"}),
}
PACKAGES = tuple(sorted(ALLOWED))


@dataclass(frozen=True)
class Import:
    """One imported project module, where it is imported, and whether at module level."""

    file: Path  # relative to the scanned root, e.g. calib/cli.py
    line: int
    module: str  # dotted name of the imported module (the most specific one that exists)
    module_level: bool  # False inside a function

    @property
    def importer(self) -> str:
        return _module_name(self.file)

    @property
    def edge(self) -> tuple[str, str]:
        return self.file.parts[0], self.module.split(".")[0]

    def __str__(self) -> str:
        return f"{self.file.as_posix()}:{self.line} imports {self.module}"


def _module_name(file: Path) -> str:
    parts = file.with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(root: Path, dotted: str) -> bool:
    path = root.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _targets(root: Path, file: Path, node: ast.Import | ast.ImportFrom) -> Iterator[str]:
    """The dotted modules ``node`` imports (of any top level; the caller keeps the project's)."""
    if isinstance(node, ast.Import):
        yield from (alias.name for alias in node.names)
        return
    base = node.module or ""
    if node.level:  # relative: from the importing file's package, up level - 1 packages
        package = _module_name(file).split(".")
        if file.name != "__init__.py":
            package = package[:-1]
        package = package[: len(package) - (node.level - 1)]
        base = ".".join([*package, *([base] if base else [])])
    for alias in node.names:
        submodule = f"{base}.{alias.name}" if base else alias.name
        # ``from package import name`` imports the module package.name when there is one
        yield submodule if alias.name != "*" and _is_module(root, submodule) else base


class _Imports(ast.NodeVisitor):
    """Every import of one file, noting whether it runs when the module is imported."""

    def __init__(self, root: Path, file: Path) -> None:
        self.root, self.file = root, file
        self.found: list[Import] = []
        self.computed: list[str] = []  # imports by computed name
        self._depth = 0  # enclosing functions

    def _function(self, node: ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda) -> None:
        self._depth += 1
        self.generic_visit(node)
        self._depth -= 1

    visit_FunctionDef = visit_AsyncFunctionDef = visit_Lambda = _function

    def _import(self, node: ast.Import | ast.ImportFrom) -> None:
        for module in dict.fromkeys(_targets(self.root, self.file, node)):
            if module.split(".")[0] in PACKAGES:
                self.found.append(Import(self.file, node.lineno, module, self._depth == 0))

    visit_Import = visit_ImportFrom = _import

    def visit_Call(self, node: ast.Call) -> None:
        name = ast.unparse(node.func)
        if name in {"__import__", "import_module", "importlib.import_module"}:
            self.computed.append(f"{self.file.as_posix()}:{node.lineno} calls {name}")
        self.generic_visit(node)


def _scan(root: Path) -> list[_Imports]:
    visitors = []
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            visitor = _Imports(root, path.relative_to(root))
            visitor.visit(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
            visitors.append(visitor)
    return visitors


def project_imports(root: Path) -> list[Import]:
    """Every import of a project module by a file of a project package below ``root``."""
    return [imp for visitor in _scan(root) for imp in visitor.found]


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """One cycle [a, b, ..., a] in each strongly connected part of ``graph`` that has one."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    parts: list[set[str]] = []

    def connect(node: str) -> None:  # Tarjan's algorithm
        index[node] = low[node] = len(index)
        stack.append(node)
        for successor in sorted(graph.get(node, ())):
            if successor not in index:
                connect(successor)
                low[node] = min(low[node], low[successor])
            elif successor in stack:
                low[node] = min(low[node], index[successor])
        if low[node] == index[node]:
            part = set()
            while True:
                member = stack.pop()
                part.add(member)
                if member == node:
                    break
            if len(part) > 1 or node in graph.get(node, ()):
                parts.append(part)

    for node in sorted(graph):
        if node not in index:
            connect(node)
    return [_cycle_in(graph, part) for part in sorted(parts, key=min)]


def _cycle_in(graph: Mapping[str, set[str]], part: set[str]) -> list[str]:
    """A shortest cycle through the first node of a strongly connected ``part``."""
    start = min(part)
    previous: dict[str, str] = {}
    frontier = [start]
    while frontier:  # breadth first inside the part, back to start
        following = []
        for node in frontier:
            for successor in sorted(set(graph.get(node, ())) & part):
                if successor == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(previous[path[-1]])
                    return [*reversed(path), start]
                if successor not in previous:
                    previous[successor] = node
                    following.append(successor)
        frontier = following
    raise AssertionError(f"no cycle through {start}")  # a strongly connected part has one


def forbidden_edges(imports: list[Import]) -> list[str]:
    """(a): each import along an edge that is not an allowed arrow."""
    return [
        f"{imp}: {imp.edge[0]} may not import {imp.edge[1]}"
        for imp in imports
        if imp.edge[0] != imp.edge[1] and imp.edge[1] not in ALLOWED[imp.edge[0]]
    ]


def package_cycles(imports: list[Import]) -> list[list[str]]:
    """(b): the imports along each cycle of the package graph."""
    graph: dict[str, set[str]] = {}
    first: dict[tuple[str, str], Import] = {}
    for imp in imports:
        if imp.edge[0] != imp.edge[1]:
            graph.setdefault(imp.edge[0], set()).add(imp.edge[1])
            first.setdefault(imp.edge, imp)
    return [[str(first[edge]) for edge in pairwise(cycle)] for cycle in cycles(graph)]


def module_cycles(imports: list[Import]) -> list[list[str]]:
    """(c): per package, the module-level imports along each cycle of its modules."""
    found = []
    for package in PACKAGES:
        graph: dict[str, set[str]] = {}
        first: dict[tuple[str, str], Import] = {}
        for imp in imports:
            if imp.module_level and imp.edge == (package, package) and imp.importer != imp.module:
                graph.setdefault(imp.importer, set()).add(imp.module)
                first.setdefault((imp.importer, imp.module), imp)
        found.extend([str(first[edge]) for edge in pairwise(cycle)] for cycle in cycles(graph))
    return found


def _paragraphs(loops: list[list[str]]) -> str:
    return "\n\n".join("\n".join(loop) for loop in loops)


@pytest.fixture(scope="module")
def imports() -> list[Import]:
    return project_imports(REPO)


def test_the_table_names_every_package_and_is_a_dag() -> None:
    on_disk = {path.parent.name for path in REPO.glob("*/__init__.py")}
    assert on_disk == set(PACKAGES), "ALLOWED must have a row for every top-level package"
    assert all(targets <= set(PACKAGES) for targets in ALLOWED.values())
    loops = cycles({package: set(targets) for package, targets in ALLOWED.items()})
    assert not loops, f"ALLOWED has a cycle: {' -> '.join(loops[0])}"


def test_every_package_edge_is_an_allowed_arrow(imports: list[Import]) -> None:
    problems = forbidden_edges(imports)
    assert not problems, "imports against the dependency rules:\n" + "\n".join(problems)


def test_the_package_graph_has_no_cycle(imports: list[Import]) -> None:
    loops = package_cycles(imports)
    assert not loops, "packages import each other in a cycle:\n" + _paragraphs(loops)


def test_no_module_level_import_cycle_inside_a_package(imports: list[Import]) -> None:
    loops = module_cycles(imports)
    assert not loops, "module-level import cycles:\n" + _paragraphs(loops)


def test_no_package_imports_by_computed_name() -> None:
    calls = [call for visitor in _scan(REPO) for call in visitor.computed]
    assert not calls, "imports the static check cannot follow:\n" + "\n".join(calls)


def test_the_scan_sees_every_kind_of_import(imports: list[Import]) -> None:
    """Guards the checker on this tree: a known import of each kind is found."""
    found = {(imp.importer, imp.module, imp.module_level) for imp in imports}
    assert ("ingest.video_sensor", "vision.pipeline", False) in found  # in a function
    assert ("ingest.video_sensor", "vision.config", True) in found  # under if TYPE_CHECKING:
    assert ("calib", "calib.numba_cache", True) in found  # from calib import numba_cache


def _tree(root: Path, files: Mapping[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return root


def test_the_checker_reports_file_line_and_module(tmp_path: Path) -> None:
    """A tiny tree with one problem of each kind; the messages name file, line and module."""
    root = _tree(
        tmp_path,
        {
            "models/__init__.py": "",
            "models/a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    from ingest.b import B\n",
            "ingest/__init__.py": "from . import b\n",
            "ingest/b.py": "import ingest.c\n\n\ndef f():\n    from . import c\n",
            "ingest/c.py": "from .b import f\nfrom .d import g\n",
            "ingest/d.py": "def g():\n    from ingest.c import f\n",
            "ingest/e.py": "from vision import v\n",
            "vision/__init__.py": "",
            "vision/v.py": "def f():\n    import ingest.b\n",
        },
    )
    imports = project_imports(root)
    assert forbidden_edges(imports) == [
        "models/a.py:3 imports ingest.b: models may not import ingest",
        "vision/v.py:2 imports ingest.b: vision may not import ingest",
    ]
    assert package_cycles(imports) == [
        ["ingest/e.py:1 imports vision.v", "vision/v.py:2 imports ingest.b"]
    ]
    # b -> c and c -> b at module level is a cycle; c -> d -> c is not (d imports in a function)
    assert module_cycles(imports) == [
        ["ingest/b.py:1 imports ingest.c", "ingest/c.py:1 imports ingest.b"]
    ]


LIBRARY = ("calib", "ingest", "models", "reports", "vision")


def test_the_library_never_imports_the_test_support() -> None:
    # tests/support (synthetic sessions, the renderer, ...) is on the tests' path only
    pattern = re.compile(r"^\s*(from|import)\s+(support|smacal_testing)\b", re.MULTILINE)
    users = [
        str(path.relative_to(REPO))
        for package in LIBRARY
        for path in sorted((REPO / package).rglob("*.py"))
        if pattern.search(path.read_text(encoding="utf-8"))
    ]
    assert not users, f"library modules import the test support: {users}"
