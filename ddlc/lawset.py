"""Loading a lawset: read files, follow ``include``, parse, ground, check.

:func:`analyse` never raises on bad input: it returns a :class:`Lawset` whose ``diagnostics``
say what is wrong.  :func:`load_lawset` is the API entry point for the planner and the
rescorer: it raises :class:`~ddlc.errors.DdlcError` when the lawset has errors.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path

from ddlc import ast
from ddlc.diagnostics import Diagnostic, error, render
from ddlc.errors import DdlcError
from ddlc.ground import Declarations, Grounder
from ddlc.syntax import parse_module
from ddlc.theory import Theory

#: Files larger than this are refused (E002) rather than read into memory.
MAX_FILE_BYTES = 64 * 1024 * 1024


@dataclass
class Lawset:
    """A parsed, grounded and checked lawset (the root file and everything it includes)."""

    path: str
    modules: list[ast.Module]
    theory: Theory
    declarations: Declarations
    diagnostics: list[Diagnostic]
    sources: dict[str, list[str]] = field(default_factory=dict)
    sha256: str = ""

    @property
    def ok(self) -> bool:
        return not any(d.is_error for d in self.diagnostics)

    @property
    def statements(self) -> list[ast.Statement]:
        return [s for m in self.modules for s in m.statements]

    @property
    def inputs(self) -> dict[str, ast.Signature]:
        """Input signatures (``"sign/1"`` → signature) declared with ``input``."""
        return dict(self.declarations.inputs)

    def render_diagnostics(self) -> str:
        return "\n".join(render(d, self.sources) for d in self.diagnostics)


def read_source(path: Path) -> tuple[str | None, Diagnostic | None]:
    """A file's text, or an E002 diagnostic saying why it cannot be read."""
    shown = str(path)
    if shown == "-":  # standard input (the command line's convention)
        import sys

        return sys.stdin.read(), None
    try:
        if path.is_dir():
            return None, error("E002", f"{shown} is a directory, not a lawset file",
                               ast.Span(shown, 0, 0, 0))
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            return None, error("E002", f"{shown} is {size} bytes; the limit is {MAX_FILE_BYTES}",
                               ast.Span(shown, 0, 0, 0))
        data = path.read_bytes()
    except FileNotFoundError:
        return None, error("E002", f"no such file: {shown}", ast.Span(shown, 0, 0, 0))
    except OSError as e:
        return None, error("E002", f"cannot read {shown}: {e.strerror or e}", ast.Span(shown, 0, 0, 0))
    try:
        return data.decode("utf-8"), None
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        return None, error("E002", f"{shown} is not UTF-8 text (byte 0x{data[e.start]:02x} at "
                           f"offset {e.start})", ast.Span(shown, line, col, col + 1),
                           hint="lawsets are UTF-8 text files")


def analyse(path: str | Path) -> Lawset:
    """Parse, include, ground and check a lawset; every problem is in ``.diagnostics``."""
    from ddlc.check import check_lawset

    root = Path(path)
    diags: list[Diagnostic] = []
    modules: list[ast.Module] = []
    sources: dict[str, list[str]] = {}
    digest = hashlib.sha256()
    done: set[Path] = set()

    # Iterative depth-first walk over includes, in textual order, with cycle detection.
    def load(p: Path, chain: tuple[Path, ...], site: ast.Span | None) -> None:
        work: list[tuple[Path, tuple[Path, ...], ast.Span | None]] = [(p, chain, site)]
        while work:
            cur, ch, at = work.pop()
            key = cur.resolve() if cur.exists() else cur
            if key in ch:
                names = " -> ".join(str(c) for c in ch + (key,))
                diags.append(error("E004", f"include cycle: {names}", at))
                continue
            if key in done:
                continue
            text, problem = read_source(cur)
            if problem is not None:
                if at is not None and problem.code == "E002" and not cur.exists():
                    problem = error("E003", f"included file not found: {cur}", at)
                diags.append(problem)
                continue
            done.add(key)
            shown = str(cur)
            # The identity of a lawset is its content and the names of its includes relative to
            # the root file, never the path string it was loaded by.
            rel = "" if not ch else os.path.relpath(cur, root.parent)
            digest.update(rel.encode() + b"\0" + text.encode("utf-8") + b"\0")
            sources[shown] = text.split("\n")
            module, ds = parse_module(text, shown)
            diags.extend(ds)
            modules.append(module)
            includes = [s for s in module.statements if isinstance(s, ast.Include)]
            for inc in reversed(includes):
                work.append(((cur.parent / inc.path), ch + (key,), inc.span))

    load(root, (), None)
    statements = [s for m in modules for s in m.statements]
    grounder = Grounder(statements)
    theory = grounder.theory()
    diags.extend(grounder.diags)
    law = Lawset(str(root), modules, theory, grounder.decls, diags, sources, digest.hexdigest())
    if not any(d.code in ("E002", "E003") and d.span and d.span.path == str(root) for d in diags):
        law.diagnostics.extend(check_lawset(law))
    law.diagnostics.sort(key=_order)
    return law


def _order(d: Diagnostic) -> tuple:
    s = d.span
    return (s.path if s else "", s.line if s else 0, s.col if s else 0, d.code)


def load_lawset(path: str | Path) -> Lawset:
    """Load a lawset for reasoning; raises :class:`DdlcError` listing its errors if it has any.

    A bare name such as ``"paper.ddl"`` that is not a file is looked up among the shipped lawsets.
    """
    p = Path(path)
    if not p.exists():
        from ddlc.resources import data_path

        shipped = data_path("lawsets", str(path))
        if shipped.exists():
            p = shipped
    law = analyse(p)
    errors = [d for d in law.diagnostics if d.is_error]
    if errors:
        text = "\n".join(render(d, law.sources) for d in errors)
        n = len(errors)
        raise DdlcError(f"lawset {p} has {n} error{'s' if n != 1 else ''}:\n{text}")
    return law
