"""The packages' imports: no cycle between packages, and flight vision apart from the lab.

Every module of skydrop_contracts, gcs_server and drone_agent is parsed (``ast``, nothing is
imported), each directory with an ``__init__.py`` is one node, and an import of a module
draws an edge from the importing module's package to the package that holds the imported
one. A package's own imports of its subpackages are left out: the package holds them and
wires them together (``gcs_server/main.py`` mounts ``gcs_server.api``), so a subpackage may
still use its parent's modules (``gcs_server.config``). Imports under ``if TYPE_CHECKING:``
count like any other.

The rules that a parent's imports would hide get their own checks: the vision that flies
(``drone_agent/vision`` outside ``lab/``) imports neither the simulator nor the lab.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("skydrop_contracts", "gcs_server", "drone_agent")


@dataclass(frozen=True)
class Import:
    source: str  # the importing module, dotted
    package: str  # the package that holds it
    target: str  # the imported module (or name), dotted
    line: int


def _package_dirs() -> set[str]:
    return {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in PACKAGES
        for init in (ROOT / top).rglob("__init__.py")
    }


def _imports(path: Path, package: str) -> Iterator[tuple[str, int]]:
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the package, up level - 1
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module or ""
            yield module, node.lineno
            for alias in node.names:  # ``from pkg import submodule``
                yield f"{module}.{alias.name}", node.lineno


def all_imports(packages: set[str]) -> list[Import]:
    out = []
    for package in sorted(packages):
        directory = ROOT.joinpath(*package.split("."))
        for path in sorted(directory.glob("*.py")):
            module = package if path.stem == "__init__" else f"{package}.{path.stem}"
            for target, line in _imports(path, package):
                out.append(Import(module, package, target, line))
    return out


def owner(module: str, packages: set[str]) -> str | None:
    """The innermost package that holds ``module`` (None: not one of ours)."""
    parts = module.split(".")
    while parts:
        if ".".join(parts) in packages:
            return ".".join(parts)
        parts.pop()
    return None


def package_graph(imports: list[Import], packages: set[str]) -> dict[str, dict[str, Import]]:
    """package -> the packages it depends on, each with one import that makes the edge."""
    graph: dict[str, dict[str, Import]] = {p: {} for p in packages}
    for imp in imports:
        target = owner(imp.target, packages)
        if target is None or target == imp.package or target.startswith(imp.package + "."):
            continue
        graph[imp.package].setdefault(target, imp)
    return graph


def cycles(graph: dict[str, dict[str, Import]]) -> list[list[str]]:
    """The strongly connected components of more than one package (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _describe(component: list[str], graph: dict[str, dict[str, Import]]) -> str:
    lines = [" <-> ".join(component)]
    for a in component:
        for b, imp in sorted(graph[a].items()):
            if b in component:
                lines.append(f"  {a} -> {b}: {imp.source} line {imp.line} imports {imp.target}")
    return "\n".join(lines)


@pytest.fixture(scope="module")
def packages() -> set[str]:
    return _package_dirs()


@pytest.fixture(scope="module")
def imports(packages: set[str]) -> list[Import]:
    return all_imports(packages)


def test_no_cycle_between_packages(packages: set[str], imports: list[Import]) -> None:
    graph = package_graph(imports, packages)
    found = cycles(graph)
    assert not found, "import cycles between packages:\n" + "\n".join(
        _describe(c, graph) for c in found
    )


def test_flight_vision_imports_neither_the_simulator_nor_the_lab(
    packages: set[str], imports: list[Import]
) -> None:
    assert "drone_agent.vision.lab" in packages
    flight = [
        imp
        for imp in imports
        if imp.package == "drone_agent.vision" or imp.package.startswith("drone_agent.vision.")
        if not (imp.package + ".").startswith("drone_agent.vision.lab.")
    ]
    assert flight, "no flight vision modules found"
    bad = [
        f"{imp.source} line {imp.line} imports {imp.target}"
        for imp in flight
        for forbidden in ("drone_agent.sim", "drone_agent.vision.lab")
        if imp.target == forbidden or imp.target.startswith(forbidden + ".")
    ]
    assert not bad, "flight vision imports the simulator or the lab:\n" + "\n".join(bad)


def test_the_checks_see_a_cycle() -> None:
    """The graph and the cycle search on a made-up pair of packages that import each other."""
    packages = {"a", "a.b", "a.c"}
    made_up = [Import("a.b.x", "a.b", "a.c.y", 1), Import("a.c.y", "a.c", "a.b", 2)]
    assert cycles(package_graph(made_up, packages)) == [["a.b", "a.c"]]
    parent_wires_child = [Import("a.main", "a", "a.b.x", 1), Import("a.b.x", "a.b", "a.config", 2)]
    assert cycles(package_graph(parent_wires_child, packages)) == []
