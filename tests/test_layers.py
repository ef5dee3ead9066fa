"""The house rules the package's structure keeps: the layer order, no import cycles, small files.

Every ``import`` of every module of ``deniednav`` counts, wherever it stands: at the top, inside a function, or under
``TYPE_CHECKING`` (a function-level import that "avoids a cycle" still is one). The layer order, lowest first, is the
one docs/development.md gives: a module imports only from its own layer or a lower one.
"""

from __future__ import annotations

import ast
import dataclasses
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

PACKAGE = "deniednav"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE
MAX_LINES = 500

LAYERS: tuple[tuple[str, ...], ...] = (
    ("validation", "trust", "io", "jit", "version", "cores", "progress", "provenance"),
    ("sim",),
    ("sensors",),
    ("denial",),
    ("envs",),
    ("viz",),
    ("evaluation",),
    ("agents",),
    ("training",),
    ("suites",),
    ("analysis",),
    ("cli", "__init__", "__main__"),
)
"""The layers, lowest first, by the first name below ``deniednav`` (the package's own ``__init__`` is the CLI's)."""


@dataclasses.dataclass(frozen=True)
class Import:
    """One import statement of a module: who imports what, on which line."""

    module: str
    target: str
    line: int

    def __str__(self) -> str:
        return f"{self.module} imports {self.target} (line {self.line})"


