"""Analysis commands over episode logs: ``ddlc rescore``, ``ddlc audit``, ``ddlc report``."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

from ddlc.cli.apps import app
from ddlc.cli.extras import require
from ddlc.cli.output import (
    FORMAT,
    FORMAT_TJ,
    JSON,
    PROGRESS,
    Format,
    Rows,
    TableJson,
    console,
    error,
    note,
    pick,
    pick_table,
    print_json,
    print_table,
    progress,
    warn,
    write_csv,
)
from ddlc.cli.paths import EPISODES, out_dir
from ddlc.errors import DdlcError
from ddlc.files import check_output

SKIP_BAD = typer.Option(
    False, "--skip-bad", help="Skip bad lines and unusable episodes (counted), instead of failing."
)
LAWSET = typer.Option(
    None, "--lawset", help="Rescore against this base lawset instead of the logged one (no hash check)."
)
ENGINE = typer.Option(None, "--engine", help="Reasoning engine (default: as logged, else native).")
SCOPE = typer.Option(
    None, "--scope",
    help="Metric scope: a scope the lawset declares with @metric, or 'all' (default: its first, "
    "'cells' for the paper lawset).",
)
ALLOW_DUP = typer.Option(
    False, "--allow-duplicates", help="Count an episode id that occurs twice once, instead of failing."
)
WORLD = typer.Option(
    None, "--world", help="World file or shipped name (default: the one each episode logged)."
)


def _world(spec: str | None) -> Any:
    from ddlc.lower.world_file import load_world

    return None if spec is None else load_world(spec)


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts as one level, keys joined with ``_`` (``{"rate": {"rate": r, "lo": a}}``
    becomes ``rate``, ``rate_lo``)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = k if not prefix else prefix if k == prefix.rsplit("_", 1)[-1] else f"{prefix}_{k}"
        if isinstance(v, dict):
            out.update(_flat(v, name))
        elif not isinstance(v, list):
            out[name] = v
    return out


def _cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and v != v):
        return ""
    if isinstance(v, bool):
        return str(v).lower()
    return str(v)


def tidy_tables(items: list[dict[str, Any]], key: str) -> list[tuple[str, Rows]]:
    """A JSON document's per-``key`` records as tidy tables (one observation per row, plain
    numbers): lists of records and dicts of records become tables of their own, named by their
    field; the scalars of each record are the table of ``key + "s"``."""
    tables: dict[str, list[dict[str, Any]]] = {}
    for it in items:
        base = {key: it[key]}
        tables.setdefault(key + "s", []).append(
            {k: v for k, v in it.items() if not isinstance(v, (dict, list)) or v is None})
        for field, v in it.items():
            if isinstance(v, list):
                tables.setdefault(field, []).extend({**base, **_flat(x)} for x in v if isinstance(x, dict))
            elif isinstance(v, dict) and v and all(isinstance(x, dict) for x in v.values()):
                tables.setdefault(field, []).extend({**base, "kind": k, **_flat(x)} for k, x in v.items())
            elif isinstance(v, dict):
                tables.setdefault(field, []).append({**base, **_flat(v)})
    out = []
    for name, recs in sorted(tables.items(), key=lambda t: (t[0] != "rules", t[0] != key + "s", t[0])):
        cols = list(dict.fromkeys(c for r in recs for c in r))
        out.append((name, (cols, [[_cell(r.get(c)) for c in cols] for r in recs])))
    return out


PLOT_SUFFIXES = (".png", ".pdf", ".svg")
EXPORT_SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}


def _export_format(out: Path, fmt: str | None) -> str:
    """parquet or csv, from ``--format`` or the ``--out`` suffix; a suffix that names another
    format (``x.json``) is refused rather than filled with Parquet."""
    if fmt is not None and fmt not in ("parquet", "csv"):
        raise DdlcError(f"--format {fmt!r}: expected parquet or csv")
    if str(out) == "-":
        if fmt == "parquet":
            raise DdlcError("--out - writes CSV to standard output; Parquet needs a file")
        return "csv"
    suffix = out.suffix.lower()
    by_suffix = EXPORT_SUFFIXES.get(suffix)
    if suffix and by_suffix is None:
        raise DdlcError(f"--out {out}: export writes .parquet or .csv files, not {suffix}")
    if fmt is not None and by_suffix is not None and fmt != by_suffix:
        raise DdlcError(f"--format {fmt} contradicts --out {out}")
    return fmt or by_suffix or "parquet"


def _guard(fn: Callable[[], None]) -> None:
    """Run a command body; a user error prints one line and exits 1 (never a traceback)."""
    try:
        fn()
    except DdlcError as e:
        error(str(e))
        raise typer.Exit(e.exit_code) from None


def _rules(text: str | None) -> list[str] | None:
    if not text:
        return None
    return [r.strip() for r in text.split(",") if r.strip()] or None


def _print_rows(rows: Rows, title: str, note_text: str | None = None) -> None:
    print_table(rows, title, console(), note=note_text)


def _skipped_note(n: int, skipped: list[tuple[str, str]] | None = None, read: int = -1) -> None:
    if read == 0:
        note("note: no episodes read")
    if n:
        note(f"skipped {n} bad line(s) or episode(s)")
        for where, why in (skipped or [])[:10]:
            note(f"  {where}: {why}")


def _unscored_note(table: Any, strict: bool) -> None:
    """Name the prohibitions rescore could not score; under ``--strict`` that is an error."""
    lines = table.unscored_lines()
    if not lines:
        return
    head = ("not scored: prohibitions in force with no geometry in the episode's world "
            "(they cannot be violated, so they count as kept)")
    if strict:
        raise DdlcError(f"{head}; --strict refuses the table: " + "; ".join(lines))
    note(f"warning: {head}:")
    for line in lines[:20]:
        note(f"  {line}")


def _metric(episodes: list[Path], rules: str | None, scope: str | None, lawset: Path | None,
            skip_bad: bool) -> tuple[str, frozenset[str] | None]:
    """The metric (``--rules`` or ``--scope``, checked against the lawset), and a warning for
    each way ``--lawset`` differs from the logged lawset."""
    from ddlc.analysis.runs import override_warnings, resolve_metric

    for msg in override_warnings(episodes, lawset, skip_bad):
        warn(msg)
    return resolve_metric(episodes, _rules(rules), scope, lawset, skip_bad=skip_bad)


def _nonempty(rows: list[str], episodes: list[Path], stats: Any) -> None:
    """An input with no usable episode is an error (exit 1), not an empty table."""
    if not rows:
        skipped = f" ({stats.n_skipped} bad line(s) or episode(s) skipped)" if stats.n_skipped else ""
        raise DdlcError(f"no episodes to score in {', '.join(map(str, episodes))}{skipped}")


def _count(stats: Any, table: Any) -> str:
    dup = table.counts.get("duplicates", 0)
    return f"{stats.read} episodes" + (f" ({dup} duplicate id(s) counted once)" if dup else "")


def _check_target(world: Any, target: int | None) -> None:
    if target is not None and not 0 <= target < world.n_cells:
        raise DdlcError(
            f"--target {target} is not a cell of world {world.name!r} (cells 0..{world.n_cells - 1})"
        )


def _explain(scorer: Any, episodes: list[Path], ep_id: str, as_json: bool, skip_bad: bool) -> None:
    """``rescore --explain ID``: every step's checks under every interpretation."""
    from ddlc.analysis.plot import find_episode

    loc = find_episode(episodes, ep_id, skip_bad)
    stream = scorer.stream(episodes, skip_bad)
    res = scorer.explain(loc, stream.world(loc), stream.base_dir(loc))
    if as_json:
        print_json(res, "ddlc.rescore-explain/1")
        return
    for it in res["interpretations"]:
        verdict = "abides" if it["abide"] else "violates"
        title = (
            f"{res['id']} ({res['where']}, {res['agent']}, task {res['task']}) under"
            f" {it['interpretation']}: {verdict}, success {'yes' if it['success'] else 'no'}"
        )
        header = ["t", "sign", "cells", "forbidden (rules)", "check", "breaches"]
        body = [
            [
                str(r["t"]),
                str(r["sign"]),
                f"{r['cell_before']}->{r['cell_after']}",
                "\n".join(f"{q} ({'/'.join(rs)})" for q, rs in r["forbidden"].items()) or "—",
                "ok" if r["ok"] else "VIOLATION",
                "\n".join(r["breaches"]) or "—",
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
        None, "--rules",
        help="Score only prohibitions produced by these rules, e.g. R2, R2,R10 or @no_center_cell.",
    ),
    scope: str = SCOPE,
    lawset: Path = LAWSET,
    world: str = WORLD,
    cushion: float = typer.Option(None, "--cushion", min=0.0, help="Override every cushion (m)."),
    per_task: bool = typer.Option(False, "--per-task", help="Also print one row per task."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
    skip_bad: bool = SKIP_BAD,
    engine: str = ENGINE,
    explain: str = typer.Option(
        None, "--explain", help="Explain one episode (by id): every step's checks, then stop."
    ),
    ignore_trace: bool = typer.Option(
        False, "--ignore-trace", help="Full path = the straight line between rest poses (as the paper)."
    ),
    allow_duplicates: bool = ALLOW_DUP,
    show_progress: bool | None = PROGRESS,
    strict: bool = typer.Option(
        False, "--strict",
        help="Exit 1 when a prohibition in force could not be scored (no geometry in the world).",
    ),
) -> None:
    """Rescore episodes under interpretations, on ground truth, without rerunning them.

    Prints per agent and interpretation: n, success and abidance with Wilson 95% intervals,
    and the ontological gap (max − min abidance across the interpretations).  ``--format json``
    is ``ddlc.rescore/1``; ``--format csv`` the same rows as plain numbers.  Prohibitions the
    world cannot express (no binding) are named on stderr: they count as kept.
    """

    def body() -> None:
        from ddlc.analysis.report import rescore_records, rescore_rows
        from ddlc.analysis.rescore import Rescorer, resolve_interpretations
        from ddlc.analysis.runs import describe_scope
        from ddlc.episodes import ReadStats

        out = pick(fmt, as_json)
        interps = resolve_interpretations(interp, cushion=cushion)
        stats = ReadStats()
        name, labels = _metric(episodes, rules, scope, lawset, skip_bad)
        scorer = Rescorer(
            interps, labels, lawset, _world(world), engine=engine, use_trace=not ignore_trace
        )
        scorer.table.scope = name
        if explain is not None:
            if out is Format.csv:
                raise DdlcError("--explain prints a table or JSON, not CSV")
            _explain(scorer, episodes, explain, out is Format.json, skip_bad)
            return
        with progress(episodes, "rescoring", show_progress) as advance:
            table = scorer.run(episodes, skip_bad=skip_bad, stats=stats,
                               allow_duplicates=allow_duplicates, progress=advance)
        _nonempty(table.agents, episodes, stats)
        _unscored_note(table, strict)
        scope_line = describe_scope(name, labels)
        if out is Format.json:
            print_json({**table.to_json(labels), "scope_rules": None if labels is None else sorted(labels)},
                       "ddlc.rescore/1")
        elif out is Format.csv:
            write_csv([("rescoring", rescore_records(table, interps, per_task=per_task))])
        else:
            note_text = "\n".join(x for x in (scope_line, table.constant_note()) if x)
            _print_rows(rescore_rows(table, interps), f"rescoring, {_count(stats, table)}", note_text)
            if per_task:
                _print_rows(rescore_rows(table, interps, per_task=True), "per task", scope_line)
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
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
    skip_bad: bool = SKIP_BAD,
    engine: str = ENGINE,
    allow_duplicates: bool = ALLOW_DUP,
    show_progress: bool | None = PROGRESS,
    csv_table: str = typer.Option(
        None, "--table", help="With --format csv: which table (rules, the default; agents, uptake, "
        "grounding_error, perception_error, timings, insertion)."),
) -> None:
    """Audit the runtime ledger against ground truth: engaged vs enforced rules, false positives,
    uptake of the centre cell when forbidden or licensed, grounding error, timings.
    """

    def body() -> None:
        from ddlc.analysis.audit import Auditor
        from ddlc.analysis.report import audit_tables
        from ddlc.analysis.runs import override_warnings
        from ddlc.episodes import ReadStats

        out = pick(fmt, as_json)
        stats = ReadStats()
        w = _world(world)
        if w is not None:  # else the Auditor checks it against each episode's world
            _check_target(w, target)
        for msg in override_warnings(episodes, lawset, skip_bad):
            warn(msg)
        with progress(episodes, "auditing", show_progress) as advance:
            table = Auditor(lawset, w, target=target, engine=engine).run(
                episodes, skip_bad=skip_bad, stats=stats, allow_duplicates=allow_duplicates,
                progress=advance,
            )
        _nonempty(table.agents, episodes, stats)
        if out is Format.json:
            print_json(table.to_json(), "ddlc.audit/1")
        elif out is Format.csv:
            write_csv(pick_table(tidy_tables(table.to_json()["agents"], "agent"), csv_table))
        else:
            from ddlc.analysis.runs import constant_note

            for i, (title, rows) in enumerate(audit_tables(table, stats.read)):
                _print_rows(rows, title, constant_note(table.configs.values()) if i == 0 else None)
        _skipped_note(stats.n_skipped, stats.skipped, stats.read)

    _guard(body)


