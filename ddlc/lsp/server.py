"""The pygls language server behind ``ddlc lsp``: protocol types in, :mod:`ddlc.lsp.features` answers out.

Diagnostics are published on open, change and save, for the changed file and for every open or
workspace file that includes it.  Changes are debounced per file: the first change after a quiet
spell is analysed at once, later ones at most once per ``debounceMs`` (default 100 ms), and the
last edit is always analysed.  A request about a file with a change still waiting is answered
after analysing it, so an answer never describes older text than the request's.

``initializationOptions`` (all optional): ``debounceMs`` and ``maxFileBytes`` (buffers and files
larger than this get an E002 diagnostic instead of an analysis; default 64 MiB).
"""

from __future__ import annotations

import asyncio
import logging
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lsprotocol import types as t
from pygls.exceptions import JsonRpcInvalidParams, JsonRpcInvalidRequest
from pygls.lsp.server import LanguageServer
from pygls.uris import from_fs_path, to_fs_path

from ddlc import __version__
from ddlc.errors import DdlcError
from ddlc.lang.lawset import MAX_FILE_BYTES
from ddlc.lsp import features as f
from ddlc.lsp.index import (
    PRED,
    RULE,
    Analysis,
    analyse_buffers,
    collect_frozen,
    included_names,
    lawset_files,
    norm,
)

log = logging.getLogger("ddlc.lsp")

#: The custom request: ``{"uri": ..., "facts": ["sign(red)", ...], "engine": "native", "all": false}``
#: -> the object ``ddlc reason --format json`` prints (only the proved tags unless ``all``), plus
#: ``unknown_facts``.
REASON = "ddlc/reason"
#: At most this many files that include a changed file are re-analysed with it.
MAX_INCLUDERS = 50
#: After this many analyses, cyclic garbage among frozen objects is collected (index.collect_frozen).
COLLECT_EVERY = 64

_SYMBOL_KINDS = {RULE: t.SymbolKind.Function, PRED: t.SymbolKind.Interface, "input": t.SymbolKind.Event,
                 "domain": t.SymbolKind.Enum}
_ITEM_KINDS = {RULE: t.CompletionItemKind.Function, PRED: t.CompletionItemKind.Interface,
               "const": t.CompletionItemKind.Constant, "keyword": t.CompletionItemKind.Keyword}


def _option(options: Any, name: str, default: Any) -> Any:
    if isinstance(options, dict):
        return options.get(name, default)
    return getattr(options, name, default)


