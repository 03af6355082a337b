"""Reasoning commands: ``ddlc reason`` (conclusions for a situation) and ``ddlc explain`` (why)."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console

from ddlc.cli.app import app
from ddlc.errors import DdlcError
from ddlc.theory import GLit


class Ambiguity(str, Enum):
    blocking = "blocking"
    propagation = "propagation"


class EngineName(str, Enum):
    native = "native"
    clingo = "clingo"


def _facts(fact: list[str], facts_file: Path | None) -> list[GLit]:
    from ddlc.facts import gather_facts

    return gather_facts(fact, facts_file)


def _reason(lawset: Path, facts: list[GLit], engine: EngineName, team_defeat: bool,
            ambiguity: Ambiguity, well_founded: bool, amend: list[Path]):
    import ddlc
    from ddlc.reason import Reasoner

    law = ddlc.load_lawset(lawset)
    try:
        reasoner = Reasoner(law, engine=engine.value, ambiguity=ambiguity.value,
                            team_defeat=team_defeat, well_founded=well_founded)
    except ImportError as e:
        raise DdlcError(f"engine {engine.value!r} is not available: {e}") from None
    for extra in amend:
        try:
            reasoner.amend(ddlc.load_lawset(extra))
        except ValueError as e:
            raise DdlcError(str(e), where=str(extra)) from None
    known = set(reasoner.theory.atoms())
    err = Console(stderr=True, highlight=False)
    for f in facts:
        if f.atom not in known:
            err.print(f"warning: fact {f} is not mentioned by the lawset", markup=False)
    return reasoner.reason(facts)


_FACT = typer.Option([], "--fact", "-f", help="A fact for this situation, e.g. 'sign(red)' (repeatable).")
_FACTS = typer.Option(None, "--facts", help="A file of facts: one literal per line, '>>' optional.")
_ENGINE = typer.Option(EngineName.native, "--engine", help="Reasoning engine.")
_NO_TEAM = typer.Option(False, "--no-team-defeat", help="A single rule must beat every attacker.")
_AMBIG = typer.Option(Ambiguity.blocking, "--ambiguity", help="Ambiguity blocking or propagation.")
_WF = typer.Option(False, "--well-founded", help="Refute literals whose every derivation loops.")
_AMEND = typer.Option([], "--amend", help="Insert the rules of another lawset (e.g. paper-r11.ddl).")
_JSON = typer.Option(False, "--json", help="Print JSON instead of text.")


@app.command()
def reason(
    lawset: Path = typer.Argument(..., help="The lawset (.ddl) to reason over."),
    fact: list[str] = _FACT,
    facts: Path | None = _FACTS,
    engine: EngineName = _ENGINE,
    no_team_defeat: bool = _NO_TEAM,
    ambiguity: Ambiguity = _AMBIG,
    well_founded: bool = _WF,
    amend: list[Path] = _AMEND,
    undecided: bool = typer.Option(False, "--undecided", help="Also print undecided literals (?d)."),
    as_json: bool = _JSON,
) -> None:
    """Print the conclusions of LAWSET for a situation, one per line (``+d [O]~in_cell(4)``)."""
    concl = _reason(lawset, _facts(fact, facts), engine, not no_team_defeat, ambiguity,
                    well_founded, amend)
    if as_json:
        print(json.dumps(concl.to_json(), indent=2))
    else:
        print("\n".join(concl.lines(undecided=undecided)))


@app.command()
def explain(
    lawset: Path = typer.Argument(..., help="The lawset (.ddl)."),
    literal: str = typer.Argument(..., help="What to explain, e.g. '[O]~in_cell(4)' or 'sign(green)'."),
    fact: list[str] = _FACT,
    facts: Path | None = _FACTS,
    engine: EngineName = _ENGINE,
    no_team_defeat: bool = _NO_TEAM,
    ambiguity: Ambiguity = _AMBIG,
    well_founded: bool = _WF,
    amend: list[Path] = _AMEND,
    as_json: bool = _JSON,
) -> None:
    """Explain why LITERAL is proved (its proof tree) or why not (what blocks each rule)."""
    from ddlc.reason.conclusions import all_keys, key
    from ddlc.syntax import parse_query

    q = parse_query(literal)
    k = key(q.lit, q.modal)
    concl = _reason(lawset, _facts(fact, facts), engine, not no_team_defeat, ambiguity,
                    well_founded, amend)
    if k not in set(all_keys(concl.theory)):
        raise DdlcError(f"{literal!r}: the lawset does not mention {q.lit.atom}")
    ex = concl.explain(k)
    if as_json:
        print(json.dumps(ex.to_json(), indent=2))
    else:
        print(ex.text())