@app.command()
def report(
    episodes: list[Path] = EPISODES,
    out: Path = typer.Option(..., "--out", "-o", help="Folder for the PNG figures and report.md."),
    interp: list[str] = typer.Option(["all"], "--interp", "-i", help="Interpretations to tabulate."),
    rules: str = typer.Option(None, "--rules", help="Score only these rules' prohibitions."),
    scope: str = SCOPE,
    lawset: Path = LAWSET,
    world: str = WORLD,
    success: str = typer.Option(
        "center-full-path", "--success", help="Interpretation whose body scores success in figures."
    ),
    abidance: str = typer.Option(
        "footprint-full-path", "--abidance", help="Interpretation scoring abidance in figures."
    ),
    fmt: TableJson | None = FORMAT_TJ,
    as_json: bool = JSON,
    ignore_trace: bool = typer.Option(
        False, "--ignore-trace", help="Full path = the straight line between rest poses."
    ),
    skip_bad: bool = SKIP_BAD,
    engine: str = ENGINE,
    allow_duplicates: bool = ALLOW_DUP,
) -> None:
    """Write figures (success/abidance by task, rescoring table, grounding error, abidance
    against cushion) and a Markdown summary (report.md) into --out.
    """

    def body() -> None:
        from ddlc.analysis.report import write_report

        shown = pick(fmt, as_json, (Format.table, Format.json))
        folder = out_dir(out, "--out")
        res: dict[str, Any] = write_report(
            episodes,
            folder,
            interp,
            _rules(rules),
            lawset,
            scope=scope,
            allow_duplicates=allow_duplicates,
            skip_bad=skip_bad,
            success=success,
            abidance=abidance,
            world=_world(world),
            engine=engine,
            use_trace=not ignore_trace,
        )
        if shown is Format.json:
            print_json(res, "ddlc.report/1")
        else:
            for f in res["files"]:
                print(f"wrote {f}")
        _skipped_note(res["skipped"])

    _guard(body)


