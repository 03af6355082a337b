"""Counterfactual commands: ``ddlc whatif`` (what changes if the facts change), ``ddlc abduce``
(the minimal input changes that make a goal hold or fail) and ``ddlc margins`` (how far each
logged decision's perceived pose was from a different legal verdict)."""

from __future__ import annotations

from pathlib import Path

import typer

from ddlc.cli.analysis_cmd import EPISODES, LAWSET, SKIP_BAD, WORLD
from ddlc.cli.apps import app
from ddlc.cli.output import FORMAT, JSON, Format, console, pick, print_json, print_table, warn, write_csv
from ddlc.cli.reason_cmd import (
    _AMBIG,
    _AMEND,
    _ENGINE,
    _FACT,
    _FACTS,
    _LAWSET_HELP,
    _NO_TEAM,
    _WF,
    Ambiguity,
    make_reasoner,
)
from ddlc.cli.reasoning import gather
from ddlc.errors import DdlcError
from ddlc.reason.abduce import SEARCH_BOUND


def _names(text: str | None, flag: str) -> list[str] | None:
    if text is None:
        return None
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names and text.strip():
        raise DdlcError(f"{flag} {text!r}: expected predicate names separated by commas")
    return names


def _warn_unknown(reasoner: object, facts: list) -> None:
    known = set(reasoner.theory.atoms())  # type: ignore[attr-defined]
    for f in dict.fromkeys(facts):
        if f.atom not in known:
            warn(f"fact {f} is not mentioned by the lawset")