class DdlcServer(LanguageServer):
    """The server's state: one :class:`~ddlc.lsp.index.Analysis` per analysed root file."""

    def __init__(self) -> None:
        super().__init__("ddlc", __version__, text_document_sync_kind=t.TextDocumentSyncKind.Incremental)
        self.analyses: dict[str, Analysis] = {}
        self.pending: dict[str, asyncio.TimerHandle] = {}
        self.last_run: dict[str, float] = {}
        self.debounce = 0.1
        self.max_bytes = MAX_FILE_BYTES
        self.folder_files: list[str] = []
        self._includes: dict[str, tuple[float, list[str]]] = {}
        self._lines: dict[str, tuple[int | None, Sequence[str]]] = {}
        self._analysed = 0
        self._open: tuple[tuple[str, ...], dict[str, str]] = ((), {})

    # -- documents and paths -----------------------------------------------------------------
    def open_paths(self) -> dict[str, str]:
        """Open buffers: norm(path) -> uri (recomputed when the set of open documents changes)."""
        uris = tuple(self.workspace.text_documents)
        if self._open[0] != uris:
            out = {}
            for uri in uris:
                p = to_fs_path(uri)
                if p is not None:
                    out[norm(p)] = uri
            self._open = (uris, out)
        return self._open[1]

    def buffers(self) -> dict[str, str]:
        return {p: self.workspace.text_documents[u].source for p, u in self.open_paths().items()}

    def uri(self, path: str) -> str:
        return self.open_paths().get(path) or from_fs_path(path) or path

    def lines(self, path: str) -> Sequence[str]:
        """The current lines of a file: its buffer if open, else the last analysed text."""
        uri = self.open_paths().get(path)
        if uri is not None:
            doc = self.workspace.text_documents[uri]
            got = self._lines.get(uri)
            if got is None or got[0] != doc.version:
                got = self._lines[uri] = (doc.version, doc.source.split("\n"))
            return got[1]
        for a in self.analyses.values():
            if path in a.index.lines:
                return a.index.lines[path]
        return []

    # -- positions ---------------------------------------------------------------------------
    def _pos(self, lines: Sequence[str], line: int, col: int) -> t.Position:
        """Server (1-based line and column in code points) -> client position."""
        if line <= 0:
            return t.Position(0, 0)
        text = lines[line - 1] if line - 1 < len(lines) else ""
        c = max(col - 1, 0)
        if text.isascii():
            return t.Position(line - 1, c)
        return t.Position(line - 1, self.workspace.position_codec.client_num_units(text[:c]))

    def range(self, where: f.Loc, lines: Sequence[str] | None = None) -> t.Range:
        lines = self.lines(where.path) if lines is None else lines
        return t.Range(self._pos(lines, where.line, where.col), self._pos(lines, where.line, where.end))

    def location(self, where: f.Loc) -> t.Location:
        return t.Location(self.uri(where.path), self.range(where))

    def server_pos(self, uri: str, pos: t.Position) -> tuple[str, int, int]:
        """Client position in ``uri`` -> (norm path, 1-based line, 1-based column in code points)."""
        path = norm(to_fs_path(uri) or uri)
        lines = self.lines(path)
        text = lines[pos.line] if pos.line < len(lines) else ""
        if text.isascii():
            return path, pos.line + 1, pos.character + 1
        got = self.workspace.position_codec.position_from_client_units([text], t.Position(0, pos.character))
        return path, pos.line + 1, got.character + 1

    # -- analysis ----------------------------------------------------------------------------
    def includes_of(self, path: str, buffers: dict[str, str]) -> list[str]:
        """The files ``path`` includes directly (from its buffer, or its text on disk, cached)."""
        text = buffers.get(path)
        if text is None:
            try:
                st = os.stat(path)
            except OSError:
                return []
            got = self._includes.get(path)
            if got is not None and got[0] == st.st_mtime:
                return got[1]
            try:
                text = Path(path).read_text(encoding="utf-8") if st.st_size <= self.max_bytes else ""
            except (OSError, UnicodeDecodeError):
                text = ""
            names = [norm(Path(path).parent / n) for n in included_names(text)]
            self._includes[path] = (st.st_mtime, names)
            return names
        return [norm(Path(path).parent / n) for n in included_names(text)]

    def includers(self, path: str, buffers: dict[str, str]) -> list[str]:
        """Open and workspace files that include ``path``, directly or not (at most MAX_INCLUDERS)."""
        candidates = set(buffers) | set(self.folder_files) | set(self.analyses)
        up: dict[str, list[str]] = {}
        for c in candidates:
            for target in self.includes_of(c, buffers):
                up.setdefault(target, []).append(c)
        seen: dict[str, None] = {}
        work = [path]
        while work and len(seen) < MAX_INCLUDERS:
            for c in up.get(work.pop(), ()):
                if c != path and c not in seen:
                    seen[c] = None
                    work.append(c)
        return list(seen)

    def analyse(self, root: str, buffers: dict[str, str] | None = None) -> Analysis:
        self.analyses.pop(root, None)  # freed before the new one is built
        a = analyse_buffers(root, self.buffers() if buffers is None else buffers, self.max_bytes)
        self.analyses[root] = a
        self._analysed += 1
        if self._analysed % COLLECT_EVERY == 0:
            collect_frozen()
        log.info("analysed %s in %.1f ms", root, a.seconds * 1000)
        return a

    def run(self, path: str) -> None:
        """Analyse ``path`` and the files that include it; publish their diagnostics."""
        handle = self.pending.pop(path, None)
        if handle is not None:
            handle.cancel()
        self.last_run[path] = time.monotonic()
        buffers = self.buffers()
        for root in [path, *self.includers(path, buffers)]:
            try:
                self.publish(self.analyse(root, buffers))
            except Exception as e:  # noqa: BLE001 - the server outlives any one bad analysis
                log.exception("analysis of %s failed", root)
                self.window_log_message(t.LogMessageParams(t.MessageType.Error, f"ddlc: analysis of {root} "
                                                           f"failed: {type(e).__name__}: {e}"))

    def schedule(self, path: str) -> None:
        if path in self.pending:
            return
        wait = self.last_run.get(path, -1e9) + self.debounce - time.monotonic()
        self.pending[path] = asyncio.get_running_loop().call_later(max(wait, 0.0), self.run, path)

    def current(self, uri: str) -> Analysis:
        """The analysis rooted at ``uri``'s file, brought up to date with its buffer."""
        path = norm(to_fs_path(uri) or uri)
        if path in self.pending or path not in self.analyses:
            self.run(path)
        return self.analyses[path]

    def covering(self, path: str) -> list[Analysis]:
        """Every analysis that read ``path`` (its own first)."""
        own = [self.analyses[path]] if path in self.analyses else []
        return own + [a for r, a in self.analyses.items() if r != path and path in a.files]

    def publish(self, a: Analysis) -> None:
        uri = self.uri(a.root)
        lines = a.index.lines.get(a.root, [])
        out = []
        for d, where, rel in f.file_diagnostics(a):
            data: dict[str, str] = {}
            if (s := f.suggestion(d)) is not None:
                data["suggest"] = s
            info = [t.DiagnosticRelatedInformation(self.location(w), note) for w, note in rel]
            out.append(t.Diagnostic(
                range=self.range(where, lines), message=f.message(d), code=d.code, source="ddlc",
                severity=t.DiagnosticSeverity.Error if d.is_error else t.DiagnosticSeverity.Warning,
                related_information=info or None, data=data or None))
        doc = self.workspace.text_documents.get(uri)
        self.text_document_publish_diagnostics(t.PublishDiagnosticsParams(
            uri=uri, diagnostics=out, version=doc.version if doc is not None else None))


