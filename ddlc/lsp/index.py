"""Analysing editor buffers with the project's front end, and indexing what is where.

:func:`analyse_buffers` runs :func:`ddlc.lang.lawset.analyse` on a root file while the text of
open (possibly unsaved) buffers stands in for the files on disk; :class:`Index` then records,
for every line, which rule labels, predicates, domains and includes occur at which columns, so
a hover, a definition or a rename is a dictionary look-up rather than a pass over the lawset.
"""

from __future__ import annotations

import gc
import os
import re
import threading
import time
from collections import defaultdict
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from ddlc.lang import ast, lawset
from ddlc.lang.diagnostics import Diagnostic, error
from ddlc.lang.ground import DEFAULT_LIMITS, Limits
from ddlc.lang.lawset import MAX_FILE_BYTES, Lawset, shown_path

#: Occurrence kinds.
RULE, PRED, DOMAIN, INCLUDE = "rule", "pred", "domain", "include"

_DOMAIN_NAME = re.compile(r"domain\s+([A-Za-z_][A-Za-z0-9_]*)")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def norm(path: str | Path) -> str:
    """The key of a file: its absolute path with ``.`` and ``..`` folded (links are kept, so a
    buffer's path and the path an include reaches it by agree)."""
    return _norm(str(path))


@lru_cache(maxsize=65536)
def _norm(path: str) -> str:  # abspath asks the system for the working directory every time
    return os.path.normpath(os.path.abspath(path))


_READ_LOCK = threading.Lock()


@contextmanager
def _buffers_read(texts: Mapping[str, str], max_bytes: int) -> Iterator[None]:
    """While active, :func:`ddlc.lang.lawset.analyse` reads the files in ``texts`` (keyed by
    :func:`norm`) from there instead of from disk, and every file under ``max_bytes``.

    ``analyse`` takes no reader argument, so the module's ``read_source`` is swapped for the
    duration (under a lock: one analysis at a time in this process)."""
    original = lawset.read_source

    def read(path: Path, limit: int = max_bytes) -> tuple[str | None, Diagnostic | None]:
        text = texts.get(norm(path))
        if text is None:
            return original(path, min(limit, max_bytes))
        size = len(text) if text.isascii() else len(text.encode("utf-8"))
        if size > max_bytes:
            return None, error("E002", f"{shown_path(path)} is {size:,} bytes; the limit is {max_bytes:,}",
                               ast.Span(str(path), 0, 0, 0))
        return text, None

    with _READ_LOCK:
        lawset.read_source = read  # type: ignore[assignment]
        try:
            yield
        finally:
            lawset.read_source = original  # type: ignore[assignment]


@contextmanager
def _no_gc() -> Iterator[None]:
    """The cyclic collector off while building many small acyclic objects (as in ``analyse``):
    it would rescan the whole heap, every lawset the server holds, over and over and free nothing."""
    collecting = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if collecting:
            gc.enable()


def collect_frozen() -> None:
    """Collect cyclic garbage among frozen objects (the server calls it now and then)."""
    gc.unfreeze()
    gc.collect()
    gc.freeze()


@dataclass(slots=True)
class Occ:
    """One occurrence of a name: ``col``..``end`` is the name (1-based, end exclusive),
    ``ext_col``..``ext_end`` what a hover on it covers (a whole literal for a predicate)."""

    kind: str
    name: str
    path: str
    line: int
    col: int
    end: int
    ext_col: int
    ext_end: int
    is_def: bool = False
    head: bool = False  # a predicate in a rule's head or a fact: where its atoms are established


