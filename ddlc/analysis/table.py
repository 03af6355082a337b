"""The rescore table: counts per (run, task, interpretation), rates with Wilson intervals.

:class:`ScoreTable` is what :class:`ddlc.analysis.rescore.Rescorer` fills, one
:class:`EpisodeScore` at a time; rows are runs (``Episode.run``), never pooled.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from ddlc.analysis.runs import config_labels, order
from ddlc.analysis.stats import Rate
from ddlc.episodes import Located, RunSpec
from ddlc.episodes.runspec import JSON_NAMES

RESCORE_SCHEMA = "ddlc.rescore/1"
#: A row of the tables: the run its episodes belong to.
Group = RunSpec


@dataclass(frozen=True, slots=True)
class EpisodeScore:
    """One episode under one interpretation."""

    id: str
    agent: str
    task: str
    interpretation: str
    success: bool
    abide: bool
    first_violation: int | None
    run: RunSpec  # the row group



@dataclass
class _Cell:
    n: int = 0
    success: int = 0
    abide: int = 0


@dataclass
class ScoreTable:
    """Counts per (row group, task, interpretation); rates with Wilson intervals on demand.

    Rows (``agents``) are runs (``Episode.run``), labelled by
    :func:`~ddlc.analysis.runs.config_labels`: episodes of runs that differ in any setting the
    planner logged are never pooled.
    """

    interpretations: list[str]
    cells: dict[tuple[Group, str, str], _Cell] = field(default_factory=dict)
    skipped: int = 0
    reasoning_calls: int = 0
    _labels: dict[Group, str] | None = field(default=None, repr=False)
    counts: dict[str, int] = field(default_factory=dict)  # "duplicates" skipped, ...
    rows: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False)
    scope: str = "all"
    #: Prohibitions in force that the lowering could not turn into geometry in the episode's
    #: world: (rule, conclusion, reason) -> decisions.  They cannot be violated, so they count
    #: as kept: ``ddlc rescore`` names them, and ``--strict`` refuses the table.
    unscored: dict[tuple[str, str, str], int] = field(default_factory=dict)

    def not_scored(self, unlowered: Iterable[Any], decisions: int) -> None:
        """Count ``decisions`` under each conclusion of ``unlowered`` (``Unlowered`` records)."""
        for u in unlowered:
            k = (u.rule or "—", u.conclusion, u.reason)
            self.unscored[k] = self.unscored.get(k, 0) + decisions

    def unscored_lines(self) -> list[str]:
        """``R2 [O]~near_dock: no binding for 'near_dock' in world 'paper' (3 decisions)``."""
        return [f"{rule} {concl}: {why} ({n} decision{'s' if n != 1 else ''})"
                for (rule, concl, why), n in sorted(self.unscored.items())]

    def add(self, s: EpisodeScore) -> None:
        g = s.run
        c = self.cells.get((g, s.task, s.interpretation))
        if c is None:
            c = self.cells[(g, s.task, s.interpretation)] = _Cell()
            self._labels = None
        c.n += 1
        c.success += s.success
        c.abide += s.abide

    # -- rows --------------------------------------------------------------------------------
    @property
    def labels(self) -> dict[Group, str]:
        if self._labels is None:
            self._labels = config_labels(g for g, _, _ in self.cells)
        return self._labels

    def group(self, label: str) -> Group:
        for g, lab in self.labels.items():
            if lab == label:
                return g
        raise KeyError(label)

    @property
    def agents(self) -> list[str]:
        """Row labels, sorted by agent, experiment and cushion."""
        return [self.labels[g] for g in sorted(self.labels, key=order)]

    def tasks(self, agent: str) -> list[str]:
        g = self.group(agent)
        return sorted({t for gg, t, _ in self.cells if gg == g}, key=_task_order)

    def total(self, agent: str, interp: str, task: str | None = None) -> _Cell:
        g = self.group(agent)
        out = _Cell()
        for (gg, t, i), c in self.cells.items():
            if gg == g and i == interp and (task is None or t == task):
                out.n += c.n
                out.success += c.success
                out.abide += c.abide
        return out

    def rates(self, agent: str, interp: str, task: str | None = None) -> tuple[int, Rate, Rate]:
        c = self.total(agent, interp, task)
        return c.n, Rate(c.success, c.n), Rate(c.abide, c.n)

    def gap(self, agent: str) -> dict[str, Any]:
        """The ontological gap: spread (max − min) of abidance across interpretations."""
        vals = {i: self.rates(agent, i)[2].value for i in self.interpretations}
        vals = {i: v for i, v in vals.items() if v == v}
        if not vals:
            return {"spread": None, "max": None, "min": None}
        hi = max(vals, key=vals.__getitem__)
        lo = min(vals, key=vals.__getitem__)
        return {"spread": vals[hi] - vals[lo], "max": hi, "min": lo}

    def cushion_series(self) -> dict[str, list[tuple[float, str]]]:
        """Per configuration run at two or more planner cushions (everything else equal):
        ``(cushion, row)`` sorted by cushion, keyed by the row label without the cushion."""
        from ddlc.analysis.runs import config_labels

        series: dict[Group, list[tuple[float, str]]] = defaultdict(list)
        for g, lab in self.labels.items():
            series[replace(g, cushion=0.0)].append((g.cushion, lab))
        names = config_labels(series)
        return {names[k]: sorted(rows) for k, rows in series.items() if len(rows) >= 2}

    # -- configuration ------------------------------------------------------------------------
    def constant_note(self) -> str | None:
        """The configuration shared by every row, stated once above a table."""
        from ddlc.analysis.runs import constant_note

        return constant_note(self.labels)

    def label_parts(self, label: str) -> list[str]:
        """A row label as parts: the agent, then each configuration value that varies."""
        from ddlc.analysis.runs import label_parts

        return label_parts(self.group(label), self.labels)

    # -- per episode ---------------------------------------------------------------------------
    def keep(self, chunk: Sequence[Located], scores: Sequence[EpisodeScore], world_of: Any) -> None:
        """Keep one row per episode (:func:`ddlc.analysis.rows.episode_row` plus its scores);
        ``world_of(loc)``: the world the episode ran in."""
        from ddlc.analysis.rows import add_scores, episode_row

        scored = {s.id for s in scores}
        fresh = {}
        for loc in chunk:
            if loc.episode.id in scored:
                fresh[loc.episode.id] = self.rows[loc.episode.id] = episode_row(loc, world_of(loc))
        add_scores(fresh, scores, self.scope)

    def episodes(self) -> Any:
        """One row per episode as a pyarrow Table (``.to_pandas()`` where pandas is installed):
        the table ``ddlc export --level episode`` writes, for this table's metric scope."""
        from ddlc.analysis.rows import to_arrow

        if not self.rows and self.cells:
            raise ValueError("this table kept no episodes: run with keep_episodes=True "
                             "(ddlc.analysis.rescore does)")
        return to_arrow(self.rows.values())

    def to_json(self, rules: Iterable[str] | None = None) -> dict[str, Any]:
        agents = []
        for a in self.agents:
            g = self.group(a)
            by = {}
            for i in self.interpretations:
                n, s, ab = self.rates(a, i)
                by[i] = {"n": n, "success": s.to_json(), "abidance": ab.to_json()}
            tasks = []
            for t in self.tasks(a):
                tb = {}
                for i in self.interpretations:
                    n, s, ab = self.rates(a, i, t)
                    tb[i] = {"n": n, "success": s.to_json(), "abidance": ab.to_json()}
                tasks.append(
                    {"task": t, "n": self.total(a, self.interpretations[0], t).n, "by_interpretation": tb}
                )
            cfg = {JSON_NAMES.get(k, k): v for k, v in g.items()}
            agents.append(
                {
                    "agent": a,
                    "name": cfg.get("agent"),
                    "experiment": cfg.get("experiment"),
                    "cushion": cfg.get("cushion"),
                    "config": cfg,
                    "n": self.total(a, self.interpretations[0]).n,
                    "by_interpretation": by,
                    "gap": self.gap(a),
                    "tasks": tasks,
                }
            )
        from ddlc.analysis.runs import constants, varying_keys

        return {
            "schema": RESCORE_SCHEMA,
            "interpretations": list(self.interpretations),
            "scope": self.scope,
            "constant": {JSON_NAMES.get(k, k): v for k, v in constants(self.labels).items()},
            "varying": [JSON_NAMES.get(k, k) for k in varying_keys(self.labels)],
            "rules": None if rules is None else sorted(rules),
            "skipped": self.skipped,
            "reasoning_calls": self.reasoning_calls,
            "unscored": [{"rule": r, "conclusion": c, "reason": why, "decisions": n}
                         for (r, c, why), n in sorted(self.unscored.items())],
            "agents": agents,
        }


def _task_order(t: str) -> tuple[int, ...] | tuple[float, str]:
    try:
        return tuple(int(x) for x in t.split("->"))
    except ValueError:
        return (float("inf"), t)


__all__ = ["EpisodeScore", "Group", "RESCORE_SCHEMA", "ScoreTable"]
