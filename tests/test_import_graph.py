"""The module layering issue 10 asks for: no library -> CLI edge, audit never imports rescore."""

from __future__ import annotations

import ast
from pathlib import Path

import ddlc

PACKAGE = Path(ddlc.__file__).parent


def imports_of(path: Path) -> set[str]:
    """Every module a file imports, at any depth (lazy imports inside functions included)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


def library_files() -> list[Path]:
    return [p for p in PACKAGE.rglob("*.py") if "cli" not in p.relative_to(PACKAGE).parts
            and p.name != "__main__.py"]


def test_the_library_never_imports_the_cli() -> None:
    offenders = {str(p.relative_to(PACKAGE)): sorted(m for m in imports_of(p) if m.startswith("ddlc.cli"))
                 for p in library_files()}
    assert {k: v for k, v in offenders.items() if v} == {}
    assert len(library_files()) > 30  # the walk really saw the package


def test_audit_and_replay_do_not_import_rescore() -> None:
    for name in ("audit.py", "replay.py"):
        assert "ddlc.rescore" not in imports_of(PACKAGE / name), name
