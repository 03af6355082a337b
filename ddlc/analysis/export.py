"""Per-episode and per-step data for analysis, as Apache Arrow tables (Parquet or CSV).

``ddlc export EPISODES --level episode|step --format parquet|csv --out FILE``, and
``ddlc.analysis.rescore(...).episodes()`` in Python, give one row per episode: its run configuration
(:func:`ddlc.analysis.runs.run_config`), task, outcome, success and abidance under every
interpretation (and, for ``export``, every metric scope the lawset declares), the first violating
decision, timings and grounding error.  pandas, polars and DuckDB read the files directly;
``table.to_pandas()`` works where pandas is installed.

Column names: ``success.<interpretation>``, ``abidance.<interpretation>.<scope>``,
``first_violation.<interpretation>.<scope>`` (the decision index, null when it abides).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.rows import EXPORT_SCHEMA, add_scores, episode_row, to_arrow
from ddlc.analysis.runs import ALL, CONFIG_KEYS, run_config
from ddlc.errors import DdlcError


def scopes_of(scorer: Any, loc: Any) -> dict[str, frozenset[str] | None]:
    """``all`` and every metric scope of the lawset (and amendments) of episode ``loc``."""
    from ddlc.analysis.runs import metric_scopes

    out: dict[str, frozenset[str] | None] = {ALL: None}
    out.update(metric_scopes(lawsets_of(scorer.book, loc)))
    return out


def lawsets_of(book: Any, loc: Any) -> list[Any]:
    """The base lawset (or ``--lawset``) and the amendments an episode was run with."""
    from ddlc.analysis.rescore import log_dir

    ep = loc.episode
    base_dir = log_dir(loc.where, {})
    base = book.override if book.override is not None else book.lawset(ep.lawset, loc.where, base_dir)
    return [base, *(book.lawset(a, loc.where, base_dir) for a in ep.amendments)]


def _first(paths: Sequence[Any], skip_bad: bool) -> Any:
    from ddlc.episodes import read_episodes

    for loc in read_episodes(paths, skip_bad=skip_bad, located=True):
        return loc
    raise DdlcError(f"no episodes in {', '.join(map(str, paths))}")


def episode_table(
    paths: Sequence[str | os.PathLike[str]],
    interpretations: Sequence[str] | None = None,
    lawset: str | os.PathLike[str] | None = None,
    world: Any = None,
    engine: str | None = None,
    skip_bad: bool = False,
    allow_duplicates: bool = False,
    use_trace: bool = True,
    scopes: Sequence[str] | None = None,
) -> Any:
    """One row per episode of ``paths``, scored under every interpretation and every metric
    scope (``all`` and the lawset's declared ones, or ``scopes``)."""
    from ddlc.analysis.rescore import Rescorer, _chunks, log_dir, resolve_interpretations
    from ddlc.analysis.runs import unique_episodes
    from ddlc.episodes import read_episodes

    interps = resolve_interpretations(interpretations)
    probe = Rescorer(interps, None, lawset, world, engine=engine, use_trace=use_trace)
    declared = scopes_of(probe, _first(paths, skip_bad))
    wanted = list(scopes) if scopes else list(declared)
    for s in wanted:
        if s not in declared:
            raise DdlcError(f"--scope: the lawset declares no metric scope {s!r} "
                            f"(scopes: {', '.join(declared)})")
    rows: dict[str, dict[str, Any]] = {}
    for i, scope in enumerate(wanted):
        scorer = probe if i == 0 and declared[scope] is None else Rescorer(
            interps, declared[scope], lawset, world, engine=engine, use_trace=use_trace)
        base_dirs: dict[str, Path] = {}
        skipped: set[str] = set()

        def skip(loc: Any, e: DdlcError, _s: set[str] = skipped) -> None:
            _s.add(loc.episode.id)

        located = unique_episodes(read_episodes(paths, skip_bad=skip_bad, located=True),
                                  allow=allow_duplicates)
        for chunk in _chunks(located):
            if i == 0:
                for loc in chunk:
                    try:
                        w = scorer.worlds.world(loc.episode, loc.where, log_dir(loc.where, base_dirs))
                    except DdlcError:
                        if not skip_bad:
                            raise
                        continue
                    rows[loc.episode.id] = episode_row(loc, w)
            scores = scorer.score_chunk(chunk, base_dirs, skip if skip_bad else None)
            add_scores(rows, scores, scope)
        for eid in skipped:
            rows.pop(eid, None)
    if not rows:
        raise DdlcError(f"no episodes in {', '.join(map(str, paths))}")
    return to_arrow(rows.values())


def step_table(
    paths: Sequence[str | os.PathLike[str]],
    interpretations: Sequence[str] | None = None,
    lawset: str | os.PathLike[str] | None = None,
    world: Any = None,
    engine: str | None = None,
    skip_bad: bool = False,
    allow_duplicates: bool = False,
    use_trace: bool = True,
) -> Any:
    """One row per decision: the logged step, its true cells, its grounding error and, per
    interpretation, whether it abides (the full lawset)."""
    from ddlc.analysis.rescore import Rescorer, log_dir, resolve_interpretations
    from ddlc.analysis.runs import unique_episodes
    from ddlc.episodes import read_episodes

    scorer = Rescorer(resolve_interpretations(interpretations), None, lawset, world, engine=engine,
                      use_trace=use_trace)
    rows: list[dict[str, Any]] = []
    base_dirs: dict[str, Path] = {}
    located = unique_episodes(read_episodes(paths, skip_bad=skip_bad, located=True),
                              allow=allow_duplicates)
    for loc in located:
        ep = loc.episode
        try:
            res = scorer.explain(loc, log_dir(loc.where, base_dirs))
        except DdlcError:
            if skip_bad:
                continue
            raise
        cfg = dict(run_config(ep))
        w = scorer.world  # explain() switched to the episode's world
        for i, s in enumerate(ep.steps):
            row: dict[str, Any] = {"id": ep.id, "t": s.t}
            row.update({k: cfg.get(k) for k in CONFIG_KEYS})
            row.update({
                "task": ep.task.label, "sign": s.sign,
                "x_before": float(s.xy_before[0]), "y_before": float(s.xy_before[1]),
                "x_after": float(s.xy_after[0]), "y_after": float(s.xy_after[1]),
                "cell_before": int(w.cell_of(np.asarray(s.xy_before, dtype=float))),
                "cell_after": int(w.cell_of(np.asarray(s.xy_after, dtype=float))),
                "frozen": bool(s.frozen), "executed": s.action is not None,
                "reasoning_ms": s.reasoning_ms, "planning_ms": s.planning_ms,
                "grounding_error": (float(np.hypot(s.predicted_xy[0] - s.xy_after[0],
                                                   s.predicted_xy[1] - s.xy_after[1]))
                                    if s.predicted_xy and s.action is not None else None),
                "facts": ";".join(s.facts),
                "conclusions": ";".join(f"{c.literal}@{c.rule}" if c.rule else c.literal
                                        for c in s.conclusions),
            })
            for it in res["interpretations"]:
                st = it["steps"][i]
                row[f"abides.{it['interpretation']}"] = bool(st["ok"])
                row[f"breaches.{it['interpretation']}"] = ";".join(st["breaches"])
            rows.append(row)
    if not rows:
        raise DdlcError(f"no episodes in {', '.join(map(str, paths))}")
    return to_arrow(rows)


def write_table(table: Any, out: str | os.PathLike[str], fmt: str) -> Path:
    """Write an Arrow table as Parquet or CSV, atomically (:func:`ddlc.files.atomic_path`)."""
    from ddlc.files import atomic_path

    out = Path(out)
    if fmt not in ("parquet", "csv"):
        raise DdlcError(f"--format {fmt!r}: expected parquet or csv")
    with atomic_path(out) as tmp:
        if fmt == "parquet":
            import pyarrow.parquet as pq

            pq.write_table(table, tmp)
        else:
            import pyarrow.csv as pcsv

            pcsv.write_csv(table, tmp)
    return out


__all__ = [
    "EXPORT_SCHEMA",
    "add_scores",
    "episode_row",
    "episode_table",
    "step_table",
    "to_arrow",
    "write_table",
]