class Index:
    """Where every rule label, predicate, domain and include of an analysed lawset occurs."""

    def __init__(self, law: Lawset) -> None:
        self.law = law
        self.lines: dict[str, Sequence[str]] = {}
        self.by_line: dict[tuple[str, int], list[Occ]] = defaultdict(list)
        self.refs: dict[tuple[str, str], list[Occ]] = defaultdict(list)
        self.rules: dict[str, ast.Rule] = {}
        self.rule_path: dict[str, str] = {}
        self.statements: dict[str, list[ast.Statement]] = {}
        self.paths: dict[str, str] = {}  # a span's path -> its norm()
        for p, lines in law.sources.items():
            self.lines[self._norm(p)] = lines
        for m in law.modules:
            path = self._norm(m.path)
            self.statements[path] = list(m.statements)
            for s in m.statements:
                self._statement(s, path)

    def _norm(self, p: str) -> str:
        got = self.paths.get(p)
        if got is None:
            got = self.paths[p] = norm(p)
        return got

    def _add(self, o: Occ) -> None:
        self.by_line[(o.path, o.line)].append(o)
        self.refs[(o.kind, o.name)].append(o)

    def _literal(self, lit: ast.Literal, path: str, head: bool = False) -> None:
        a, s = lit.atom, lit.atom.span
        self._add(Occ(PRED, a.pred, path, s.line, s.col, s.col + len(a.pred), min(s.col, lit.span.col),
                      s.end_col, False, head))

    def text(self, path: str, line: int) -> str:
        """Line ``line`` (1-based) of ``path`` as analysed ("" when there is none)."""
        lines = self.lines.get(path)
        return lines[line - 1] if lines is not None and 0 < line <= len(lines) else ""

    def _statement(self, s: ast.Statement, path: str) -> None:
        cls = s.__class__
        if cls is ast.Rule:
            ls = s.label_span
            self._add(Occ(RULE, s.label, path, ls.line, ls.col, ls.end_col, ls.col, ls.end_col, True))
            self.rules.setdefault(s.label, s)
            self.rule_path.setdefault(s.label, path)
            for b in s.body:
                self._literal(b.literal, path)
            for h in s.head:
                self._literal(h, path, True)
        elif cls is ast.Superiority:
            for name, sp in ((s.stronger, s.stronger_span), (s.weaker, s.weaker_span)):
                self._add(Occ(RULE, name, path, sp.line, sp.col, sp.end_col, sp.col, sp.end_col))
        elif cls is ast.Fact:
            self._literal(s.literal, path, True)
        elif cls is ast.Conflict:
            for lit in s.literals:
                self._literal(lit, path)
        elif cls is ast.PredDecl:
            for sig in s.signatures:
                sp = sig.span
                self._add(Occ(PRED, sig.pred, path, sp.line, sp.col, sp.col + len(sig.pred), sp.col,
                              sp.end_col, True))
                text = self.text(path, sp.line)
                start = sp.col - 1 + len(sig.pred)
                for m in _IDENT.finditer(text, start, sp.end_col - 1):
                    self._add(Occ(DOMAIN, m.group(), path, sp.line, m.start() + 1, m.end() + 1,
                                  m.start() + 1, m.end() + 1))
        elif cls is ast.Domain:
            sp = s.span
            m = _DOMAIN_NAME.match(self.text(path, sp.line), sp.col - 1)
            if m is not None:
                self._add(Occ(DOMAIN, s.name, path, sp.line, m.start(1) + 1, m.end(1) + 1, m.start(1) + 1,
                              m.end(1) + 1, True))
        elif cls is ast.Include:
            sp = s.span
            target = norm(Path(path).parent / s.path)
            self._add(Occ(INCLUDE, target, path, sp.line, sp.col, sp.end_col, sp.col, sp.end_col))

    # -- look-ups ---------------------------------------------------------------------------
    def at(self, path: str, line: int, col: int) -> Occ | None:
        """The occurrence at 1-based ``line``/``col`` of ``path`` (the narrowest one covering it;
        a cursor just after a name counts as on it)."""
        best: Occ | None = None
        for o in self.by_line.get((path, line), ()):
            if o.ext_col <= col <= o.ext_end and (col < o.ext_end or o.col <= col <= o.end):
                if best is None or (o.ext_end - o.ext_col) < (best.ext_end - best.ext_col):
                    best = o
        return best

    def occurrences(self, kind: str, name: str) -> list[Occ]:
        return self.refs.get((kind, name), [])

    def definitions(self, kind: str, name: str) -> list[Occ]:
        return [o for o in self.occurrences(kind, name) if o.is_def]

    def rule_at_line(self, path: str, line: int) -> ast.Rule | None:
        """The rule whose statement is on ``line`` of ``path``, if any."""
        for o in self.by_line.get((path, line), ()):
            if o.kind == RULE and o.is_def:
                return self.rules.get(o.name)
        return None

    def predicates(self) -> list[str]:
        return sorted({name for kind, name in self.refs if kind == PRED})


@dataclass
class Analysis:
    """One run of the front end rooted at ``root``, with its index."""

    root: str
    law: Lawset
    index: Index
    seconds: float
    files: frozenset[str] = field(default_factory=frozenset)
    _cache: dict[str, object] = field(default_factory=dict, repr=False)

    def cached(self, key: str, make):  # noqa: ANN001, ANN201 - a memo of derived values
        """``make()``, computed once per analysis (with the cyclic collector off, as the index)."""
        if key not in self._cache:
            with _no_gc():
                self._cache[key] = make()
        return self._cache[key]


def analyse_buffers(root: str | Path, buffers: Mapping[str, str], max_bytes: int = MAX_FILE_BYTES,
                    limits: Limits = DEFAULT_LIMITS) -> Analysis:
    """Analyse the lawset rooted at ``root``; files in ``buffers`` (by :func:`norm`) are read from
    there.  Never raises on bad input: problems are the lawset's diagnostics.

    Meant for the server's process: it ends with ``gc.freeze()`` (see :func:`collect_frozen`)."""
    t0 = time.perf_counter()
    with _no_gc():
        with _buffers_read(buffers, max_bytes):
            law = lawset.analyse(Path(root), limits=limits)
        index = Index(law)
        # The new lawset is the bulk of the heap and lives until the next edit: without this the
        # first collection after it would trace all of it (and again as it ages).  Frozen objects
        # are still freed when the next analysis replaces them (reference counting); the rare
        # cycles among them are collected by collect_frozen().
        gc.freeze()
    return Analysis(norm(root), law, index, time.perf_counter() - t0, frozenset(index.lines))


_INCLUDE_LINE = re.compile(r'^[ \t]*include[ \t]+"((?:[^"\\\n]|\\.)*)"', re.MULTILINE)


def included_names(text: str) -> list[str]:
    """The paths named by the ``include`` lines of a file's text (cheap: no parse), relative to it."""
    from ddlc.lang.syntax import unquote

    return [unquote(f'"{m.group(1)}"') for m in _INCLUDE_LINE.finditer(text)]


def lawset_files(folders: Sequence[str], limit: int = 2000) -> list[str]:
    """The ``.ddl`` files under the workspace folders (hidden and virtual-environment folders
    skipped), at most ``limit`` of them."""
    out: list[str] = []
    for top in folders:
        for dirpath, dirnames, filenames in os.walk(top):
            dirnames[:] = [d for d in dirnames if not d.startswith(".") and d not in ("node_modules",
                                                                                     "__pycache__")]
            for f in filenames:
                if f.endswith(".ddl"):
                    out.append(norm(os.path.join(dirpath, f)))
                    if len(out) >= limit:
                        return out
    return out
