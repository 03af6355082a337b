"""Loading a lawset: read files, follow ``include``, parse, ground, check.

:func:`analyse` never raises on bad input: it returns a :class:`Lawset` whose ``diagnostics``
say what is wrong.  :func:`load_lawset` is the API entry point for the planner and the
rescorer: it raises :class:`~ddlc.errors.DdlcError` when the lawset has errors.
"""

from __future__ import annotations

import gc
import os
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import field
from functools import cached_property
from itertools import chain
from pathlib import Path

from ddlc.errors import DdlcError
from ddlc.files import confined
from ddlc.lang import ast
from ddlc.lang.diagnostics import MAX_ERRORS, Diagnostic, error, is_stop, render_all, too_many_errors
from ddlc.lang.ground import DEFAULT_LIMITS, Declarations, Grounder, Limits
from ddlc.lang.syntax import parse_module
from ddlc.lang.theory import Theory
from ddlc.lang.values import Value, value

#: Files larger than this are refused (E002) rather than read into memory.
MAX_FILE_BYTES = 64 * 1024 * 1024
#: Includes nested deeper than this are refused (E004), as are more files than MAX_FILES.
MAX_INCLUDE_DEPTH = 64
MAX_FILES = 4096


class SourceLines(Sequence[str]):
    """The lines of a source file, split from its text when first read (only a diagnostic's
    excerpt reads them: a large lawset keeps its text once, not a string per line too)."""

    __slots__ = ("_text", "_lines")

    def __init__(self, text: str) -> None:
        self._text = text
        self._lines: list[str] | None = None

    def _split(self) -> list[str]:
        if self._lines is None:
            self._lines = self._text.split("\n")
        return self._lines

    def __len__(self) -> int:
        return len(self._split())

    def __getitem__(self, i):  # type: ignore[override]
        return self._split()[i]

    def __iter__(self) -> Iterator[str]:
        return iter(self._split())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, SourceLines):
            return self._text == other._text
        if isinstance(other, list):
            return self._split() == other
        return NotImplemented

    def __repr__(self) -> str:
        return f"SourceLines({len(self)} lines)"


@value(hashable=False)
class Lawset(Value):
    """A parsed, grounded and checked lawset (the root file and everything it includes)."""

    path: str
    modules: list[ast.Module]
    theory: Theory
    declarations: Declarations
    diagnostics: list[Diagnostic]
    sources: dict[str, Sequence[str]] = field(default_factory=dict)
    #: what the identity is hashed from: per file, its name relative to the root file ("" for
    #: the root) and its text, in reading order
    contents: list[tuple[str, str]] = field(default_factory=list, repr=False, compare=False)

    def __init__(self, path: str, modules: list[ast.Module], theory: Theory,
                 declarations: Declarations, diagnostics: list[Diagnostic],
                 sources: dict[str, Sequence[str]] | None = None,
                 contents: list[tuple[str, str]] | None = None) -> None:
        self.path = path
        self.modules = modules
        self.theory = theory
        self.declarations = declarations
        self.diagnostics = diagnostics
        self.sources = {} if sources is None else sources
        self.contents = [] if contents is None else contents

    @cached_property
    def sha256(self) -> str:
        """The lawset's identity: the sha256 of its files' texts and include names (never the
        path it was loaded by); computed when first asked for (``ddlc reason`` never does)."""
        import hashlib

        digest = hashlib.sha256()
        for rel, text in self.contents:
            digest.update(rel.encode() + b"\0" + text.encode("utf-8") + b"\0")
        return digest.hexdigest()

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
        return render_all(self.diagnostics, self.sources)