@app.command()
def whatif(
    lawset: Path = typer.Argument(..., help="The lawset (.ddl)" + _LAWSET_HELP),
    fact: list[str] = _FACT,
    facts: Path | None = _FACTS,
    add: list[str] = typer.Option([], "--add", help="A fact to add (repeatable); its complement goes."),
    remove: list[str] = typer.Option([], "--remove", help="A fact to remove (repeatable)."),
    engine: str = _ENGINE,
    no_team_defeat: bool = _NO_TEAM,
    ambiguity: Ambiguity = _AMBIG,
    well_founded: bool = _WF,
    amend: list[Path] = _AMEND,
    every: bool = typer.Option(False, "--all", help="Also the refuted tags (-D, -d) that change."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """The conclusions that change when facts are added or removed: gained and lost, each with
    the rule that proves it (none for a fact)."""
    from ddlc.lang.facts import gather_facts
    from ddlc.reason.whatif import ALL_TAGS, POSITIVE_TAGS

    out = pick(fmt, as_json)
    base = gather(fact, facts, lawset)
    plus, minus = gather_facts(add, flag="--add"), gather_facts(remove, flag="--remove")
    if not plus and not minus:
        raise DdlcError("nothing to change: give --add FACT or --remove FACT")
    r = make_reasoner(lawset, engine, not no_team_defeat, ambiguity, well_founded, amend)
    _warn_unknown(r, [*base, *plus, *minus])
    w = r.whatif(base, add=plus, remove=minus, tags=ALL_TAGS if every else POSITIVE_TAGS)
    if out is Format.json:
        print_json(w.to_json(), "ddlc.whatif/1")
        return
    rows = (["change", "tag", "literal", "rule"], w.diff.rows())
    if out is Format.csv:
        write_csv([("whatif", rows)])
        return
    change = " ".join([*(f"+{f}" for f in plus), *(f"-{f}" for f in minus)])
    if not w.diff:
        console().print(f"{change}: no conclusion changes")
        return
    print_table(rows, title=f"what changes with {change}")


@app.command()
def abduce(
    lawset: Path = typer.Argument(..., help="The lawset (.ddl)" + _LAWSET_HELP),
    goal: str = typer.Option(..., "--goal", help="The goal: a tag and a literal, e.g. '+d [O]~in_cell(4)'."),
    fact: list[str] = _FACT,
    facts: Path | None = _FACTS,
    negate: bool = typer.Option(False, "--negate", help="Find what makes the goal stop holding."),
    over: str | None = typer.Option(
        None, "--over", help="Input predicates that may change, comma-separated (default: every input)."),
    one_of: str | None = typer.Option(
        None, "--one-of",
        help="Predicates with one value (changing it is one change), comma-separated; default: those "
        "with arguments the facts give exactly one atom of (a sign's colour, the cube's cell); '' none."),
    max_size: int = typer.Option(3, "--max", help="The largest change set searched."),
    bound: int = typer.Option(SEARCH_BOUND, "--bound", help="Refuse past this many candidate sets."),
    engine: str = _ENGINE,
    no_team_defeat: bool = _NO_TEAM,
    ambiguity: Ambiguity = _AMBIG,
    well_founded: bool = _WF,
    amend: list[Path] = _AMEND,
    proofs: bool = typer.Option(True, "--proofs/--no-proofs", help="Print the goal's proof under each set."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """The minimal sets of changes to the input facts under which GOAL holds (or, with
    --negate, stops holding), smallest first, each with the proof (or why-not) of the goal."""
    from ddlc.reason.abduce import abduce as run_abduce

    out = pick(fmt, as_json)
    base = gather(fact, facts, lawset)
    r = make_reasoner(lawset, engine, not no_team_defeat, ambiguity, well_founded, amend)
    _warn_unknown(r, base)
    a = run_abduce(r, base, goal, negate=negate, over=_names(over, "--over"),
                   one_of=_names(one_of, "--one-of"), max_size=max_size, bound=bound)
    if out is Format.json:
        print_json(a.to_json(), "ddlc.abduction/1")
        return
    rows = (["#", "size", "changes", "facts", "goal"],
            [[str(i), str(s.size), "; ".join(map(str, s.edits)) or "(none)",
              " ".join(map(str, s.facts)), s.explanation(a.goal).status]
             for i, s in enumerate(a.solutions, 1)])
    if out is Format.csv:
        write_csv([("abduction", rows)])
        return
    con = console()
    want = "stops holding" if negate else "holds"
    head = (f"goal {a.goal} {want}: {len(a.solutions)} minimal change set(s) of at most {a.max_size}"
            f" (one-of: {', '.join(a.one_of) or 'none'}; {a.candidates} candidate sets, {a.calls}"
            " reasoner calls)")
    con.print(head, soft_wrap=True)
    if not a.solutions:
        return
    if not proofs:
        print_table(([h for h in rows[0] if h != "facts"], [r[:3] + r[4:] for r in rows[1]]), con=con)
        return
    for i, s in enumerate(a.solutions, 1):
        con.print(f"\n{i}. {'; '.join(map(str, s.edits)) or '(no change: it already does)'}", soft_wrap=True)
        for line in s.explanation(a.goal).text().splitlines():
            con.print("   " + line, soft_wrap=True, markup=False)


def _m(x: float | None) -> str:
    if x is None:
        return "—"
    return "inf" if x == float("inf") else f"{x:.3f}"


def _shown(change: tuple[str, ...]) -> list[str]:
    """A change without the ``[P]q`` that only echoes an ``[O]q`` gained or lost with it."""
    return [c for c in change if not (c[1:4] == "[P]" and f"{c[0]}[O]{c[4:]}" in change)]


@app.command()
def margins(
    episodes: list[Path] = EPISODES,
    id_: list[str] = typer.Option([], "--id", help="Only this episode (repeatable)."),
    step: int | None = typer.Option(None, "--step", help="Only the decision at this step t."),
    lawset: Path | None = LAWSET,
    world: str | None = WORLD,
    skip_bad: bool = SKIP_BAD,
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """Per logged decision: the smallest displacement of the perceived pose (m, L-inf and
    Euclidean) under which the legal verdict the planner acted on would change, what would
    change there, and the perception error it was made under (|perceived - true|)."""
    from ddlc.analysis.margins import MarginBook
    from ddlc.analysis.margins import margins as run_margins
    from ddlc.analysis.replay import LawBook, WorldBook

    out = pick(fmt, as_json)
    book = MarginBook(LawBook(lawset), WorldBook(world))
    ms = list(run_margins(episodes, ids=id_ or None, step=step, book=book, skip_bad=skip_bad))
    if (id_ or step is not None) and not ms:
        raise DdlcError("no logged decision matches --id/--step")
    if out is Format.json:
        print_json({"decisions": [m.to_json() for m in ms]}, "ddlc.margins/1")
        return
    rows = (["episode", "t", "L-inf", "L2", "error", "nearest flip"],  # 80 columns: truth in csv/json
            [[m.episode, str(m.t), _m(m.linf), _m(m.l2), _m(m.error_l2), " ".join(_shown(m.change_l2)) or "—"]
             for m in ms])
    if out is Format.csv:
        rows = (["episode", "agent", "t", "x", "y", "linf", "l2", "change_linf", "change_l2", "error_linf",
                 "error_l2", "within_error", "truth_flips"],
                [[m.episode, m.agent, str(m.t), repr(m.perceived[0]), repr(m.perceived[1]), repr(m.linf),
                  repr(m.l2), " ".join(m.change_linf), " ".join(m.change_l2),
                  "" if m.error_linf is None else repr(m.error_linf),
                  "" if m.error_l2 is None else repr(m.error_l2), str(m.within_error).lower(),
                  "" if m.truth_flips is None else str(m.truth_flips).lower()] for m in ms])
        write_csv([("margins", rows)])
        return
    within = sum(m.within_error for m in ms)
    did = sum(bool(m.truth_flips) for m in ms)
    print_table(rows, title=f"legal robustness margins (m): {len(ms)} decisions; the perception error"
                f" reached the margin at {within}, the true pose has another verdict at {did}")
