"""``ddlc convert``: lawsets between ddlc text (``.ddl``) and SPINdle's DFL (``.dfl``)."""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path

import typer

from ddlc.cli.app import app


class To(str, Enum):
    ddl = "ddl"
    dfl = "dfl"


@app.command()
def convert(
    src: Path = typer.Argument(..., help="The lawset to convert (.ddl or .dfl)."),
    dst: str = typer.Argument(..., help="The file to write (.ddl or .dfl); '-' writes to stdout."),
    to: To = typer.Option(None, "--to", help="Output format when DST is '-' (default: the other one)."),
) -> None:
    """Convert a lawset between ddlc text and SPINdle's DFL theory format (by the suffixes).

    A .dfl file becomes ddlc text line for line; a lawset becomes its ground theory in DFL.
    What one format cannot say the same way (modes other than O/P/F, conflicts, (x) chains,
    ~[O]a) is refused with its line.  Exit code 0 on success, 1 on a bad or untranslatable file.
    """
    from ddlc.lang.dfl import convert as run

    if dst == "-":
        kind = to.value if to is not None else ("ddl" if src.suffix == ".dfl" else "dfl")
        sys.stdout.write(run(src, None if kind == "ddl" else Path("stdout.dfl"), write=False))
        return
    run(src, Path(dst))
