"""One way to print results and errors, shared by every command.

- ``--format table|json|csv`` (``--json`` is kept as an alias of ``--format json``); CSV is one
  tidy table (``--table NAME`` picks one where a command has several);
- every JSON document carries ``"schema": "ddlc.<name>/<version>"``;
- tables fit the terminal (80 columns when output is not a terminal): compact borders, labels
  are never parsed as markup, cells wrap only at spaces;
- errors and warnings are one line on stderr (never hard-wrapped, so paths stay greppable).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from enum import Enum
from typing import TYPE_CHECKING, Any

from ddlc.cli.params import Param

if TYPE_CHECKING:  # rich is imported where a table or a styled line is printed (start-up)
    from rich.console import Console
    from rich.table import Table

from ddlc.errors import DdlcError

Rows = tuple[list[str], list[list[str]]]
_SCHEMA = re.compile(r"^ddlc\.[a-z][a-z0-9_.-]*/[0-9]+$")


class Format(str, Enum):
    table = "table"
    json = "json"
    csv = "csv"


class TableJson(str, Enum):
    """The formats of a command whose result is no table of rows (an explanation, a report)."""

    table = "table"
    json = "json"


FORMAT_P = Param("fmt", Format | None, None, ("--format",), "Output format: table (default), json or csv.")
FORMAT_TJ_P = Param("fmt", TableJson | None, None, ("--format",), "Output format: table (default) or json.")
JSON_P = Param("as_json", bool, False, ("--json",), "Alias of --format json.")
PROGRESS_P = Param("show_progress", bool | None, None, ("--progress/--no-progress",),
                   "A progress bar with ETA on stderr (default: on a terminal, for inputs over 8 MB).")
#: the typer options of the parameters above (``FORMAT``, ``FORMAT_TJ``, ``JSON``, ``PROGRESS``),
#: made on first use: a command run without typer never imports it
_TYPER = {"FORMAT": FORMAT_P, "FORMAT_TJ": FORMAT_TJ_P, "JSON": JSON_P, "PROGRESS": PROGRESS_P}


def __getattr__(name: str) -> Any:
    if name in _TYPER:
        info = globals()[name] = _TYPER[name].typer_info()
        return info
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def pick(fmt: Format | TableJson | None, as_json: bool,
         allowed: Sequence[Format] = tuple(Format)) -> Format:
    """The output format from ``--format`` and its alias ``--json`` (which must agree)."""
    fmt = None if fmt is None else Format(fmt.value)
    if as_json and fmt not in (None, Format.json):
        raise DdlcError(f"--json contradicts --format {fmt.value}; give one of them")
    out = Format.json if as_json else (fmt or Format.table)
    if out not in allowed:
        names = ", ".join(f.value for f in allowed)
        raise DdlcError(f"--format {out.value} is not available here; expected one of: {names}")
    return out


# -- JSON --------------------------------------------------------------------------------------
def print_json(doc: Any, schema: str) -> None:
    """Print ``doc`` as JSON with its schema name and version (``ddlc.<name>/<n>``) first."""
    if not _SCHEMA.match(schema):
        raise ValueError(f"bad schema name {schema!r}: expected ddlc.<name>/<version>")
    if isinstance(doc, dict):
        found = doc.get("schema")
        if found is not None and found != schema:
            raise ValueError(f"document has schema {found!r}, not {schema!r}")
        doc = {"schema": schema, **{k: v for k, v in doc.items() if k != "schema"}}
    else:  # a bare list is wrapped, so that every document names its schema
        doc = {"schema": schema, "items": doc}
    import json  # here: a table or a CSV never needs it

    sys.stdout.write(json.dumps(_finite(doc), indent=2, ensure_ascii=False, allow_nan=False) + "\n")


def _finite(x: Any) -> Any:
    """NaN and infinities as ``null``: JSON has no such numbers (``NaN`` breaks strict readers)."""
    if isinstance(x, float):
        return x if x == x and x not in (float("inf"), float("-inf")) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


# -- tables ------------------------------------------------------------------------------------
def console() -> Console:
    """Standard output: the terminal's width (``COLUMNS`` if set; 80 when piped), no markup."""
    from rich.console import Console

    return Console(highlight=False, soft_wrap=False)


def _numeric(cells: Sequence[str]) -> bool:
    vals = [c for c in cells if c not in ("", "—", "-")]
    return bool(vals) and all(c[:1].isdigit() or c[:1] in "+-." for c in vals)


def fit_widths(rows: Rows, width: int, gap: int = 2) -> list[int] | None:
    """Column widths that fit ``width`` by wrapping cells at spaces only (never inside a
    word): the widest columns give way first, none below its longest word.  ``None`` when the
    table fits as it is (or cannot be made to fit)."""
    from rich.cells import cell_len

    header, body = rows
    cols = list(zip(header, *body, strict=True)) if body else [(h,) for h in header]
    natural = [max(cell_len(ln) for c in col for ln in c.split("\n")) for col in cols]
    minimal = [max((cell_len(w) for c in col for w in c.split()), default=1) for col in cols]
    avail = width - gap * (len(header) - 1)
    if sum(natural) <= avail:
        return None
    widths = list(natural)
    # first wrap the headers (one more header line), then the cells (one more line per row)
    cells = [max((cell_len(ln) for c in col[1:] for ln in c.split("\n")), default=0) for col in cols]
    for floor in ([max(m, c) for m, c in zip(minimal, cells, strict=True)], minimal):
        while sum(widths) > avail:
            slack = [w - f for w, f in zip(widths, floor, strict=True)]
            i = max(range(len(widths)), key=lambda j: (slack[j] > 0, widths[j]))
            if slack[i] <= 0:
                break  # every column is down to its floor
            widths[i] -= 1
    return widths


