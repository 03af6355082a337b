"""Reasoning commands: ``ddlc reason`` (conclusions for a situation) and ``ddlc explain`` (why).

``reason``'s parameters and body live in reasoning.py (a plain ``ddlc reason`` runs them
without typer); the command registered here is built from the same table."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ddlc.cli import reasoning
from ddlc.cli.apps import app
from ddlc.cli.output import FORMAT_TJ, JSON, Format, TableJson, pick, print_json
from ddlc.cli.params import signature
from ddlc.cli.reasoning import Ambiguity, UnknownEngine, gather
from ddlc.errors import DdlcError

if TYPE_CHECKING:
    from ddlc.reason import Reasoner

_LAWSET_HELP = reasoning.LAWSET_HELP
_FACT, _FACTS, _ENGINE, _NO_TEAM, _AMBIG, _WF, _AMEND = (
    p.typer_info() for p in (reasoning.FACT, reasoning.FACTS, reasoning.ENGINE, reasoning.NO_TEAM,
                             reasoning.AMBIG, reasoning.WF, reasoning.AMEND))


@contextmanager
def engine_usage() -> Iterator[None]:
    """An unknown ``--engine`` as typer's usage error (exit 2, the known names, a did-you-mean)."""
    try:
        yield
    except UnknownEngine as e:
        raise typer.BadParameter(e.message, param_hint="'--engine'") from None


def make_reasoner(lawset: Path, engine: str, team_defeat: bool, ambiguity: Ambiguity,
                  well_founded: bool, amend: list[Path]) -> Reasoner:
    """:func:`reasoning.make_reasoner` for a typer command."""
    with engine_usage():
        return reasoning.make_reasoner(lawset, engine, team_defeat, ambiguity, well_founded, amend)


def reason(**kwargs: object) -> None:
    with engine_usage():
        reasoning.run_reason(**kwargs)  # type: ignore[arg-type]


reason.__doc__ = reasoning.run_reason.__doc__
reason.__signature__ = signature(reasoning.REASON)  # type: ignore[attr-defined]
reason.__annotations__ = {p.name: p.annotation for p in reasoning.REASON}
app.command()(reason)


@app.command()
def explain(
    lawset: Path = typer.Argument(..., help="The lawset (.ddl)" + _LAWSET_HELP),
    literal: str = typer.Argument(..., help="What to explain, e.g. '[O]~in_cell(4)' or 'sign(green)'."),
    fact: list[str] = _FACT,
    facts: Path | None = _FACTS,
    engine: str = _ENGINE,
    no_team_defeat: bool = _NO_TEAM,
    ambiguity: Ambiguity = _AMBIG,
    well_founded: bool = _WF,
    amend: list[Path] = _AMEND,
    fmt: TableJson | None = FORMAT_TJ,
    as_json: bool = JSON,
) -> None:
    """Explain why LITERAL is proved (its proof tree) or why not (what blocks each rule)."""
    out = pick(fmt, as_json, (Format.table, Format.json))
    from ddlc.lang.syntax import parse_query
    from ddlc.reason.conclusions import all_keys, key

    q = parse_query(literal)
    k = key(q.lit, q.modal)
    with engine_usage():
        concl = reasoning.conclude(lawset, gather(fact, facts, lawset), engine, not no_team_defeat,
                                   ambiguity, well_founded, amend)
    if k not in set(all_keys(concl.theory)):
        raise DdlcError(f"{literal!r}: the lawset does not mention {q.lit.atom}")
    ex = concl.explain(k)
    if out is Format.json:
        print_json(ex.to_json(), "ddlc.explanation/1")
    else:
        from ddlc.cli.output import console

        print(wrap_tree(ex.text(), console().width))


_TREE = "│├└─ "


def wrap_tree(text: str, width: int) -> str:
    """A proof tree whose long lines are wrapped at spaces to ``width``: a continuation line
    keeps the tree's rails (``│``) and is indented under its line's text."""
    import textwrap

    out = []
    for line in text.split("\n"):
        if len(line) <= width:
            out.append(line)
            continue
        n = len(line) - len(line.lstrip(_TREE))
        prefix, body = line[:n], line[n:]
        rails = prefix.replace("├─", "│ ").replace("└─", "  ")
        label = len(body) - len(body.lstrip()) + (body.lstrip().find(": ") + 2 if ": " in body[:12] else 2)
        parts = textwrap.wrap(body, max(20, width - n), break_long_words=False, break_on_hyphens=False,
                              subsequent_indent=" " * min(label, 12))
        out.append(prefix + parts[0])
        out.extend(rails + p for p in parts[1:])
    return "\n".join(out)
