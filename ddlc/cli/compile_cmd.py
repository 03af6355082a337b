"""``ddlc compile``: reason over a lawset for some facts and lower the result to constraints."""

from __future__ import annotations

import json
import warnings
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from ddlc.cli.app import app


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
    as_json: bool = typer.Option(False, "--json", help="Print the ConstraintSet as JSON."),
) -> None:
    """Reason over LAWSET with the given facts and print the planning constraints they lower to."""
    import ddlc
    from ddlc.compile import LoweringWarning, lower
    from ddlc.interpret import load_interpretation
    from ddlc.reason import ENGINES, Reasoner
    from ddlc.world import load_world

    ENGINES.get(engine)
    from ddlc.facts import gather_facts

    glits = gather_facts(fact, facts)
    law = ddlc.load_lawset(lawset)
    interpretation = load_interpretation(interp, cushion=cushion)
    w = load_world(world)
    conclusions = Reasoner(law, engine=engine).reason(glits)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LoweringWarning)
        cs = lower(conclusions, interpretation, w, facts=glits, policy=policy.value)
    if as_json:
        doc = cs.to_json()
        doc["lawset"] = str(lawset)
        doc["facts"] = [str(g) for g in glits]
        print(json.dumps(doc, indent=2))
    else:
        _print_table(cs, [str(g) for g in glits])
    err = Console(stderr=True, highlight=False)
    for c in caught:
        if issubclass(c.category, LoweringWarning):
            err.print(f"warning: {c.message}", markup=False)


def _print_table(cs, facts: list[str]) -> None:  # type: ignore[no-untyped-def]
    out = Console(highlight=False, soft_wrap=True)
    it = cs.interpretation
    out.print(
        f"world {cs.world.name} · interpretation {it.name} (body {it.body}, timing {it.timing},"
        f" cushion {it.cushion:g} m) · C-space margin {cs.margin:g} m",
        markup=False,
    )
    out.print(f"facts: {', '.join(facts) or '(none)'}", markup=False)
    t = Table(show_lines=False)
    for col in ("constraint", "literal", "rule", "C-space region of the centre", "legal source"):
        t.add_column(col, overflow="fold")

    def row(*cells: str, style: str = "") -> None:
        t.add_row(*(Text(c, style=style) for c in cells))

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
    out.print(t)


def _describe(region) -> str:  # type: ignore[no-untyped-def]
    """Boxes as ``[xmin, xmax] × [ymin, ymax]`` (one per line), other regions as WKT."""
    if region.is_boxes:
        if region.is_empty:
            return "(empty)"
        return "\n".join(
            f"x∈[{b[0]:.4f}, {b[2]:.4f}] y∈[{b[1]:.4f}, {b[3]:.4f}]" for b in region.boxes
        )
    return region.to_wkt(4)


@app.command("interpretations")
def interpretations_(
    as_json: bool = typer.Option(False, "--json", help="Print as JSON."),
) -> None:
    """List the interpretations known by name (shipped TOML files, code, entry points)."""
    from ddlc.interpret import list_interpretations

    items = list_interpretations()
    if as_json:
        print(json.dumps([i.to_json() for i in items], indent=2))
        return
    t = Table()
    for col in ("name", "body", "timing", "cushion", "kind", "origin"):
        t.add_column(col, overflow="fold")
    for i in items:
        t.add_row(*(Text(x) for x in (i.name, i.body, i.timing, f"{i.cushion:g}",
                                      type(i).__name__, i.origin)))
    Console(highlight=False, soft_wrap=True).print(t)