def make_table(rows: Rows, title: str | None = None, width: int | None = None) -> Table:
    """A compact rich table (two spaces between columns, a rule under the header): numeric
    columns right-aligned; fitted to ``width`` by wrapping cells at spaces, never in a word."""
    from rich import box
    from rich.table import Table
    from rich.text import Text

    header, body = rows
    t = Table(
        title=Text(title) if title else None,
        title_justify="left",
        title_style="bold",
        box=box.SIMPLE_HEAD,
        pad_edge=False,
        padding=(0, 1),
        collapse_padding=True,
        show_edge=False,
    )
    widths = fit_widths(rows, width) if width else None
    for i, h in enumerate(header):
        right = _numeric([r[i] for r in body])
        t.add_column(Text(h), justify="right" if right else "left", overflow="fold",
                     width=widths[i] if widths else None)
    for r in body:  # an all-empty row separates groups; labels are not markup ("[δ=0.04]")
        t.add_row(*(Text(c) for c in r))
    return t


def print_table(rows: Rows, title: str | None = None, con: Console | None = None,
                note: str | None = None) -> None:
    """Print a (header, rows) table; ``note`` (e.g. the constant configuration) goes above it."""
    from rich.text import Text

    con = con or console()
    if title:  # wrapped at spaces to the terminal's width, like the note
        con.print(Text(title, style="bold"), overflow="fold")
    if note:  # prose: wrapped at spaces to the terminal's width
        for line in note.split("\n"):
            con.print(Text(line), overflow="fold")
    con.print(make_table(rows, width=con.width))


def write_csv(tables: Sequence[tuple[str, Rows]], file: Any = None) -> None:
    """One tidy CSV table on stdout (a header row, then plain cells): what pandas reads.  A
    command with several tables picks one first (:func:`pick_table`, ``--table NAME``)."""
    if len(tables) != 1:
        raise ValueError(f"write_csv prints one table, got {len(tables)}: pick one with pick_table")
    import csv

    f = file or sys.stdout
    w = csv.writer(f, lineterminator="\n")
    header, body = tables[0][1]
    w.writerow(header)
    w.writerows(body)


def pick_table(tables: Sequence[tuple[str, Rows]], name: str | None) -> list[tuple[str, Rows]]:
    """The table ``--table NAME`` names among ``tables`` (default: the first), as a one-table list."""
    names = [t for t, _ in tables]
    if name is None:
        return [tables[0]]
    if name not in names:
        from ddlc.registry import unknown_name

        raise DdlcError("--table: " + unknown_name("table", name, names))
    return [tables[names.index(name)]]


# -- progress --------------------------------------------------------------------------------
#: Inputs larger than this get a progress bar on a terminal (``--progress`` forces one).
PROGRESS_BYTES = 8 * 1024 * 1024


@contextmanager
def progress(paths: Sequence[Any], label: str, force: bool | None = None) -> Iterator[Any]:
    """A progress bar with ETA over the episodes of ``paths`` on stderr, as ``advance(n)``;
    ``None`` (no bar) for small inputs or when stderr is not a terminal, unless ``force``."""
    from ddlc.episodes.log import expand_paths

    try:
        files = [f for f in expand_paths(paths) if f.is_file()]
        size = sum(f.stat().st_size for f in files)
    except (DdlcError, OSError):
        files, size = [], 0
    show = force if force is not None else (sys.stderr.isatty() and size > PROGRESS_BYTES)
    if not show or not files:
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    total = sum(_count_lines(f) for f in files)
    with Progress("{task.description}", BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  "eta", TimeRemainingColumn(), console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task(label, total=total)
        yield lambda n=1: bar.advance(task, n)
        bar.update(task, completed=total)


def _count_lines(path: Any) -> int:
    n = 0
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            n += chunk.count(b"\n")
    return n


# -- messages ----------------------------------------------------------------------------------
def _stderr() -> Console:
    from rich.console import Console

    return Console(stderr=True, highlight=False, soft_wrap=True)


def error(message: str) -> None:
    """``error: message`` on stderr, never hard-wrapped (one line unless it has newlines)."""
    if sys.stderr.isatty():
        _stderr().print(f"error: {message}", markup=False)
    else:
        sys.stderr.write(f"error: {message}\n")
        sys.stderr.flush()


def warn(message: str) -> None:
    """``warning: message`` on stderr, never hard-wrapped."""
    if sys.stderr.isatty():
        _stderr().print(f"warning: {message}", markup=False)
    else:
        sys.stderr.write(f"warning: {message}\n")
        sys.stderr.flush()


def note(message: str) -> None:
    """A plain line on stderr (a count, a hint), never hard-wrapped."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()


__all__ = [
    "FORMAT_P",
    "FORMAT_TJ_P",
    "TableJson",
    "JSON_P",
    "PROGRESS_P",
    "progress",
    "Format",
    "Rows",
    "console",
    "error",
    "make_table",
    "note",
    "pick",
    "pick_table",
    "print_json",
    "print_table",
    "warn",
    "write_csv",
]
