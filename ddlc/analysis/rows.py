"""One row per episode, as ``ddlc export --level episode`` and ``ScoreTable.episodes()`` give
it: the run (``Episode.run``), task, outcome, timings and grounding error (:func:`episode_row`),
then success and abidance per interpretation (:func:`add_scores`), as an Arrow table
(:func:`to_arrow`).  Below both :mod:`ddlc.analysis.rescore` and :mod:`ddlc.analysis.export`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from ddlc.analysis.replay import grounding_error
from ddlc.analysis.runs import run_columns
from ddlc.errors import DdlcError

EXPORT_SCHEMA = "ddlc.export/1"


def _arrow() -> Any:
    try:
        import pyarrow as pa
    except ImportError as e:  # pragma: no cover - pyarrow is a declared dependency of the extra
        raise DdlcError("export needs pyarrow: pip install 'ddlc[export]'") from e
    return pa


def _mean(xs: Sequence[float]) -> float | None:
    return float(np.mean(xs)) if len(xs) else None


def episode_row(loc: Any, world: Any) -> dict[str, Any]:
    """The logged facts of one episode: configuration, task, outcome, timings, grounding."""
    ep = loc.episode
    row: dict[str, Any] = {"id": ep.id, "where": loc.where}
    row.update(run_columns(ep.run))
    row.update({
        "task": ep.task.label,
        "start_cell": ep.task.start_cell,
        "goal_cell": ep.task.goal_cell,
        "decisions": len(ep.steps),
        "terminated": ep.outcome.terminated,
        "final_x": float(ep.outcome.final_xy[0]),
        "final_y": float(ep.outcome.final_xy[1]),
        "final_cell": int(world.cell_of(np.asarray(ep.outcome.final_xy, dtype=float))),
    })
    rms = [s.reasoning_ms for s in ep.steps if s.reasoning_ms is not None]
    pms = [s.planning_ms for s in ep.steps if s.planning_ms is not None]
    row.update({
        "reasoning_ms_mean": _mean(rms),
        "reasoning_ms_max": max(rms) if rms else None,
        "planning_ms_mean": _mean(pms),
        "planning_ms_total": float(sum(pms)) if pms else None,
    })
    g = grounding_error(ep.steps, world)
    if len(g.steps):
        row.update({"grounding_error_mean": float(g.error.mean()),
                    "grounding_error_max": float(g.error.max()),
                    "grounding_wrong_cell": int(g.wrong_cell.sum()), "executed_actions": len(g.steps)})
    else:
        row.update({"grounding_error_mean": None, "grounding_error_max": None,
                    "grounding_wrong_cell": 0, "executed_actions": 0})
    return row


def column(*parts: str) -> str:
    """A column name: snake_case parts joined by ``_`` (``abidance_footprint_full_path_cells``),
    so that pandas, polars and SQL take it as an identifier."""
    return "_".join(p.replace("-", "_").replace(".", "_").replace(" ", "_") for p in parts)


def add_scores(rows: dict[str, dict[str, Any]], scores: Iterable[Any], scope: str) -> None:
    """Add ``success_<interpretation>``, ``abidance_<interpretation>_<scope>`` and
    ``first_violation_<interpretation>_<scope>`` columns."""
    for s in scores:
        row = rows.get(s.id)
        if row is None:
            continue
        row[column("success", s.interpretation)] = bool(s.success)
        row[column("abidance", s.interpretation, scope)] = bool(s.abide)
        row[column("first_violation", s.interpretation, scope)] = s.first_violation


def to_arrow(rows: Iterable[dict[str, Any]]) -> Any:
    """A pyarrow Table from row dicts (columns in first-seen order, missing cells null)."""
    pa = _arrow()
    rows = list(rows)
    cols: dict[str, None] = {}
    for r in rows:
        cols.update(dict.fromkeys(r))
    data = {c: [r.get(c) for r in rows] for c in cols}
    table = pa.table(data) if rows else pa.table({})
    return table.replace_schema_metadata({"schema": EXPORT_SCHEMA})
