"""The layer table of ``ddlc/`` (docs/interfaces.md): each package imports only the layers below
it, and no set of modules imports itself in a circle.

Every import counts, lazy ones inside functions included; only imports under
``if TYPE_CHECKING:`` (annotations, never executed) are exempt.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import ddlc

PACKAGE = Path(ddlc.__file__).parent

#: Bottom to top. A module may import its own layer and the layers listed before it.
LAYERS: list[tuple[str, ...]] = [
    ("ddlc.errors", "ddlc.files", "ddlc.resources", "ddlc.registry", "ddlc.pool"),  # base: errors, files,
    # data, registries, worker pools
    ("ddlc.lang",),  # text -> AST -> ground theory
    ("ddlc.reason",),  # ground theory + facts -> conclusions
    ("ddlc.lower",),  # conclusions + world binding -> geometry
    ("ddlc.episodes",),  # the log layer: RunSpec, episodes, their schema
    ("ddlc.harness",),  # simulator, world models, planner, scenarios: episodes are produced here
    ("ddlc.analysis",),  # episodes are read back here
    ("ddlc.experiments",),  # grids of runs, the reproduction
    ("ddlc.cli", "ddlc.__main__", "ddlc.lsp"),  # the commands
]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                skip.update(id(n) for n in ast.walk(child))
    return skip


def imports_of(path: Path) -> set[str]:
    """The ddlc modules a file imports at any depth, resolved to modules that exist."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_nodes(tree)
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)  # from pkg import submodule
    return {m for m in found if m in MODULES}


FILES = sorted(PACKAGE.rglob("*.py"))
MODULES = {module_name(p) for p in FILES}


@functools.cache
def graph() -> dict[str, set[str]]:
    """Module -> the ddlc modules it imports (parsed on first use, not at collection)."""
    return {module_name(p): imports_of(p) - {module_name(p)} for p in FILES}


def layer_of(module: str) -> int:
    if module == "ddlc":
        return len(LAYERS) - 1  # the package face (public API, __version__): the CLI's layer
    for i, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    raise AssertionError(f"{module} is in no layer of the table: add it")


def test_every_module_has_a_layer() -> None:
    assert len(MODULES) > 40  # the walk really saw the package
    for m in MODULES:
        layer_of(m)


def test_no_import_goes_up_a_layer() -> None:
    upward = sorted(f"{a} -> {b}" for a, deps in graph().items() for b in deps
                    if layer_of(b) > layer_of(a) and not (a == "ddlc.__main__"))
    assert upward == []


def _cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph()[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph()):
        if v not in index:
            visit(v)
    return out


def _package_faces() -> set[str]:
    """``__init__`` modules: importing a submodule runs its package's face, so a face that
    imports its own submodules (lazily, to re-export) is no circle of its own."""
    return {module_name(p) for p in FILES if p.name == "__init__.py"}


def test_no_import_circles() -> None:
    faces = _package_faces()
    cycles = [c for c in _cycles() if not (set(c) & faces and _only_through_face(c, faces))]
    assert cycles == []


def _only_through_face(cycle: list[str], faces: set[str]) -> bool:
    """A cycle that closes only because a package face re-exports one of its own submodules."""
    inner = [m for m in cycle if m not in faces]
    for m in inner:
        for dep in graph()[m]:
            if dep in cycle and dep not in faces:
                return False
    return True


def test_the_library_never_imports_the_cli() -> None:
    offenders = {m: sorted(d for d in deps if d.startswith("ddlc.cli"))
                 for m, deps in graph().items() if not m.startswith(("ddlc.cli", "ddlc.__main__"))}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_audit_and_replay_do_not_import_rescore() -> None:
    for name in ("ddlc.analysis.audit", "ddlc.analysis.replay"):
        assert "ddlc.analysis.rescore" not in graph()[name], name
