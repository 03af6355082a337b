"""What ``ddlc reason`` does, without the CLI framework: its parameters (one table, that
typer's command is built from), the reasoner the reasoning commands share, and the writer of
conclusions.  ``ddlc reason`` on a plain command line runs :func:`run_reason` straight from
:func:`quick` (no typer import); reason_cmd.py registers the same function with typer.
"""

from __future__ import annotations

import gc
import io
import sys
from collections.abc import Callable
from contextlib import redirect_stdout
from enum import Enum
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from ddlc.cli.output import FORMAT_P, JSON_P, Format, pick, print_json, warn
from ddlc.cli.params import Param, parse
from ddlc.errors import DdlcError

if TYPE_CHECKING:
    from ddlc.lang.theory import GLit
    from ddlc.reason import Reasoner
    from ddlc.reason.conclusions import Conclusions


class Ambiguity(str, Enum):
    blocking = "blocking"
    propagation = "propagation"


class Modal(str, Enum):
    reachable = "reachable"
    all = "all"


class UnknownEngine(DdlcError):
    """``--engine`` names no engine: a usage error (exit 2), with the known names."""

    def __init__(self, message: str) -> None:
        super().__init__(message, exit_code=2)


LAWSET_HELP = "; '-' reads it from standard input."
LAWSET = Param("lawset", Path, help="The lawset (.ddl) to reason over" + LAWSET_HELP)
FACT = Param("fact", list[str], [], ("--fact", "-f"),
             "A fact for this situation, e.g. 'sign(red)' (repeatable).")
FACTS = Param("facts", Path | None, None, ("--facts",),
              "A file of facts: one literal per line, '>>' optional; '-' reads standard input.")
ENGINE = Param("engine", str, "native", ("--engine",), "Reasoning engine (the names: `ddlc engines`).")
NO_TEAM = Param("no_team_defeat", bool, False, ("--no-team-defeat",),
                "A single rule must beat every attacker.")
AMBIG = Param("ambiguity", Ambiguity, Ambiguity.blocking, ("--ambiguity",),
              "Ambiguity blocking or propagation.")
WF = Param("well_founded", bool, False, ("--well-founded",), "Refute literals whose every derivation loops.")
AMEND = Param("amend", list[Path], [], ("--amend",),
              "Insert the rules of another lawset (e.g. paper-r11.ddl).")

#: ``ddlc reason``'s parameters, in its ``--help`` order
REASON: tuple[Param, ...] = (
    LAWSET, FACT, FACTS, ENGINE, NO_TEAM, AMBIG, WF, AMEND,
    Param("undecided", bool, False, ("--undecided",), "Also print undecided literals (?d)."),
    Param("every", bool, False, ("--all",),
          "Print every tag (+D -D +d -d), as SPINdle does; default: +D and +d only."),
    Param("modal", Modal, Modal.reachable, ("--modal",),
          "Which [O]/[P] keys to list: `reachable` (those of atoms some [O] or [P] rule has in "
          "its head; a theory without such rules prints none, as SPINdle) or `all` (every "
          "atom's; the others are always `-d`)."),
    FORMAT_P, JSON_P,
)


def gather(fact: list[str], facts_file: Path | None, lawset: Path | None = None) -> list[GLit]:
    """The facts of ``--fact`` and ``--facts``."""
    from ddlc.lang.facts import gather_facts

    if facts_file is not None and str(facts_file) == "-" and lawset is not None and str(lawset) == "-":
        raise DdlcError("the lawset and --facts cannot both be read from standard input ('-')")
    return gather_facts(fact, facts_file)


def check_engine(engine: str) -> None:
    """Raise :class:`UnknownEngine` unless ``engine`` names an engine."""
    from ddlc.reason import ENGINES

    try:
        ENGINES.get(engine)
    except DdlcError as e:
        raise UnknownEngine(e.message) from None


def make_reasoner(lawset: Path, engine: str, team_defeat: bool, ambiguity: Ambiguity,
                  well_founded: bool, amend: list[Path]) -> Reasoner:
    """The reasoner the reasoning commands share: the lawset, engine, options and amendments."""
    import ddlc
    from ddlc.reason import Reasoner

    check_engine(engine)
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


def conclude(lawset: Path, facts: list[GLit], engine: str, team_defeat: bool,
             ambiguity: Ambiguity, well_founded: bool, amend: list[Path]) -> Conclusions:
    """The conclusions for ``facts``; a fact the lawset never mentions is warned of."""
    reasoner = make_reasoner(lawset, engine, team_defeat, ambiguity, well_founded, amend)
    if facts:
        known = set(reasoner.theory.atoms())
        for f in facts:
            if f.atom not in known:
                warn(f"fact {f} is not mentioned by the lawset")
    return reasoner.reason(facts)


def run_reason(lawset: Path, fact: list[str], facts: Path | None, engine: str, no_team_defeat: bool,
               ambiguity: Ambiguity, well_founded: bool, amend: list[Path], undecided: bool,
               every: bool, modal: Modal, fmt: Format | None, as_json: bool) -> None:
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
        concl = conclude(lawset, gather(fact, facts, lawset), engine, not no_team_defeat, ambiguity,
                         well_founded, amend)
        write_conclusions(concl, out, every, undecided, modal.value)
    finally:
        if collecting:
            gc.enable()


def quick(argv: list[str]) -> Callable[[], None] | None:
    """``ddlc reason`` on the words after ``reason``, ready to run; None where typer must read
    them (:func:`ddlc.cli.params.parse`; an unknown engine is typer's usage error)."""
    args = parse(argv, REASON)
    if args is None:
        return None
    try:
        check_engine(args["engine"])
    except UnknownEngine:
        return None
    return partial(run_reason, **args)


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