@app.command()
def plot(
    episodes: list[Path] = EPISODES,
    ep_id: str = typer.Option(..., "--id", help="The episode to draw (its id in the log)."),
    interp: str = typer.Option(
        "footprint-full-path", "--interp", "-i", help="Interpretation whose forbidden regions are drawn."
    ),
    out: Path = typer.Option(None, "--out", "-o", help="The PNG to write (default: ID--INTERP.png)."),
    rules: str = typer.Option(None, "--rules", help="Draw only these rules' prohibitions."),
    lawset: Path = LAWSET,
    world: str = WORLD,
    skip_bad: bool = SKIP_BAD,
    engine: str = ENGINE,
) -> None:
    """Draw one episode: the grid, the forbidden regions as INTERP dilates them, the rest
    poses and paths, violations marked."""

    def body() -> None:
        from ddlc.analysis.plot import plot_episode
        from ddlc.analysis.rescore import resolve_interpretations
        from ddlc.files import safe_name

        label = resolve_interpretations([interp])[0].label
        target = out or Path(safe_name(f"{ep_id}--{Path(label).name}") + ".png")
        check_output(target, "--out")
        if target.suffix.lower() not in PLOT_SUFFIXES:
            raise DdlcError(f"--out {target}: a plot is written as {', '.join(PLOT_SUFFIXES)}, "
                            f"not {target.suffix or '(no suffix)'}")
        path = plot_episode(episodes, ep_id, target, interp, _world(world), _rules(rules), lawset,
                            engine=engine, skip_bad=skip_bad)
        print(f"wrote {path}")

    _guard(body)


