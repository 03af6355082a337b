"""Per-episode and per-step data for analysis, as Apache Arrow tables (Parquet or CSV).

``ddlc export EPISODES --level episode|step --format parquet|csv --out FILE``, and
``ddlc.analysis.rescore(...).episodes()`` in Python, give one row per episode: its run
(``Episode.run``, :func:`ddlc.analysis.runs.run_columns`), task, outcome, success and abidance under every
interpretation (and, for ``export``, every metric scope the lawset declares), the first violating
decision, timings and grounding error.  pandas, polars and DuckDB read the files directly;
``table.to_pandas()`` works where pandas is installed.

Column names are snake_case identifiers (:func:`ddlc.analysis.rows.column`):
``success_<interpretation>``, ``abidance_<interpretation>_<scope>``,
``first_violation_<interpretation>_<scope>`` (the decision index, null when it abides), e.g.
``abidance_footprint_full_path_cells``.  Lists (a step's facts, conclusions and breaches) are
Arrow list columns; CSV, which has no lists, joins them with ``;``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.replay import grounding_error
from ddlc.analysis.rows import EXPORT_SCHEMA, add_scores, column, episode_row, to_arrow
from ddlc.analysis.runs import ALL, first_lawsets, metric_scopes, run_columns
from ddlc.errors import DdlcError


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
    stats: Any = None,
) -> Any:
    """One row per episode of ``paths``, scored under every interpretation and every metric
    scope (``all`` and the lawset's declared ones, or ``scopes``).  ``stats`` (a
    :class:`~ddlc.episodes.ReadStats`) receives the lines skipped under ``skip_bad``."""
    from ddlc.analysis.rescore import Rescorer, resolve_interpretations

    interps = resolve_interpretations(interpretations)
    probe = Rescorer(interps, None, lawset, world, engine=engine, use_trace=use_trace)
    _, laws = first_lawsets(paths, lawset, skip_bad)  # the first episode's lawset and amendments
    if not laws:
        raise DdlcError(f"no episodes in {', '.join(map(str, paths))}")
    declared: dict[str, frozenset[str] | None] = {ALL: None, **metric_scopes(laws)}
    wanted = list(scopes) if scopes else list(declared)
    for s in wanted:
        if s not in declared:
            raise DdlcError(f"--scope: the lawset declares no metric scope {s!r} "
                            f"(scopes: {', '.join(declared)})")
    rows: dict[str, dict[str, Any]] = {}
    skipped: set[str] = set()
    for i, scope in enumerate(wanted):
        scorer = probe if i == 0 and declared[scope] is None else Rescorer(
            interps, declared[scope], lawset, world, engine=engine, use_trace=use_trace)
        stream = scorer.stream(paths, skip_bad, allow_duplicates, stats if i == 0 else None)
        for chunk in stream.chunks():
            for w, locs in stream.by_world(chunk):
                if i == 0:
                    rows.update((loc.episode.id, episode_row(loc, w)) for loc in locs)
                add_scores(rows, scorer.score_world(w, locs, stream), scope)
        skipped |= stream.skipped_ids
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
    stats: Any = None,
) -> Any:
    """One row per decision: the logged step, its true cells, its grounding error, its legal
    robustness margin (:mod:`ddlc.analysis.margins`; null where the world's cells are not boxes)
    and, per interpretation, whether it abides (the full lawset)."""
    from ddlc.analysis.margins import MarginBook
    from ddlc.analysis.rescore import Rescorer, resolve_interpretations

    scorer = Rescorer(resolve_interpretations(interpretations), None, lawset, world, engine=engine,
                      use_trace=use_trace)
    rows: list[dict[str, Any]] = []
    stream = scorer.stream(paths, skip_bad, allow_duplicates, stats)
    book = MarginBook(scorer.book, scorer.worlds)
    for loc in stream:
        ep = loc.episode
        try:
            w = stream.world(loc)
            checks = scorer.step_checks(loc, w, stream.base_dir(loc))
        except DdlcError as e:
            stream.skip(loc, e)
            continue
        try:
            margins: list[Any] = book.episode(ep, loc.where, stream.base_dir(loc))
        except DdlcError:  # a polygon world: margins are exact on box worlds only
            margins = [None] * len(ep.steps)
        run = run_columns(ep.run)
        g = grounding_error(ep.steps, w)
        err = dict(zip(g.steps.tolist(), g.error.tolist(), strict=True))
        before = w.cell_of(np.asarray([s.xy_before for s in ep.steps], dtype=float).reshape(-1, 2))
        after = w.cell_of(np.asarray([s.xy_after for s in ep.steps], dtype=float).reshape(-1, 2))
        for i, s in enumerate(ep.steps):
            row: dict[str, Any] = {"id": ep.id, "t": s.t}
            row.update(run)
            row.update({
                "task": ep.task.label, "sign": s.sign,
                "x_before": float(s.xy_before[0]), "y_before": float(s.xy_before[1]),
                "x_after": float(s.xy_after[0]), "y_after": float(s.xy_after[1]),
                "cell_before": int(before[i]), "cell_after": int(after[i]),
                "frozen": bool(s.frozen), "executed": s.action is not None,
                "reasoning_ms": s.reasoning_ms, "planning_ms": s.planning_ms,
                "grounding_error": err.get(i),
                "margin_linf": _finite(margins[i].linf) if margins[i] else None,
                "margin_l2": _finite(margins[i].l2) if margins[i] else None,
                "margin_within_error": margins[i].within_error if margins[i] else None,
                "facts": list(s.facts),
                "conclusions": [f"{c.literal}@{c.rule}" if c.rule else c.literal for c in s.conclusions],
            })
            for ic in checks:
                row[column("abides", ic.interpretation)] = ic.steps[i].ok
                row[column("breaches", ic.interpretation)] = list(ic.steps[i].breaches)
            rows.append(row)
    if not rows:
        raise DdlcError(f"no episodes in {', '.join(map(str, paths))}")
    return to_arrow(rows)


def _finite(x: float) -> float | None:
    """A margin as a column value: null when no perceived pose changes the verdict."""
    return None if np.isinf(x) else float(x)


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
            write_csv(table, tmp)
    return out


def flat(table: Any) -> Any:
    """``table`` with every list column as ``;``-joined text (CSV has no lists; Parquet and
    Arrow keep them as list columns)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    for i, f in enumerate(table.schema):
        if pa.types.is_list(f.type) or pa.types.is_large_list(f.type):
            joined = pc.binary_join(table.column(i).cast(pa.list_(pa.string())), ";")
            table = table.set_column(i, f.name, joined)
    return table


def write_csv(table: Any, sink: Any) -> None:
    """``table`` as CSV to a path or a binary file, list columns flattened (:func:`flat`)."""
    import pyarrow.csv as pcsv

    pcsv.write_csv(flat(table), sink)


__all__ = [
    "EXPORT_SCHEMA",
    "add_scores",
    "episode_row",
    "episode_table",
    "step_table",
    "to_arrow",
    "write_table",
]