server = DdlcServer()


@server.feature(t.INITIALIZE)
def initialize(ls: DdlcServer, params: t.InitializeParams) -> None:
    opts = params.initialization_options or {}
    ls.debounce = float(_option(opts, "debounceMs", 100)) / 1000
    ls.max_bytes = int(_option(opts, "maxFileBytes", MAX_FILE_BYTES))
    folders = [to_fs_path(w.uri) for w in params.workspace_folders or []]
    if not folders and params.root_uri:
        folders = [to_fs_path(params.root_uri)]
    ls.folder_files = lawset_files([p for p in folders if p])


@server.feature(t.TEXT_DOCUMENT_DID_OPEN)
def did_open(ls: DdlcServer, params: t.DidOpenTextDocumentParams) -> None:
    ls.schedule(norm(to_fs_path(params.text_document.uri) or params.text_document.uri))


@server.feature(t.TEXT_DOCUMENT_DID_CHANGE)
def did_change(ls: DdlcServer, params: t.DidChangeTextDocumentParams) -> None:
    ls.schedule(norm(to_fs_path(params.text_document.uri) or params.text_document.uri))


@server.feature(t.TEXT_DOCUMENT_DID_SAVE)
def did_save(ls: DdlcServer, params: t.DidSaveTextDocumentParams) -> None:
    ls.schedule(norm(to_fs_path(params.text_document.uri) or params.text_document.uri))


@server.feature(t.TEXT_DOCUMENT_DID_CLOSE)
def did_close(ls: DdlcServer, params: t.DidCloseTextDocumentParams) -> None:
    path = norm(to_fs_path(params.text_document.uri) or params.text_document.uri)
    handle = ls.pending.pop(path, None)
    if handle is not None:
        handle.cancel()
    ls.analyses.pop(path, None)
    ls._lines.pop(params.text_document.uri, None)
    ls.text_document_publish_diagnostics(t.PublishDiagnosticsParams(params.text_document.uri, []))
    for root in ls.includers(path, ls.buffers()):  # they read the file from disk now
        if root in ls.analyses:
            ls.schedule(root)


@server.feature(t.TEXT_DOCUMENT_HOVER)
def hover(ls: DdlcServer, params: t.HoverParams) -> t.Hover | None:
    a = ls.current(params.text_document.uri)
    path, line, col = ls.server_pos(params.text_document.uri, params.position)
    for cand in ls.covering(path) or [a]:
        got = f.hover(cand, path, line, col)
        if got is not None:
            text, where = got
            return t.Hover(t.MarkupContent(t.MarkupKind.Markdown, text), ls.range(where))
    return None