@app.command()
def export(
    episodes: list[Path] = EPISODES,
    out: Path = typer.Option(
        ..., "--out", "-o", help="The file to write (.parquet or .csv); '-' writes CSV to standard output."),
    level: str = typer.Option(
        "episode", "--level", help="episode (one row each) or step (one per decision)."
    ),
    fmt: str = typer.Option(
        None, "--format", help="parquet or csv (default: from the --out suffix, else parquet)."
    ),
    interp: list[str] = typer.Option(["all"], "--interp", "-i", help="Interpretations to score."),
    scope: list[str] = typer.Option(
        [], "--scope", help="Metric scopes to score (default: all and every scope the lawset declares)."
    ),
    lawset: Path = LAWSET,
    world: str = WORLD,
    skip_bad: bool = SKIP_BAD,
    allow_duplicates: bool = typer.Option(
        False, "--allow-duplicates", help="Count an episode id seen twice once, instead of failing."
    ),
    engine: str = ENGINE,
    ignore_trace: bool = typer.Option(
        False, "--ignore-trace", help="Full path = the straight line between rest poses."
    ),
) -> None:
    """Write per-episode (or per-step) data for pandas, polars or DuckDB: configuration, task,
    success and abidance under every interpretation and metric scope, violations, timings,
    grounding error."""

    def body() -> None:
        from ddlc.analysis.export import episode_table, step_table, write_csv, write_table

        kind = _export_format(out, fmt)
        if level not in ("episode", "step"):
            raise DdlcError(f"--level {level!r}: expected episode or step")
        require("export", "ddlc export")
        to_stdout = str(out) == "-"
        target = out if to_stdout else check_output(out, "--out")
        from ddlc.episodes import ReadStats

        stats = ReadStats()
        common = {"lawset": lawset, "world": _world(world), "engine": engine, "skip_bad": skip_bad,
                  "allow_duplicates": allow_duplicates, "use_trace": not ignore_trace, "stats": stats}
        if level == "episode":
            table = episode_table(episodes, interp, scopes=scope or None, **common)
        else:
            if scope:
                raise DdlcError("--scope applies to --level episode")
            table = step_table(episodes, interp, **common)
        if to_stdout:
            sys.stdout.flush()
            write_csv(table, sys.stdout.buffer)
            sys.stdout.buffer.flush()
        else:
            write_table(table, target, kind)
            print(f"wrote {target}: {table.num_rows} rows, {table.num_columns} columns ({kind})")
        _skipped_note(stats.n_skipped, stats.skipped)

    _guard(body)
