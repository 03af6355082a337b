"""``ddlc compile``: reason over a lawset for some facts and lower the result to constraints."""

from __future__ import annotations

import warnings
from enum import Enum
from pathlib import Path

import typer

from ddlc.cli.app import app
from ddlc.cli.output import FORMAT, JSON, Format, console, pick, print_json, print_table, warn, write_csv


class Policy(str, Enum):
    ignore = "ignore"
    warn = "warn"
    error = "error"


@app.command("compile")
def compile_(
    lawset: Path = typer.Argument(..., help="Lawset file (.ddl)."),
    fact: list[str] = typer.Option([], "--fact", "-f", help="A fact, e.g. 'sign(white)' (repeatable)."),
    facts: Path | None = typer.Option(None, "--facts", help="File of facts (one per line, or JSON list)."),
    interp: str = typer.Option("footprint-full-path", "--interp", "-i",
                               help="Interpretation: a built-in name, a registered name or a TOML file."),
    cushion: float | None = typer.Option(None, "--cushion", min=0.0, help="Cushion δ in metres (overrides)."),
    world: Path | None = typer.Option(None, "--world", help="World TOML file (default: the paper world)."),
    policy: Policy = typer.Option(Policy.warn, "--policy", help="What to do with unlowerable conclusions."),
    engine: str = typer.Option("native", "--engine", help="Reasoning engine (see `ddlc engines`)."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """Reason over LAWSET with the given facts and print the planning constraints they lower to."""
    out = pick(fmt, as_json)
    import ddlc
    from ddlc.lower.compile import LoweringWarning, lower
    from ddlc.lower.interpret import load_interpretation
    from ddlc.lower.world import load_world
    from ddlc.reason import ENGINES, Reasoner

    ENGINES.get(engine)
    from ddlc.lang.facts import gather_facts

    glits = gather_facts(fact, facts)
    law = ddlc.load_lawset(lawset)
    interpretation = load_interpretation(interp, cushion=cushion)
    w = load_world(world)
    conclusions = Reasoner(law, engine=engine).reason(glits)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LoweringWarning)
        cs = lower(conclusions, interpretation, w, facts=glits, policy=policy.value)
    if out is Format.json:
        doc = cs.to_json()
        doc["lawset"] = str(lawset)
        doc["facts"] = [str(g) for g in glits]
        print_json(doc, "ddlc.constraints/1")
    elif out is Format.csv:
        write_csv([("constraints", _rows(cs))])
    else:
        _print_table(cs, [str(g) for g in glits])
    for c in caught:
        if issubclass(c.category, LoweringWarning):
            warn(str(c.message))


def _print_table(cs, facts: list[str]) -> None:  # type: ignore[no-untyped-def]
    it = cs.interpretation
    note = (
        f"world {cs.world.name} · interpretation {it.name} (body {it.body}, timing {it.timing},"
        f" cushion {it.cushion:g} m) · C-space margin {cs.margin:g} m\n"
        f"facts: {', '.join(facts) or '(none)'}"
    )
    print_table(_rows(cs), None, console(), note=note)


def _rows(cs):  # type: ignore[no-untyped-def]
    """The constraint set as (header, rows); cells wrap at spaces, never inside a name."""
    header = ["constraint", "literal", "rule", "C-space region of the centre", "legal source"]
    body: list[list[str]] = []

    def row(*cells: str, style: str = "") -> None:
        body.append(list(cells))

    if cs.frozen:
        p = cs.frozen_by
        row("frozen", "moving", p.rule or "-", "no motion allowed", p.legal or "")
    for k in cs.keep_in:
        p = k.provenance
        row("keep-in", k.literal, p.rule or "-", _describe(k.cspace), p.legal or "")
    for o in cs.obstacles:
        p = o.provenance
        row("obstacle", o.literal, p.rule or "-", _describe(o.cspace), p.legal or "")
    for i, g in enumerate(cs.goals):
        p = g.provenance
        kind = "goal" if i == 0 else f"goal (outranked, {g.role or g.priority})"
        row(kind, g.literal, p.rule or "-", _describe(g.target), p.legal or "")
    obliged = {g.provenance.conclusion[3:] for g in cs.goals}
    obliged |= {"~" + x.literal for x in (*cs.obstacles, *cs.keep_in)}
    for p in cs.permissions:
        if p.conclusion[3:] in obliged:  # the shadow of an obligation: nothing to add
            continue
        row("permission", p.conclusion, p.rule or "-", "(no constraint)", p.legal or "")
    for u in cs.unlowered:
        row("unlowered", u.conclusion, u.rule or "-", u.reason, "", style="red")
    return header, body


def _describe(region) -> str:  # type: ignore[no-untyped-def]
    """Boxes as ``[xmin, xmax] × [ymin, ymax]`` (one per line), other regions as WKT."""
    if region.is_boxes:
        if region.is_empty:
            return "(empty)"
        return "\n".join(
            f"x∈[{b[0]:.4f},{b[2]:.4f}] y∈[{b[1]:.4f},{b[3]:.4f}]" for b in region.boxes
        )
    return region.to_wkt(4)


@app.command("interpretations")
def interpretations_(
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """List the interpretations known by name (shipped TOML files, code, entry points)."""
    from ddlc.lower.interpret import list_interpretations

    out = pick(fmt, as_json)
    items = list_interpretations()
    if out is Format.json:
        print_json({"interpretations": [i.to_json() for i in items]}, "ddlc.interpretations/1")
        return
    rows = ["name", "body", "timing", "cushion", "kind", "origin"], [
        [i.name, i.body, i.timing, f"{i.cushion:g}", type(i).__name__, _origin(i.origin)] for i in items
    ]
    if out is Format.csv:
        write_csv([("interpretations", rows)])
    else:
        print_table(rows)


def _origin(origin: str) -> str:
    """``shipped`` for the interpretations that come with ddlc, else the file or entry point."""
    from ddlc.resources import data_dir

    try:
        if Path(origin).resolve().is_relative_to(data_dir("interpretations").resolve()):
            return "shipped"
    except (OSError, ValueError):
        pass
    return origin
