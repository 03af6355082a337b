"""``ddlc lsp``: the language server for lawsets over stdio (needs the ``ddlc[lsp]`` extra)."""

from __future__ import annotations

from pathlib import Path

import typer

from ddlc.cli.apps import app
from ddlc.errors import DdlcError

EXTRA = "pip install 'ddlc[lsp]'"


@app.command()
def lsp(
    stdio: bool = typer.Option(False, "--stdio", help="Accepted as clients pass it (VS Code); "
                               "stdin/stdout is the only transport."),
    log: Path | None = typer.Option(None, "--log", help="Append the server's log to this file."),
) -> None:
    """Run the Language Server Protocol server for .ddl files over stdio (editors start it:
    diagnostics, hover, definition, references, rename, symbols, formatting, code actions,
    completion and the ``ddlc/reason`` request; docs/editors.md)."""
    try:  # pygls is imported here, never when the CLI starts
        from ddlc.lsp.server import serve
    except ImportError as e:
        if (e.name or "").split(".")[0] == "ddlc":
            raise
        missing = (e.name or "pygls").split(".")[0]
        raise DdlcError(f"the language server needs {missing}, which is not installed: {EXTRA}") from None
    if log is not None:
        import logging

        logging.basicConfig(filename=log, level=logging.INFO,
                            format="%(asctime)s %(name)s %(levelname)s %(message)s")
    serve()
