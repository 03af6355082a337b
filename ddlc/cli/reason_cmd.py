"""Reasoning commands: ``ddlc reason`` (conclusions for a situation) and ``ddlc explain`` (why)."""

from __future__ import annotations

import gc
import io
import sys
from contextlib import redirect_stdout
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import typer

from ddlc.cli.apps import app
from ddlc.cli.output import FORMAT, FORMAT_TJ, JSON, Format, TableJson, pick, print_json, warn
from ddlc.errors import DdlcError

if TYPE_CHECKING:
    from ddlc.lang.theory import GLit
    from ddlc.reason.conclusions import Conclusions


class Ambiguity(str, Enum):
    blocking = "blocking"
    propagation = "propagation"


class Modal(str, Enum):
    reachable = "reachable"
    all = "all"


def _facts(fact: list[str], facts_file: Path | None, lawset: Path | None = None) -> list[GLit]:
    from ddlc.lang.facts import gather_facts

    if facts_file is not None and str(facts_file) == "-" and lawset is not None and str(lawset) == "-":
        raise DdlcError("the lawset and --facts cannot both be read from standard input ('-')")
    return gather_facts(fact, facts_file)


def _reason(lawset: Path, facts: list[GLit], engine: str, team_defeat: bool,
            ambiguity: Ambiguity, well_founded: bool, amend: list[Path]):
    reasoner = make_reasoner(lawset, engine, team_defeat, ambiguity, well_founded, amend)
    if facts:
        known = set(reasoner.theory.atoms())
        for f in facts:
            if f.atom not in known:
                warn(f"fact {f} is not mentioned by the lawset")
    return reasoner.reason(facts)


def make_reasoner(lawset: Path, engine: str, team_defeat: bool, ambiguity: Ambiguity,
                  well_founded: bool, amend: list[Path]):
    """The reasoner the reasoning commands share: the lawset, engine, options and amendments."""
    import ddlc
    from ddlc.reason import ENGINES, Reasoner

    try:
        ENGINES.get(engine)
    except DdlcError as e:  # a usage error (exit 2), with the known names and a did-you-mean
        raise typer.BadParameter(e.message, param_hint="'--engine'") from None
    law = ddlc.load_lawset(lawset, warnings=False)  # reason and explain show no warnings
    try:
        reasoner = Reasoner(law, engine=engine, ambiguity=ambiguity.value,
                            team_defeat=team_defeat, well_founded=well_founded)
    except ImportError as e:
        raise DdlcError(f"engine {engine!r} is not available: {e}") from None
    for extra in amend:
        try:
            reasoner.amend(ddlc.load_lawset(extra, warnings=False))
        except ValueError as e:
            raise DdlcError(str(e), where=str(extra)) from None
    return reasoner


_FACT = typer.Option([], "--fact", "-f", help="A fact for this situation, e.g. 'sign(red)' (repeatable).")
_FACTS = typer.Option(
    None, "--facts", help="A file of facts: one literal per line, '>>' optional; '-' reads standard input."
)
_LAWSET_HELP = "; '-' reads it from standard input."
_ENGINE = typer.Option("native", "--engine", help="Reasoning engine (the names: `ddlc engines`).")
_NO_TEAM = typer.Option(False, "--no-team-defeat", help="A single rule must beat every attacker.")
_AMBIG = typer.Option(Ambiguity.blocking, "--ambiguity", help="Ambiguity blocking or propagation.")
_WF = typer.Option(False, "--well-founded", help="Refute literals whose every derivation loops.")
_AMEND = typer.Option([], "--amend", help="Insert the rules of another lawset (e.g. paper-r11.ddl).")


@app.command()
def reason(
    lawset: Path = typer.Argument(..., help="The lawset (.ddl) to reason over" + _LAWSET_HELP),
    fact: list[str] = _FACT,
    facts: Path | None = _FACTS,
    engine: str = _ENGINE,
    no_team_defeat: bool = _NO_TEAM,
    ambiguity: Ambiguity = _AMBIG,
    well_founded: bool = _WF,
    amend: list[Path] = _AMEND,
    undecided: bool = typer.Option(False, "--undecided", help="Also print undecided literals (?d)."),
    every: bool = typer.Option(
        False, "--all", help="Print every tag (+D -D +d -d), as SPINdle does; default: +D and +d only."
    ),
    modal: Modal = typer.Option(
        Modal.reachable, "--modal",
        help="Which [O]/[P] keys to list: `reachable` (those of atoms some [O] or [P] rule has in "
             "its head; a theory without such rules prints none, as SPINdle) or `all` (every "
             "atom's; the others are always `-d`)."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """Print the proved conclusions of LAWSET for a situation, one per line (``+d [O]~in_cell(4)``).

    By default only what is proved (``+D``, ``+d``); ``--all`` adds the refuted tags.  The
    ``[O]``/``[P]`` keys of an atom that no ``[O]`` or ``[P]`` rule concludes are left out
    (they can only be ``-d``) unless ``--modal all``."""
    out = pick(fmt, as_json)
    # the objects of a large theory are acyclic: the cyclic collector would only rescan them
    # (seconds at 10^6 rules) and free nothing; the process ends without tearing them down
    collecting = gc.isenabled()
    gc.disable()
    try:
        concl = _reason(lawset, _facts(fact, facts, lawset), engine, not no_team_defeat, ambiguity,
                        well_founded, amend)
        write_conclusions(concl, out, every, undecided, modal.value)
    finally:
        if collecting:
            gc.enable()


def write_conclusions(concl: Conclusions, out: Format, every: bool, undecided: bool, modal: str,
                      file: TextIO | None = None) -> None:
    """Write the conclusions as ``ddlc reason`` does (table, JSON, CSV), block by block: the
    lines go from the engine's blocks to ``file`` (standard output), never all held at once."""
    f = file or sys.stdout
    if out is Format.json:  # the same selection as the table: +D/+d, --all the refuted, ?d
        from json.encoder import encode_basestring as _js  # what json.dumps(ensure_ascii=False) quotes with

        doc = concl.json_frame()
        doc["all"], doc["undecided"], doc["modal"] = every, undecided, modal
        frame = io.StringIO()
        with redirect_stdout(frame):
            print_json(doc, "ddlc.conclusions/1")
        head, tail = frame.getvalue().split('"conclusions": [', 1)
        f.write(head + '"conclusions": [')
        sep = "\n"
        for rows in concl.rows(undecided, modal, every):
            f.write(sep + ",\n".join([_JSON_ITEM % (t, _js(k), "null" if r is None else _js(r))
                                       for t, k, r in rows]))
            sep = ",\n"
        f.write(tail if sep == "\n" else "\n  " + tail)
    elif out is Format.csv:
        import csv

        w = csv.writer(f, lineterminator="\n")
        w.writerow(["tag", "literal", "rule"])
        for rows in concl.rows(undecided, modal, every):
            w.writerows([(t, k, r or "") for t, k, r in rows])
    else:
        empty = True
        for block in concl.text(undecided, modal, every):
            f.write(block)
            empty = False
        if empty:
            f.write("\n")  # as print() of no lines


#: one item of the ``conclusions`` list, as ``print_json`` (``indent=2``) writes it
_JSON_ITEM = '    {\n      "tag": "%s",\n      "literal": %s,\n      "rule": %s\n    }'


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
    concl = _reason(lawset, _facts(fact, facts, lawset), engine, not no_team_defeat, ambiguity,
                    well_founded, amend)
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