def shown_path(path: str | Path, limit: int = 240) -> str:
    """A path for a message: non-printable characters escaped, long ones shortened."""
    text = str(path)
    if not text.isprintable():
        text = repr(text)[1:-1]
    return text if len(text) <= limit else text[: limit // 2] + "…" + text[-limit // 2 :]


def read_bytes_checked(path: Path, max_bytes: int, what: str = "file") -> bytes:
    """The bytes of a regular file (or of stdin for ``-``), at most ``max_bytes`` of them.

    FIFOs, devices, sockets and directories are refused before they are opened (reading them
    could block forever or never end); every problem is a :class:`DdlcError`.
    """
    shown = shown_path(path)
    if str(path) == "-":
        data = sys.stdin.buffer.read(max_bytes + 1)
    else:
        from ddlc.files import input_file  # the one regular-file check (FIFOs, devices, folders)

        st = os.stat(input_file(path, what))
        if st.st_size > max_bytes:
            raise DdlcError(f"{shown} is {st.st_size:,} bytes; the limit is {max_bytes:,}")
        try:
            with open(path, "rb") as f:
                data = f.read(max_bytes + 1)
        except OSError as e:
            raise DdlcError(f"cannot read {shown}: {e.strerror or e}") from None
    if len(data) > max_bytes:
        raise DdlcError(f"{shown} is more than {max_bytes:,} bytes; the limit is {max_bytes:,}")
    return data


def read_source(path: Path, max_bytes: int = MAX_FILE_BYTES) -> tuple[str | None, Diagnostic | None]:
    """A file's text, or an E002 diagnostic saying why it cannot be read."""
    shown = str(path)
    try:
        data = read_bytes_checked(path, max_bytes, "lawset file")
    except DdlcError as e:
        return None, error("E002", e.message, ast.Span(shown, 0, 0, 0))
    try:
        return data.decode("utf-8"), None
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        return None, error("E002", f"{shown_path(path)} is not UTF-8 text (byte 0x{data[e.start]:02x} at "
                           f"offset {e.start})", ast.Span(shown, line, col, col + 1),
                           hint="lawsets are UTF-8 text files")


def _key(p: Path) -> Path:
    """The identity of a file for include-cycle detection (its resolved path when it exists)."""
    try:
        return p.resolve() if p.exists() else p
    except (OSError, ValueError, RuntimeError):
        return p


def analyse(path: str | Path, timings: dict[str, float] | None = None,
            limits: Limits = DEFAULT_LIMITS, confine: Sequence[Path | None] | None = None,
            max_errors: int | None = MAX_ERRORS, warnings: bool = True) -> Lawset:
    """Parse, include, ground and check a lawset; every problem is in ``.diagnostics``.

    ``warnings=False`` skips the checker (``ddlc.lang.check``: warnings only, never an error),
    for a caller that shows none, such as ``ddlc reason``; the errors are the same.

    ``limits`` bounds grounding (E117 beyond them).  Reading stops after ``max_errors`` errors
    in all its files (one "too many errors" diagnostic; nothing is grounded or checked then).
    ``timings``, when given, receives the seconds spent in ``parse`` (reading and parsing every
    file), ``ground`` and ``check``.
    """
    # The front end builds millions of small acyclic objects: the cyclic collector would
    # rescan them over and over (a third of the time at 10^5 rules) and free nothing.
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _analyse(Path(path), timings, limits, confine, max_errors, warnings)
    finally:
        if collecting:
            gc.enable()


def _analyse(root: Path, timings: dict[str, float] | None, limits: Limits,
             confine: Sequence[Path | None] | None = None, max_errors: int | None = MAX_ERRORS,
             warnings: bool = True) -> Lawset:
    clock = time.perf_counter
    t0 = clock()

    diags: list[Diagnostic] = []
    modules: list[ast.Module] = []
    sources: dict[str, Sequence[str]] = {}
    contents: list[tuple[str, str]] = []
    done: set[Path] = set()
    stopped = False

    # Iterative depth-first walk over includes, in textual order, with cycle detection.
    def load(p: Path, chain: tuple[Path, ...], site: ast.Span | None) -> None:
        nonlocal stopped
        work: list[tuple[Path, tuple[Path, ...], ast.Span | None]] = [(p, chain, site)]
        while work:
            cur, ch, at = work.pop()
            key = _key(cur)
            if key in ch:
                names = " -> ".join(str(c) for c in ch + (key,))
                diags.append(error("E004", f"include cycle: {names}", at))
                continue
            if key in done:
                continue
            if len(ch) >= MAX_INCLUDE_DEPTH or len(done) >= MAX_FILES:
                limit = (f"includes nested deeper than {MAX_INCLUDE_DEPTH}" if len(ch) >= MAX_INCLUDE_DEPTH
                         else f"more than {MAX_FILES} files")
                diags.append(error("E004", f"include limit: {limit} (at {shown_path(cur)})", at))
                break
            if confine is not None and ch and os.path.lexists(cur) and not confined(cur, confine):
                # a lawset named by data (a log) includes only files beside it or shipped ones
                diags.append(error("E002", f"cannot include {shown_path(cur)}: outside the folders this "
                                   "lawset may read (its own, the log's, the shipped lawsets)", at))
                continue
            text, problem = read_source(cur)
            if problem is not None:
                if at is not None and problem.span is not None and problem.span.line == 0:
                    # the include statement is where the problem is: point there (file:line)
                    if problem.message.startswith("no such"):
                        problem = error("E003", f"included file not found: {shown_path(cur)}", at)
                    else:
                        problem = error("E002", f"cannot include: {problem.message}", at)
                diags.append(problem)
                continue
            done.add(key)
            shown = str(cur)
            # The identity of a lawset is its content and the names of its includes relative to
            # the root file, never the path string it was loaded by.
            rel = "" if not ch else os.path.relpath(cur, root.parent)
            contents.append((rel, text))
            sources[shown] = SourceLines(text)
            seen = sum(d.is_error for d in diags)
            if cur.suffix == ".dfl":  # SPINdle's format, read line for line (ddlc.lang.dfl)
                from ddlc.lang.dfl import dfl_to_ddl

                sources[shown] = SourceLines(text)  # diagnostics quote the DFL lines
                text, bad = dfl_to_ddl(text)
                if max_errors is not None and seen + len(bad) > max_errors:
                    bad = bad[: max(0, max_errors - seen)]
                    n = bad[-1][0] if bad else 1
                    diags.extend(error("E001", msg, ast.Span(shown, n, 1, 2)) for n, msg in bad)
                    diags.append(too_many_errors(max_errors, ast.Span(shown, n, 1, 2)))
                    stopped = True
                    break
                diags.extend(error("E001", msg, ast.Span(shown, n, 1, 2)) for n, msg in bad)
                seen += len(bad)
            module, ds = parse_module(text, shown, max_errors=max_errors, errors_before=seen)
            diags.extend(ds)
            modules.append(module)
            if ds and is_stop(ds[-1]):  # cut short: no more files, nothing grounded or checked
                stopped = True
                break
            includes = [s for s in ast.raw_statements(module) if s.__class__ is ast.Include]
            for inc in reversed(includes):
                work.append(((cur.parent / inc.path), ch + (key,), inc.span))

    load(root, (), None)
    t1 = clock()
    # (plain lines as records; one list made in C)
    statements = [] if stopped else list(chain.from_iterable(map(ast.raw_statements, modules)))
    grounder = Grounder(statements, limits)
    theory = grounder.theory()
    diags.extend(grounder.diags)
    t2 = clock()
    law = Lawset(str(root), modules, theory, grounder.decls, diags, sources, contents)
    if warnings and not stopped and not any(d.code in ("E002", "E003") and d.span and d.span.path == str(root)
                               for d in diags):
        from ddlc.lang.check import check_lawset

        law.diagnostics.extend(check_lawset(law))
    law.diagnostics.sort(key=_order)
    if timings is not None:
        timings.update(parse=t1 - t0, ground=t2 - t1, check=clock() - t2)
    return law


def _order(d: Diagnostic) -> tuple:
    s = d.span
    return (s.path if s else "", s.line if s else 0, s.col if s else 0, d.code)


def load_lawset(path: str | Path, limits: Limits = DEFAULT_LIMITS,
                confine: Sequence[Path | None] | None = None, warnings: bool = True) -> Lawset:
    """Load a lawset for reasoning; raises :class:`DdlcError` listing its errors if it has any.

    A name such as ``"paper.ddl"`` or ``"lawsets/paper.ddl"`` that is not a file here is looked up
    among the shipped lawsets (:func:`ddlc.resources.find_shipped`).  ``confine``: the folders
    its includes may lie in (for a lawset a log names; default: anywhere).  ``warnings=False``:
    the checker's warnings are not computed (see :func:`analyse`).
    """
    from ddlc.resources import find_shipped

    p = find_shipped("lawsets", path)
    law = analyse(p, limits=limits, confine=confine, warnings=warnings)
    errors = [d for d in law.diagnostics if d.is_error]
    if errors:
        text = render_all(errors, law.sources)
        n = len(errors)
        raise DdlcError(f"lawset {p} has {n} error{'s' if n != 1 else ''}:\n{text}")
    return law
