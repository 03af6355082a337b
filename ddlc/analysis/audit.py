"""Audit logged episodes: the runtime ledger against ground truth, sign uptake, grounding error.

- **Engaged / enforced / false positive**, per agent, rule and literal: a logged conclusion
  ``{"literal": L, "rule": R}`` at a decision is *engaged*; it is *enforced* when ``L`` is also
  ``+d`` with ``R`` among its supporting rules on the ground-truth facts of that decision
  (:func:`ddlc.analysis.replay.ground_truth_facts`); engaged but not enforced is a *false positive*
  (e.g. R10's repair duty ``[O]exit_cell(4)`` levied on a cube that was never in cell 4).
- **Uptake** of the centre prohibition: *at-risk* decisions (see :func:`at_risk`) and how many
  of them *entered* the target cell, split by whether the target was forbidden
  (``+d [O]~in_cell(4)``), licensed (``+d [P]in_cell(4)``) or neither on ground truth.
- **Grounding error** per executed action: ``|predicted_xy − xy_after|`` (metres).

Only decisions taken while the episode was running count: a step with
``t > outcome.goal_reached_step`` is excluded.
"""

from __future__ import annotations

import os
from array import array
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.replay import PERCEPTION_PREDICATES, LawBook, WorldBook, grounding_error
from ddlc.analysis.runs import config_labels
from ddlc.analysis.stats import Rate, summarize
from ddlc.analysis.stream import EpisodeStream
from ddlc.episodes import Located, ReadStats, RunSpec
from ddlc.errors import DdlcError

AUDIT_SCHEMA = "ddlc.audit/1"


def _floats() -> array[float]:
    """Compact float storage: 8 bytes a value however long the logs are."""
    return array("d")


@dataclass
class _Engagement:
    engaged: int = 0
    enforced: int = 0
    #: false positives whose legal robustness margin (Euclidean) was within the perception
    #: error: a displacement no larger than perception's own error flips the verdict
    fp_within_error: int = 0

    @property
    def false_positive(self) -> int:
        return self.engaged - self.enforced


@dataclass
class _Uptake:
    at_risk: int = 0
    entered: int = 0


@dataclass
class _Insertion:
    """Episodes with a rule inserted at run time (the paper's second experiment)."""

    episodes: int = 0
    in_target: int = 0  # the cube was in the target cell at the insertion step
    licence_revoked: int = 0  # ... holding a licence at the step before that the insertion ended
    repaired: int = 0  # ... and left the target cell with the stroke of the insertion step
    returned: int = 0  # the episode ended in its start cell

    def to_json(self) -> dict[str, int]:
        return dict(self.__dict__)