@server.feature(t.TEXT_DOCUMENT_DEFINITION)
def definition(ls: DdlcServer, params: t.DefinitionParams) -> list[t.Location]:
    ls.current(params.text_document.uri)
    path, line, col = ls.server_pos(params.text_document.uri, params.position)
    for cand in ls.covering(path):
        got = f.definition(cand, path, line, col)
        if got:
            return [ls.location(w) for w in got]
    return []


def _symbol(ls: DdlcServer, uri: str, pos: t.Position) -> tuple[str, list[Analysis], Any]:
    ls.current(uri)
    path, line, col = ls.server_pos(uri, pos)
    analyses = ls.covering(path)
    return path, analyses, f.symbol_at(analyses, path, line, col)


@server.feature(t.TEXT_DOCUMENT_REFERENCES)
def references(ls: DdlcServer, params: t.ReferenceParams) -> list[t.Location]:
    _, analyses, o = _symbol(ls, params.text_document.uri, params.position)
    if o is None or o.kind not in (RULE, PRED, "domain"):
        return []
    found = f.references(analyses, o.kind, o.name, params.context.include_declaration)
    return [ls.location(w) for w in found]


@server.feature(t.TEXT_DOCUMENT_PREPARE_RENAME)
def prepare_rename(ls: DdlcServer, params: t.PrepareRenameParams) -> t.PrepareRenamePlaceholder | None:
    _, _, o = _symbol(ls, params.text_document.uri, params.position)
    if o is None or o.kind not in (RULE, PRED):
        return None
    return t.PrepareRenamePlaceholder(ls.range(f.Loc(o.path, o.line, o.col, o.end)), o.name)


@server.feature(t.TEXT_DOCUMENT_RENAME, t.RenameOptions(prepare_provider=True))
def rename(ls: DdlcServer, params: t.RenameParams) -> t.WorkspaceEdit | None:
    _, analyses, o = _symbol(ls, params.text_document.uri, params.position)
    if o is None or o.kind not in (RULE, PRED):
        raise JsonRpcInvalidRequest("nothing to rename here: place the cursor on a rule label or a predicate")
    problem = f.rename_error(o.kind, params.new_name)
    if not problem and o.kind == RULE and params.new_name != o.name and any(
            params.new_name in a.index.rules for a in analyses):
        problem = f"cannot rename to {params.new_name!r}: a rule of that label exists (E101 would follow)"
    if problem:
        raise JsonRpcInvalidParams(problem)
    changes: dict[str, list[t.TextEdit]] = {}
    for w in f.references(analyses, o.kind, o.name):
        changes.setdefault(ls.uri(w.path), []).append(t.TextEdit(ls.range(w), params.new_name))
    return t.WorkspaceEdit(changes=changes)


