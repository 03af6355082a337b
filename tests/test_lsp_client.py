"""A real LSP client for the ``ddlc lsp`` tests and benchmark: pytest-lsp's client, started on a
``python -m ddlc lsp`` subprocess, with helpers to open and edit documents and await diagnostics."""

from __future__ import annotations

import asyncio
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

pytest.importorskip("pytest_lsp", reason="pytest-lsp is not installed (the test extra)")

from lsprotocol import types as t  # noqa: E402
from pygls.uris import from_fs_path  # noqa: E402
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
PAPER = REPO / "lawsets" / "paper.ddl"


def server_config(*args: str) -> ClientServerConfig:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    return ClientServerConfig(server_command=[sys.executable, "-m", "ddlc", "lsp", *args], server_env=env)


async def start(root: Path, options: dict | None = None, args: tuple[str, ...] = ()) -> LanguageClient:
    """A client connected to a fresh server (``ddlc lsp ARGS``), initialised on the folder ``root``."""
    client = await server_config(*args).start()
    await client.initialize_session(t.InitializeParams(
        capabilities=client_capabilities("visual-studio-code"),
        workspace_folders=[t.WorkspaceFolder(from_fs_path(str(root)), root.name)],
        initialization_options={"debounceMs": 0, **(options or {})}))
    return client


def uri(path: Path) -> str:
    return from_fs_path(str(path))


async def diagnostics(client: LanguageClient, doc: str, until: Callable[[Sequence[t.Diagnostic]], bool],
                      timeout: float = 30.0) -> Sequence[t.Diagnostic]:
    """The diagnostics of ``doc`` once they satisfy ``until`` (waiting for publications)."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while True:
        got = client.diagnostics.get(doc)
        if got is not None and until(got):
            return list(got)
        left = deadline - loop.time()
        if left <= 0:
            raise AssertionError(f"no diagnostics of {doc} as expected within {timeout} s; last: {got}")
        try:
            await asyncio.wait_for(client.wait_for_notification(t.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS), left)
        except TimeoutError:
            pass


def open_doc(client: LanguageClient, path: Path, text: str | None = None, version: int = 1) -> str:
    u = uri(path)
    client.diagnostics.pop(u, None)
    client.text_document_did_open(t.DidOpenTextDocumentParams(
        t.TextDocumentItem(uri=u, language_id="ddl", version=version,
                           text=path.read_text(encoding="utf-8") if text is None else text)))
    return u


def replace_all(client: LanguageClient, doc: str, text: str, version: int) -> None:
    """A whole-document change (as a client without incremental sync sends it)."""
    client.text_document_did_change(t.DidChangeTextDocumentParams(
        text_document=t.VersionedTextDocumentIdentifier(uri=doc, version=version),
        content_changes=[t.TextDocumentContentChangeWholeDocument(text=text)]))


def edit(client: LanguageClient, doc: str, rng: t.Range, text: str, version: int) -> None:
    """An incremental change: ``rng`` replaced by ``text``."""
    client.text_document_did_change(t.DidChangeTextDocumentParams(
        text_document=t.VersionedTextDocumentIdentifier(uri=doc, version=version),
        content_changes=[t.TextDocumentContentChangePartial(range=rng, text=text)]))


def pos(text: str, needle: str, offset: int = 0, occurrence: int = 0) -> t.Position:
    """The position of the ``occurrence``-th ``needle`` in ``text`` (plus ``offset`` characters)."""
    i = -1
    for _ in range(occurrence + 1):
        i = text.index(needle, i + 1)
    i += offset
    line = text.count("\n", 0, i)
    return t.Position(line, i - (text.rfind("\n", 0, i) + 1))


def apply_edits(text: str, edits: Sequence[t.TextEdit]) -> str:
    """``text`` with LSP text edits applied (positions in UTF-16 units equal code points here)."""
    lines = text.split("\n")

    def offset(p: t.Position) -> int:
        if p.line >= len(lines):
            return len(text)
        return sum(len(x) + 1 for x in lines[: p.line]) + p.character

    for e in sorted(edits, key=lambda e: (e.range.start.line, e.range.start.character), reverse=True):
        a, b = offset(e.range.start), offset(e.range.end)
        text = text[:a] + e.new_text + text[b:]
    return text
