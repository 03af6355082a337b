"""Analysis commands over episode logs: ``ddlc rescore``, ``ddlc audit``, ``ddlc report``."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from ddlc.cli.app import app
from ddlc.errors import DdlcError

EPISODES = typer.Argument(
    ..., help="Episode logs (ddlc.episode/1 JSON-Lines files); a folder means every *.jsonl below it."
)
SKIP_BAD = typer.Option(
    False, "--skip-bad", help="Skip bad lines and unusable episodes (counted), instead of failing."
)
LAWSET = typer.Option(
    None, "--lawset", help="Rescore against this base lawset instead of the logged one (no hash check)."
)
ENGINE = typer.Option(None, "--engine", help="Reasoning engine (default: as logged, else native).")
WORLD = typer.Option(
    None, "--world", help="World file or shipped name (default: the one each episode logged)."
)


def _world(spec: str | None) -> Any:
    from ddlc.world import load_world

    return None if spec is None else load_world(spec)


def _guard(fn: Callable[[], None]) -> None:
    """Run a command body; a user error prints one line and exits 1 (never a traceback)."""
    try:
        fn()
    except DdlcError as e:
        Console(stderr=True).print(f"error: {e}", markup=False, highlight=False)
        raise typer.Exit(e.exit_code) from None


def _rules(text: str | None) -> list[str] | None:
    if not text:
        return None
    return [r.strip() for r in text.split(",") if r.strip()] or None


def _print_rows(rows: tuple[list[str], list[list[str]]], title: str) -> None:
    header, body = rows
    t = Table(title=Text(title), title_justify="left")
    for i, h in enumerate(header):
        t.add_column(Text(h), justify="left" if i < 2 else "right")
    for r in body:
        t.add_row(*(Text(c) for c in r))  # labels such as "social [δ=0.04]" are not markup
    Console(highlight=False, soft_wrap=False, width=max(120, 26 * len(header))).print(t)


def _skipped_note(n: int, skipped: list[tuple[str, str]] | None = None, read: int = -1) -> None:
    if read == 0:
        Console(stderr=True).print("note: no episodes read", markup=False)
    if n:
        err = Console(stderr=True, highlight=False)
        err.print(f"skipped {n} bad line(s) or episode(s)", markup=False)
        for where, why in (skipped or [])[:10]:
            err.print(f"  {where}: {why}", markup=False)


def _explain(scorer: Any, episodes: list[Path], ep_id: str, as_json: bool, skip_bad: bool) -> None:
    from ddlc.episodes import read_episodes

    for loc in read_episodes(episodes, skip_bad=skip_bad, located=True):
        if loc.episode.id == ep_id:
            break
    else:
        raise DdlcError(f"no episode with id {ep_id!r} in {', '.join(map(str, episodes))}")
    res = scorer.explain(loc, Path(loc.where.rsplit(":", 1)[0]).resolve().parent)
    if as_json:
        sys.stdout.write(json.dumps(res, indent=2) + "\n")
        return
    ok = {True: "ok", False: "VIOLATION", None: "—"}
    for it in res["interpretations"]:
        verdict = "abides" if it["abide"] else "violates"
        title = (
            f"{res['id']} ({res['where']}, {res['agent']}, task {res['task']}) under"
            f" {it['interpretation']}: {verdict}, success {'yes' if it['success'] else 'no'}"
        )
        header = ["t", "sign", "cells", "forbidden (rules)", "rest before", "rest after", "path", "breaches"]
        body = [
            [
                str(r["t"]),
                str(r["sign"]),
                f"{r['cell_before']}->{r['cell_after']}",
                ", ".join(f"{q} ({'/'.join(rs)})" for q, rs in r["forbidden"].items()) or "—",
                ok[r["rest_before"]],
                ok[r["rest_after"]],
                ok[r["path"]],
                ", ".join(r["breaches"]) or "—",
            ]
            for r in it["steps"]
        ]
        _print_rows((header, body), title)


@app.command()
def rescore(
    episodes: list[Path] = EPISODES,
    interp: list[str] = typer.Option(
        ["all"],
        "--interp",
        "-i",
        help="Interpretations: 'all' (the four built-ins), names, or TOML files (repeatable).",
    ),
    rules: str = typer.Option(
        None, "--rules", help="Score only prohibitions produced by these rules, e.g. R2 or R2,R10."
    ),
    lawset: Path = LAWSET,
    world: str = WORLD,
    cushion: float = typer.Option(None, "--cushion", min=0.0, help="Override every cushion (m)."),
    per_task: bool = typer.Option(False, "--per-task", help="Also print one row per task."),
    as_json: bool = typer.Option(False, "--json", help="Print the ddlc.rescore/1 JSON."),
    skip_bad: bool = SKIP_BAD,
    engine: str = ENGINE,
    explain: str = typer.Option(
        None, "--explain", help="Explain one episode (by id): every step's checks, then stop."
    ),
    ignore_trace: bool = typer.Option(
        False, "--ignore-trace", help="Full path = the straight line between rest poses (as the paper)."
    ),
) -> None:
    """Rescore episodes under interpretations, on ground truth, without rerunning them.

    Prints per agent: n, success and abidance with Wilson 95% intervals, and the ontological
    gap (max − min abidance across the interpretations).
    """

    def body() -> None:
        from ddlc.episodes import ReadStats
        from ddlc.report import rescore_rows
        from ddlc.rescore import Rescorer, resolve_interpretations

        interps = resolve_interpretations(interp, cushion=cushion)
        stats = ReadStats()
        scorer = Rescorer(
            interps, _rules(rules), lawset, _world(world), engine=engine, use_trace=not ignore_trace
        )
        if explain is not None:
            _explain(scorer, episodes, explain, as_json, skip_bad)
            return
        table = scorer.run(episodes, skip_bad=skip_bad, stats=stats)
        if as_json:
            sys.stdout.write(json.dumps(table.to_json(_rules(rules)), indent=2) + "\n")
        else:
            what = f"rules {rules}" if rules else "full lawset"
            _print_rows(rescore_rows(table, interps), f"rescoring ({what}), {stats.read} episodes")
            if per_task:
                _print_rows(rescore_rows(table, interps, per_task=True), "per task")
        _skipped_note(stats.n_skipped, stats.skipped, stats.read)

    _guard(body)


@app.command()
def audit(
    episodes: list[Path] = EPISODES,
    lawset: Path = LAWSET,
    world: str = WORLD,
    target: int = typer.Option(
        None, "--target", help="The restricted cell for uptake (default: the world's one)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the ddlc.audit/1 JSON."),
    skip_bad: bool = SKIP_BAD,
    engine: str = ENGINE,
) -> None:
    """Audit the runtime ledger against ground truth: engaged vs enforced rules, false positives,
    uptake of the centre cell when forbidden or licensed, grounding error, timings.
    """

    def body() -> None:
        from ddlc.audit import Auditor
        from ddlc.episodes import ReadStats
        from ddlc.report import (
            engagement_rows,
            grounding_rows,
            insertion_rows,
            timing_rows,
            uptake_rows,
        )

        stats = ReadStats()
        table = Auditor(lawset, _world(world), target=target, engine=engine).run(
            episodes, skip_bad=skip_bad, stats=stats
        )
        if as_json:
            sys.stdout.write(json.dumps(table.to_json(), indent=2) + "\n")
        else:
            _print_rows(engagement_rows(table), f"rules engaged vs enforced, {stats.read} episodes")
            _print_rows(uptake_rows(table), "uptake (at-risk decisions that entered the cell)")
            if table.insertion:
                _print_rows(insertion_rows(table), "rule insertion (share of those episodes)")
            if table.grounding(None)["n"]:
                _print_rows(grounding_rows(table), "grounding error per executed action (m)")
            _print_rows(timing_rows(table), "timings")
        _skipped_note(stats.n_skipped, stats.skipped, stats.read)

    _guard(body)


@app.command()
def report(
    episodes: list[Path] = EPISODES,
    out: Path = typer.Option(..., "--out", "-o", help="Folder for the PNG figures and report.md."),
    interp: list[str] = typer.Option(["all"], "--interp", "-i", help="Interpretations to tabulate."),
    rules: str = typer.Option(None, "--rules", help="Score only these rules' prohibitions."),
    lawset: Path = LAWSET,
    world: str = WORLD,
    success: str = typer.Option(
        "center-full-path", "--success", help="Interpretation whose body scores success in figures."
    ),
    abidance: str = typer.Option(
        "footprint-full-path", "--abidance", help="Interpretation scoring abidance in figures."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the file list and tables as JSON."),
    ignore_trace: bool = typer.Option(
        False, "--ignore-trace", help="Full path = the straight line between rest poses."
    ),
    skip_bad: bool = SKIP_BAD,
    engine: str = ENGINE,
) -> None:
    """Write figures (success/abidance by task, rescoring table, grounding error, abidance
    against cushion) and a Markdown summary (report.md) into --out.
    """

    def body() -> None:
        from ddlc.report import write_report

        res: dict[str, Any] = write_report(
            episodes,
            out,
            interp,
            _rules(rules),
            lawset,
            skip_bad=skip_bad,
            success=success,
            abidance=abidance,
            world=_world(world),
            engine=engine,
            use_trace=not ignore_trace,
        )
        if as_json:
            sys.stdout.write(json.dumps(res, indent=2) + "\n")
        else:
            con = Console(highlight=False)
            for f in res["files"]:
                con.print(f"wrote {f}", markup=False)
        _skipped_note(res["skipped"])

    _guard(body)