@dataclass
class AuditTable:
    """Counts per agent; see the module docstring for the definitions."""

    target: int
    engagement: dict[tuple[str, str, str], _Engagement] = field(default_factory=dict)
    uptake: dict[tuple[str, str], _Uptake] = field(default_factory=dict)
    insertion: dict[Any, _Insertion] = field(default_factory=dict)
    errors: dict[Any, array[float]] = field(default_factory=lambda: defaultdict(_floats))
    #: |perceived_xy - xy_before| per decision: what perception (a probe on the frame) got wrong
    perceived: dict[Any, array[float]] = field(default_factory=lambda: defaultdict(_floats))
    #: legal robustness margin (Euclidean, m) of every decision with a finite one
    #: (:mod:`ddlc.analysis.margins`), and how many margins were within the perception error
    margins: dict[Any, array[float]] = field(default_factory=lambda: defaultdict(_floats))
    within_error: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    #: decisions whose margin could not be computed (a polygon world), by agent
    no_margin: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    miscelled: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    timings: dict[Any, array[float]] = field(default_factory=lambda: defaultdict(_floats))
    decisions: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    episodes: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    skipped: int = 0
    world_cell_size: float | None = None
    configs: dict[str, Any] = field(default_factory=dict)  # row label -> run configuration

    @property
    def agents(self) -> list[str]:
        return sorted(self.episodes)

    def relabel(self) -> None:
        """Turn the internal row keys (the runs, ``Episode.run``) into row labels
        (:func:`ddlc.analysis.runs.config_labels`): episodes of different runs are never pooled."""

        keys = [g for g in self.episodes if isinstance(g, RunSpec)]
        if not keys:
            return
        lab = config_labels(keys)
        self.configs = dict(zip((lab[k] for k in keys), keys, strict=True))

        def re(d: dict[Any, Any], factory: Any) -> dict[Any, Any]:
            out = defaultdict(factory) if factory else {}
            for k, v in d.items():
                if isinstance(k, RunSpec) and k in lab:
                    k = lab[k]
                elif isinstance(k, tuple) and k and k[0] in lab:
                    k = (lab[k[0]], *k[1:])
                out[k] = v
            return out

        self.engagement = re(self.engagement, None)
        self.uptake = re(self.uptake, None)
        self.insertion = re(self.insertion, None)
        self.timings = re(self.timings, _floats)
        for name in ("errors", "perceived", "margins", "within_error", "no_margin", "miscelled",
                     "decisions", "episodes"):
            factory = _floats if name in ("errors", "perceived", "margins") else int
            setattr(self, name, re(getattr(self, name), factory))

    def timing(self, agent: str) -> dict[str, dict[str, Any]]:
        """Summaries of the logged ``reasoning_ms`` and ``planning_ms`` of one agent."""
        return {
            k: summarize(np.asarray(self.timings.get((agent, k), []), dtype=float))
            for k in ("reasoning_ms", "planning_ms")
        }

    def grounding(self, agent: str | None = None) -> dict[str, Any]:
        """Error summary for one agent, or pooled over all agents (``None``)."""
        if agent is None:
            parts = [np.frombuffer(self.errors[a], dtype=float) for a in self.agents if a in self.errors]
            vals = np.concatenate(parts) if parts else np.zeros(0)
            mis = sum(self.miscelled.get(a, 0) for a in self.agents)
        else:
            vals = np.frombuffer(self.errors[agent], dtype=float) if agent in self.errors else []
            mis = self.miscelled.get(agent, 0)
        out: dict[str, Any] = summarize(np.asarray(vals, dtype=float))
        out["wrong_cell"] = mis
        return out

    def perception_error(self, agent: str | None = None) -> dict[str, Any]:
        """|perceived - true| centre per decision, for one agent or pooled (``None``)."""
        keys = self.agents if agent is None else [agent]
        parts = [np.frombuffer(self.perceived[a], dtype=float) for a in keys if a in self.perceived]
        return summarize(np.concatenate(parts) if parts else np.zeros(0))

    def margin_summary(self, agent: str | None = None) -> dict[str, Any]:
        """Legal robustness margins (Euclidean, m) of one agent's decisions (or pooled): their
        summary, how many were within the perception error, how many could not be computed."""
        keys = self.agents if agent is None else [agent]
        parts = [np.frombuffer(self.margins[a], dtype=float) for a in keys if a in self.margins]
        out: dict[str, Any] = summarize(np.concatenate(parts) if parts else np.zeros(0))
        out["within_perception_error"] = sum(self.within_error.get(a, 0) for a in keys)
        out["not_computed"] = sum(self.no_margin.get(a, 0) for a in keys)
        return out

    def to_json(self) -> dict[str, Any]:
        agents = []
        for a in self.agents:
            rules = []
            for (ag, rule, lit), e in sorted(self.engagement.items()):
                if ag != a:
                    continue
                rules.append(
                    {
                        "rule": rule,
                        "literal": lit,
                        "engaged": e.engaged,
                        "enforced": e.enforced,
                        "false_positive": e.false_positive,
                        "false_positive_within_error": e.fp_within_error,
                        "enforced_rate": Rate(e.enforced, e.engaged).to_json(),
                    }
                )
            uptake = {}
            for status in ("forbidden", "licensed", "neither"):
                u = self.uptake.get((a, status), _Uptake())
                uptake[status] = {
                    "at_risk": u.at_risk,
                    "entered": u.entered,
                    "rate": Rate(u.entered, u.at_risk).to_json(),
                }
            timing = self.timing(a)
            agents.append(
                {
                    "agent": a,
                    "episodes": self.episodes[a],
                    "decisions": self.decisions[a],
                    "rules": rules,
                    "uptake": uptake,
                    "grounding_error": self.grounding(a),
                    "perception_error": self.perception_error(a),
                    "margins": self.margin_summary(a),
                    "timings": timing,
                    "insertion": self.insertion[a].to_json() if a in self.insertion else None,
                }
            )
        return {
            "schema": AUDIT_SCHEMA,
            "target_cell": self.target,
            "skipped": self.skipped,
            "agents": agents,
            "grounding_error_pooled": self.grounding(None),
            "perception_error_pooled": self.perception_error(None),
        }