def module_name(path: Path, root: Path = ROOT) -> str:
    """``deniednav/sim/maps.py`` -> ``deniednav.sim.maps``; a package's ``__init__.py`` is the package."""
    parts = (root.name, *path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def read_package(root: Path = ROOT) -> dict[str, str]:
    """The source of every module of the package, by module name."""
    return {module_name(path, root): path.read_text() for path in sorted(root.rglob("*.py"))}


def imports_of(module: str, source: str, modules: Iterable[str], is_package: bool = False) -> list[Import]:
    """The package's modules that ``module`` imports, anywhere in its source.

    ``from a.b import c`` imports the module ``a.b.c`` where that is a module, else ``a.b``. Relative imports are
    resolved against the module's package.
    """
    known = set(modules)
    package = module if is_package else module.rpartition(".")[0]
    found: list[Import] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [Import(module, alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                submodule = f"{base}.{alias.name}"
                found.append(Import(module, submodule if submodule in known else base, node.lineno))
    root = module.split(".")[0]
    return [i for i in found if i.target == root or i.target.startswith(root + ".")]


def import_graph(sources: Mapping[str, str], packages: Iterable[str] = ()) -> list[Import]:
    """Every import between the modules of ``sources`` (module name -> source text)."""
    packages = set(packages)
    return [i for name, text in sources.items() for i in imports_of(name, text, sources, name in packages)]


def layer_of(module: str, layers: tuple[tuple[str, ...], ...] = LAYERS) -> int:
    """The index of a module's layer (0 lowest), from the first name below the package."""
    parts = module.split(".")
    key = parts[1] if len(parts) > 1 else "__init__"
    for index, names in enumerate(layers):
        if key in names:
            return index
    raise KeyError(f"{module} is in no layer: add {key!r} to LAYERS in tests/test_layers.py and docs/development.md")


def layer_violations(graph: Iterable[Import], layers: tuple[tuple[str, ...], ...] = LAYERS) -> list[str]:
    """One line per import of a higher layer."""
    bad = []
    for i in graph:
        low, high = layer_of(i.module, layers), layer_of(i.target, layers)
        if high > low:
            bad.append(f"{i}: layer {low + 1} {layers[low]} imports layer {high + 1} {layers[high]}")
    return bad


def import_cycles(graph: Iterable[Import]) -> list[list[Import]]:
    """One cycle of imports per strongly connected group of modules (Tarjan's algorithm), shortest found first."""
    edges: dict[str, list[Import]] = {}
    for i in graph:
        edges.setdefault(i.module, []).append(i)
        edges.setdefault(i.target, [])
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    groups: list[set[str]] = []

    def connect(node: str) -> None:  # the recursion is as deep as the longest import chain: a few dozen
        index[node] = low[node] = len(index)
        stack.append(node)
        for i in edges[node]:
            if i.target not in index:
                connect(i.target)
                low[node] = min(low[node], low[i.target])
            elif i.target in stack:
                low[node] = min(low[node], index[i.target])
        if low[node] == index[node]:
            group = set()
            while True:
                member = stack.pop()
                group.add(member)
                if member == node:
                    break
            if len(group) > 1 or any(i.target == node for i in edges[node]):
                groups.append(group)

    for node in sorted(edges):
        if node not in index:
            connect(node)
    return [shortest_cycle(min(group), group, edges) for group in groups]


def shortest_cycle(start: str, group: set[str], edges: Mapping[str, list[Import]]) -> list[Import]:
    """The shortest chain of imports inside ``group`` from ``start`` back to itself (breadth first)."""
    paths: dict[str, list[Import]] = {start: []}
    frontier = [start]
    while frontier:
        following = []
        for node in frontier:
            for i in sorted(edges[node], key=lambda i: (i.target, i.line)):
                if i.target == start:
                    return [*paths[node], i]
                if i.target in group and i.target not in paths:
                    paths[i.target] = [*paths[node], i]
                    following.append(i.target)
        frontier = following
    raise AssertionError(f"{start} is in a cycle without a way back")  # Tarjan's groups always have one


def describe_cycle(cycle: list[Import]) -> str:
    return " -> ".join([cycle[0].module, *(f"{i.target} (line {i.line} of {i.module})" for i in cycle)])


def long_files(root: Path = ROOT, limit: int = MAX_LINES) -> list[str]:
    """The files of the package over ``limit`` lines."""
    bad = []
    for path in sorted(root.rglob("*.py")):
        lines = len(path.read_text().splitlines())
        if lines > limit:
            bad.append(f"{path.relative_to(root.parent)}: {lines} lines (at most {limit})")
    return bad


def package_graph() -> list[Import]:
    packages = {module_name(path) for path in ROOT.rglob("__init__.py")}
    return import_graph(read_package(), packages)


# --------------------------------------------------------------------------------------------- the package


def test_every_module_imports_only_its_own_layer_or_lower():
    bad = layer_violations(package_graph())
    assert not bad, "imports against the layer order (docs/development.md):\n" + "\n".join(bad)


def test_no_import_cycles():
    cycles = [describe_cycle(c) for c in import_cycles(package_graph())]
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_no_file_over_500_lines():
    bad = long_files()
    assert not bad, "files to split:\n" + "\n".join(bad)


def test_every_module_has_a_layer_and_the_graph_is_read():
    graph = package_graph()
    for name in read_package():
        layer_of(name)
    assert ("deniednav.envs.vector_env", "deniednav.envs.config") in {(i.module, i.target) for i in graph}
    assert len(graph) > 200  # the whole package is read, imports inside functions included


# ------------------------------------------------------------------------------------- the checker itself

SYNTHETIC = {
    "pkg": "from pkg.envs import world\n",
    "pkg.io": "import json\n",
    "pkg.sim": "",
    "pkg.sim.maps": "from pkg.sim.geometry import cast\n",
    "pkg.sim.geometry": "def cast():\n    from pkg.sim import maps\n",
    "pkg.envs": "from . import world\n",
    "pkg.envs.world": (
        "from typing import TYPE_CHECKING\n"
        "from ..sim.maps import load\n"
        "if TYPE_CHECKING:\n"
        "    from pkg.viz.topdown import draw\n"
    ),
    "pkg.viz": "",
    "pkg.viz.topdown": "import pkg.envs.world\nfrom pkg.io import write\n",
}
SYNTHETIC_LAYERS = (("io",), ("sim",), ("envs",), ("viz",), ("__init__",))


def synthetic_graph() -> list[Import]:
    return import_graph(SYNTHETIC, packages={"pkg", "pkg.sim", "pkg.envs", "pkg.viz"})


def test_the_checker_resolves_every_kind_of_import():
    graph = {(i.module, i.target, i.line) for i in synthetic_graph()}
    assert graph == {
        ("pkg", "pkg.envs.world", 1),
        ("pkg.sim.maps", "pkg.sim.geometry", 1),
        ("pkg.sim.geometry", "pkg.sim.maps", 2),  # inside a function
        ("pkg.envs", "pkg.envs.world", 1),  # relative, a submodule
        ("pkg.envs.world", "pkg.sim.maps", 2),  # relative, from the parent package
        ("pkg.envs.world", "pkg.viz.topdown", 4),  # under TYPE_CHECKING
        ("pkg.viz.topdown", "pkg.envs.world", 1),
        ("pkg.viz.topdown", "pkg.io", 2),
    }


def test_the_checker_names_an_import_against_the_layers():
    bad = layer_violations(synthetic_graph(), SYNTHETIC_LAYERS)
    assert bad == ["pkg.envs.world imports pkg.viz.topdown (line 4): layer 3 ('envs',) imports layer 4 ('viz',)"]


def test_the_checker_names_every_cycle():
    cycles = sorted(describe_cycle(c) for c in import_cycles(synthetic_graph()))
    assert cycles == [
        "pkg.envs.world -> pkg.viz.topdown (line 4 of pkg.envs.world) -> pkg.envs.world (line 1 of pkg.viz.topdown)",
        "pkg.sim.geometry -> pkg.sim.maps (line 2 of pkg.sim.geometry) -> pkg.sim.geometry (line 1 of pkg.sim.maps)",
    ]
    longer = {"p.a": "import p.b\n", "p.b": "import p.c\n", "p.c": "import p.a\n", "p.d": "import p.a\n"}
    (cycle,) = import_cycles(import_graph(longer))
    assert [i.module for i in cycle] == ["p.a", "p.b", "p.c"]


def test_the_checker_refuses_a_module_without_a_layer():
    with pytest.raises(KeyError, match="add 'plots' to LAYERS"):
        layer_violations([Import("pkg.plots", "pkg.io", 1)], SYNTHETIC_LAYERS)


def test_the_checker_finds_a_long_file(tmp_path):
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "small.py").write_text("x = 1\n" * 500)
    (package / "big.py").write_text("x = 1\n" * 501)
    assert long_files(package) == ["pkg/big.py: 501 lines (at most 500)"]