@server.feature(t.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
def document_symbol(ls: DdlcServer, params: t.DocumentSymbolParams) -> list[t.DocumentSymbol]:
    a = ls.current(params.text_document.uri)
    out = []
    for s in f.document_symbols(a, a.root):
        r = ls.range(s.where)
        out.append(t.DocumentSymbol(name=s.name, kind=_SYMBOL_KINDS[s.kind], range=r, selection_range=r,
                                    detail=s.detail))
    return out


@server.feature(t.WORKSPACE_SYMBOL)
def workspace_symbol(ls: DdlcServer, params: t.WorkspaceSymbolParams) -> list[t.WorkspaceSymbol]:
    covered = {p for a in ls.analyses.values() for p in a.files}
    buffers = ls.buffers()
    for p in ls.folder_files:
        if p not in covered:
            a = ls.analyse(p, buffers)
            covered |= a.files
    return [t.WorkspaceSymbol(name=s.name, kind=_SYMBOL_KINDS[s.kind], location=ls.location(s.where),
                              container_name=os.path.basename(s.where.path))
            for s in f.workspace_symbols(list(ls.analyses.values()), params.query)]


@server.feature(t.TEXT_DOCUMENT_FORMATTING)
def formatting(ls: DdlcServer, params: t.DocumentFormattingParams) -> list[t.TextEdit]:
    doc = ls.workspace.get_text_document(params.text_document.uri)
    new = f.formatted(doc.source, doc.path)
    if new is None:
        ls.window_show_message(t.ShowMessageParams(t.MessageType.Warning,
                                                   f"{doc.filename}: not formatted (syntax errors)"))
        return []
    if new == doc.source:
        return []
    end = t.Position(len(doc.source.split("\n")), 0)
    return [t.TextEdit(t.Range(t.Position(0, 0), end), new)]


@server.feature(t.TEXT_DOCUMENT_CODE_ACTION,
                t.CodeActionOptions(code_action_kinds=[t.CodeActionKind.QuickFix]))
def code_action(ls: DdlcServer, params: t.CodeActionParams) -> list[t.CodeAction]:
    uri = params.text_document.uri
    a = ls.current(uri)
    out: list[t.CodeAction] = []
    for d in params.context.diagnostics:
        if d.source != "ddlc":
            continue
        path, line, col = ls.server_pos(uri, d.range.start)
        _, _, end = ls.server_pos(uri, d.range.end)
        lines = ls.lines(path)
        text = lines[line - 1] if 0 < line <= len(lines) else ""
        new = _option(d.data or {}, "suggest", None)
        if new:
            got = f.misspelt(text, col, end if d.range.end.line == d.range.start.line else len(text) + 1,
                             d.message, new)
            if got is not None:
                where = f.Loc(path, line, got[0], got[1])
                old = text[got[0] - 1: got[1] - 1]
                out.append(t.CodeAction(
                    title=f"Replace '{old}' with '{new}'", kind=t.CodeActionKind.QuickFix, diagnostics=[d],
                    is_preferred=True,
                    edit=t.WorkspaceEdit(changes={uri: [t.TextEdit(ls.range(where), new)]})))
        code = str(d.code or "")
        if code.startswith("W"):
            rule = f.allow_target(a.index, path, line, col)
            if rule is not None:
                where, new_text = f.allow_edit(a.index, rule, code)
                change = {ls.uri(where.path): [t.TextEdit(ls.range(where), new_text)]}
                out.append(t.CodeAction(title=f"Allow {code} on rule {rule.label} (@allow {code})",
                                        kind=t.CodeActionKind.QuickFix, diagnostics=[d],
                                        edit=t.WorkspaceEdit(changes=change)))
    return out


@server.feature(t.TEXT_DOCUMENT_COMPLETION, t.CompletionOptions(trigger_characters=[">", "<", "(", ","]))
def completion(ls: DdlcServer, params: t.CompletionParams) -> t.CompletionList:
    uri = params.text_document.uri
    a = ls.current(uri)
    path, line, col = ls.server_pos(uri, params.position)
    lines = ls.lines(path)
    before = lines[line - 1][: col - 1] if 0 < line <= len(lines) else ""
    items = [t.CompletionItem(label=i.label, kind=_ITEM_KINDS.get(i.kind, t.CompletionItemKind.Text),
                              detail=i.detail) for i in f.completions(a, before)]
    return t.CompletionList(is_incomplete=len(items) >= f.MAX_ITEMS, items=items)


@server.feature(REASON)
def reason(ls: DdlcServer, params: Any) -> dict:
    uri = _option(params, "uri", None)
    if not isinstance(uri, str):
        raise JsonRpcInvalidParams(f"{REASON} needs a 'uri' (the lawset's document)")
    facts = _option(params, "facts", []) or []
    if not isinstance(facts, (list, tuple)) or not all(isinstance(x, str) for x in facts):
        raise JsonRpcInvalidParams(f"{REASON}: 'facts' is a list of literal strings such as \"sign(red)\"")
    a = ls.current(uri)
    try:
        return f.reason(a, list(facts), str(_option(params, "engine", "native")),
                        bool(_option(params, "all", False)))
    except (DdlcError, ImportError, ValueError) as e:
        raise JsonRpcInvalidParams(f"{REASON}: {getattr(e, 'message', None) or e}") from None


def serve() -> None:
    """Serve over stdin/stdout until the client says exit."""
    server.start_io()