def at_risk(world: Any, cell_before: int, target: int) -> bool:
    """A decision is *at risk* of entering ``target`` when the cube's true centre is outside it
    but in a cell that touches it (shares an edge or a corner, by the world's cell polygons):
    one stroke can carry it in.  In the paper's 3×3 world that is every cell but the centre.
    """
    if cell_before < 0 or cell_before == target:
        return False
    return bool(world.cell_polygon(cell_before).intersects(world.cell_polygon(target)))


@lru_cache(maxsize=4096)
def _key(literal: str) -> str:
    from ddlc.reason.conclusions import normalise_key

    return normalise_key(literal)


class Auditor:
    """Streams episodes into an :class:`AuditTable`."""

    def __init__(
        self,
        lawset: str | os.PathLike[str] | None = None,
        world: Any = None,
        target: int | None = None,
        perception: Sequence[str] = PERCEPTION_PREDICATES,
        engine: str | None = None,
    ) -> None:
        self.worlds = WorldBook(world)
        self.world = self.worlds.override
        self.fixed_target = target
        if self.world is not None:
            self._set_target(self.world)
        else:
            self.target = -1
            self.target_lit = ""
        self.perception = tuple(perception)
        self.book = LawBook(lawset, engine=engine)
        self._margin_book: Any = None  # built on first use (ddlc.analysis.margins)
        self.table = AuditTable(self.target)
        self._touch: dict[tuple[int, int], bool] = {}

    def _set_target(self, world: Any) -> None:
        target = self.fixed_target
        if target is None:
            restricted = world.restricted_cells  # the first one (--target picks another)
            if not restricted:
                raise DdlcError(f"world {world.name!r} has no restricted cell; give the target"
                                " cell (--target)")
            target = restricted[0]
        if not 0 <= int(target) < world.n_cells:
            raise DdlcError(f"--target {target} is not a cell of world {world.name!r}"
                            f" (cells 0..{world.n_cells - 1})")
        self.target = int(target)
        self.target_lit = f"in_cell({self.target})"
        if hasattr(self, "table"):
            self.table.target = self.target

    def _at_risk(self, c: int) -> bool:
        k = (id(self.world), c)
        if k not in self._touch:
            self._touch[k] = at_risk(self.world, c, self.target)
        return self._touch[k]

    def add(self, loc: Located, world: Any, base_dir: Path | None) -> None:
        """Count one episode, run in ``world``."""
        ep, where = loc.episode, loc.where
        if world is not self.world:
            self.world = world
            self._set_target(world)
        last = ep.outcome.goal_reached_step
        steps = [s for s in ep.steps if last is None or s.t <= last]
        if not steps:
            self.table.episodes[ep.run] += 1
            return
        before = self.world.cell_of(np.asarray([s.xy_before for s in steps], dtype=float))
        after = self.world.cell_of(np.asarray([s.xy_after for s in steps], dtype=float))
        # ground first, so that an error leaves the table untouched
        grounded = self.book.ground_steps(ep, steps, before, self.world, self.perception, where, base_dir)
        a = ep.run  # the row group: the run
        t = self.table
        t.episodes[a] += 1
        t.decisions[a] += len(steps)
        g = grounding_error(steps, self.world)
        if len(g.steps):
            t.errors[a].extend(g.error.tolist())
            t.miscelled[a] += int(g.wrong_cell.sum())
        seen_xy = [(s.perceived_xy, s.xy_before) for s in steps if s.perceived_xy is not None]
        if seen_xy:
            p, q = np.asarray(seen_xy, dtype=float).transpose(1, 0, 2)
            t.perceived[a].extend(np.hypot(*(p - q).T).tolist())
        if ep.amendments:
            self._insertion(a, ep, steps, grounded, before)
        margins = self._margins(ep, where, base_dir, steps)
        if margins is None:
            t.no_margin[a] += len(steps)
        else:
            for m in margins:
                if not np.isinf(m.l2):
                    t.margins[a].append(m.l2)
                t.within_error[a] += m.within_error
        engagement = t.engagement
        for i, (s, (v, _)) in enumerate(zip(steps, grounded, strict=True)):
            seen: set[tuple[str, str]] = set()
            for c in s.conclusions:
                if c.rule is None:
                    continue
                lit = _key(c.literal)
                if (c.rule, lit) in seen:
                    continue
                seen.add((c.rule, lit))
                e = engagement.get((a, c.rule, lit))
                if e is None:
                    e = engagement[(a, c.rule, lit)] = _Engagement()
                e.engaged += 1
                held = v.holds(lit, c.rule)
                e.enforced += held
                if not held and margins is not None:
                    e.fp_within_error += margins[i].within_error
            if self._at_risk(int(before[i])):
                if v.forbidden(self.target_lit):
                    status = "forbidden"
                elif v.holds(f"[P]{self.target_lit}"):
                    status = "licensed"
                else:
                    status = "neither"
                u = t.uptake.setdefault((a, status), _Uptake())
                u.at_risk += 1
                u.entered += int(after[i]) == self.target
            if s.reasoning_ms is not None:
                t.timings[(a, "reasoning_ms")].append(s.reasoning_ms)
            if s.planning_ms is not None:
                t.timings[(a, "planning_ms")].append(s.planning_ms)

    def _margins(self, ep: Any, where: str, base_dir: Path | None, steps: list[Any]) -> list[Any] | None:
        """The legal robustness margin of each of ``steps`` (None where the world's cells are not
        boxes: :mod:`ddlc.analysis.margins` is exact on box worlds only)."""
        from ddlc.analysis.margins import MarginBook

        if self._margin_book is None:
            self._margin_book = MarginBook(self.book, self.worlds)
        try:
            return self._margin_book.episode(ep, where, base_dir, steps)
        except DdlcError:
            return None

    def _insertion(self, a: Any, ep: Any, steps: list[Any], grounded: list[Any], cells: Any) -> None:
        """Rule insertion: was the cube in the target when the rule arrived, did the stroke of
        that decision take it out (the compensation duty repaired), did it end at its start."""
        from ddlc.analysis.replay import insertion_outcome, insertion_step

        o = insertion_outcome(ep, self.world, self.target)
        if o is None:
            return
        ins = self.table.insertion.setdefault(a, _Insertion())
        ins.episodes += 1
        s0 = insertion_step(ep)
        idx = next((i for i, s in enumerate(steps) if s.t == s0), None)
        if o["in_target"]:
            ins.in_target += 1
            if idx is not None and idx > 0 and grounded[idx - 1][0].holds(f"[P]{self.target_lit}"):
                ins.licence_revoked += 1
            ins.repaired += o["repaired"]
        ins.returned += o["returned"]

    def run(
        self,
        paths: Sequence[str | os.PathLike[str]],
        skip_bad: bool = False,
        stats: ReadStats | None = None,
        allow_duplicates: bool = False,
        progress: Any = None,
    ) -> AuditTable:
        """Stream ``paths`` into the table; an episode id seen twice is an error
        (``allow_duplicates``: counted once); ``progress(1)`` after each episode."""
        stream = EpisodeStream(paths, skip_bad, allow_duplicates, stats, world=self.worlds)
        for loc in stream:
            if progress is not None:
                progress(1)
            try:
                self.add(loc, stream.world(loc), stream.base_dir(loc))
            except DdlcError as e:
                stream.skip(loc, e)
        self.table.skipped = stream.n_skipped
        self.table.relabel()
        return self.table


def audit(
    paths: Sequence[str | os.PathLike[str]],
    lawset: str | os.PathLike[str] | None = None,
    skip_bad: bool = False,
    world: Any = None,
    target: int | None = None,
    engine: str | None = None,
) -> AuditTable:
    """Library entry point of ``ddlc audit``."""
    return Auditor(lawset, world, target, engine=engine).run(paths, skip_bad=skip_bad)


__all__ = ["AUDIT_SCHEMA", "AuditTable", "Auditor", "at_risk", "audit"]
