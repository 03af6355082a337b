"""``ddlc convert``: lawsets between ddlc text (``.ddl``) and SPINdle's DFL (``.dfl``)."""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path

import typer

from ddlc.cli.apps import app


class To(str, Enum):
    ddl = "ddl"
    dfl = "dfl"


def convert_lawset(src: Path, kind: str) -> str:
    """The lawset ``src`` (``.ddl`` or ``.dfl``) as ``kind`` text: ``ddl`` (a ``.dfl`` read line
    for line) or ``dfl`` (the ground theory)."""
    from ddlc.errors import DdlcError
    from ddlc.lang.dfl import DflError, dfl_to_ddl, theory_to_dfl
    from ddlc.lang.lawset import load_lawset, read_source

    if kind == "dfl":
        try:
            return theory_to_dfl(load_lawset(src).theory)
        except DflError as e:
            raise DflError(e.message, where=str(src)) from None
    if src.suffix != ".dfl":
        raise DdlcError(f"convert: {src} is ddlc text already; write a .dfl (or --to dfl)")
    raw, problem = read_source(src)
    if problem is not None:
        raise DdlcError(problem.message, where=str(src))
    text, problems = dfl_to_ddl(str(raw))
    if problems:
        line, msg = problems[0]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise DflError(msg + more, where=f"{src}:{line}")
    load_lawset(src)  # the result must be a valid lawset (errors name the .dfl lines)
    return text


@app.command()
def convert(
    src: Path = typer.Argument(..., help="The lawset to convert (.ddl or .dfl)."),
    dst: str = typer.Argument(..., help="The file to write (.ddl or .dfl); '-' writes to stdout."),
    to: To = typer.Option(None, "--to", help="Output format (default: DST's suffix; for '-' the other one)."),
) -> None:
    """Convert a lawset between ddlc text and SPINdle's DFL theory format (by the suffixes).

    A .dfl file becomes ddlc text line for line; a lawset becomes its ground theory in DFL.
    What one format cannot say the same way (modes other than O/P/F, conflicts, (x) chains,
    ~[O]a) is refused with its line.  Exit code 0 on success, 1 on a bad or untranslatable file.
    """
    from ddlc.errors import DdlcError

    if to is not None:
        kind = to.value
    elif dst == "-":
        kind = "ddl" if src.suffix == ".dfl" else "dfl"
    elif Path(dst).suffix in (".ddl", ".dfl"):
        kind = Path(dst).suffix[1:]
    else:
        raise DdlcError(f"convert: cannot tell the output format of {dst!r}: name a .ddl or .dfl file,"
                        " or give --to")
    text = convert_lawset(src, kind)
    if dst == "-":
        sys.stdout.write(text)
    else:
        from ddlc.files import write_text  # atomic: nothing under dst unless complete

        write_text(dst, text, "convert: output")
