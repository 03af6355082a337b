"""``ddlc compile``: reason over a lawset for some facts and lower the result to constraints."""

from __future__ import annotations

import warnings
from enum import Enum
from pathlib import Path

import typer

from ddlc.cli.apps import app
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
    from ddlc.lower.world_file import load_world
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
    for msg in world_warnings(law, w) + geometry_warnings(cs):
        warn(msg)


def world_warnings(law, world) -> list[str]:  # type: ignore[no-untyped-def]
    """Where the world and the lawset disagree: a cell the lawset names that the world lacks,
    or world cells no atom of the lawset can name (for every atom the world binds to ``cell(N)``),
    once per domain."""
    preds: dict[str, list[str]] = {}
    for b in world.bindings:
        for t in b.terms:
            sig = law.declarations.signatures.get(f"{b.predicate}/{len(b.params)}")
            if t.op == "cell" and t.arg in b.params and sig is not None:
                i = b.params.index(t.arg)
                if i < len(sig.domains) and b.predicate not in preds.setdefault(sig.domains[i], []):
                    preds[sig.domains[i]].append(b.predicate)
    out: list[str] = []
    cells = set(range(world.n_cells))
    for dom, ps in preds.items():
        used = f"domain {dom!r} ({', '.join(ps)})"
        try:
            named = {int(str(v)) for v in law.declarations.members(dom)}
        except (KeyError, ValueError):
            out.append(f"world {world.name!r} binds {used} to cells, but the domain has members that are "
                       "not cell numbers")
            continue
        if named - cells:
            out.append(f"the lawset's {used} names cell(s) {_ids(sorted(named - cells))} that world "
                       f"{world.name!r} lacks (its cells are 0..{world.n_cells - 1})")
        if cells - named:
            out.append(f"world {world.name!r} has cell(s) {_ids(sorted(cells - named))} that the lawset's "
                       f"{used} never names")
    return out


def _ids(ids: list[int]) -> str:
    return ", ".join(map(str, ids[:8])) + (f", ... ({len(ids)} in all)" if len(ids) > 8 else "")


def geometry_warnings(cs) -> list[str]:  # type: ignore[no-untyped-def]
    """Geometry that leaves the planner nothing to do: an empty keep-in (the cushion and the
    object's size leave its centre no room), obstacles covering all of it, a goal inside an
    obstacle or outside the keep-in."""
    import shapely

    if cs.frozen:
        return []
    out: list[str] = []
    free = shapely.intersection_all([k.cspace.geom for k in cs.keep_in]) if cs.keep_in else None
    if free is not None and free.area <= 0:
        out.append("the keep-in region is empty for the object's centre: the cushion "
                   f"({cs.interpretation.cushion:g} m) and the object leave it no room")
        return out
    obstacles = shapely.union_all([o.cspace.geom for o in cs.obstacles]) if cs.obstacles else None
    if free is not None and obstacles is not None and free.difference(obstacles).area <= 0:
        out.append("the obstacles cover the whole keep-in region: no free space is left "
                   f"(cushion {cs.interpretation.cushion:g} m)")
    for g in cs.goals:
        t = g.target.geom
        if obstacles is not None and not t.is_empty and t.difference(obstacles).area <= 0 \
                and t.area > 0:
            out.append(f"goal {g.literal} lies inside an obstacle: it cannot be reached")
        elif free is not None and not t.is_empty and t.intersection(free).is_empty:
            out.append(f"goal {g.literal} lies outside the keep-in region: it cannot be reached")
    return out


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
