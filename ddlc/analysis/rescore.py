"""Rescore logged episodes under other interpretations of the law, without rerunning them.

For every episode and every interpretation: re-run the reasoner on the **ground-truth facts**
of each decision (see :func:`ground_truth_facts`) to learn which prohibitions were really in
force, lower them with the interpretation (``ddlc.lower.compile.lower``) and check the realised
trajectory against the resulting constraint set; success is the cube (centre or footprint,
by the interpretation's body) ending in the task's goal cell.

Two caches make this cheap: one reasoner per lawset identity (base lawset + the amendments in
force at a step), and one reasoning call per distinct ground-truth fact set (steps of many
episodes share facts); one constraint set per distinct set of prohibitions and interpretation.
Episodes are streamed in chunks, so memory stays flat however long the logs are.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis import duties as duty_judge
from ddlc.analysis.replay import (
    PERCEPTION_PREDICATES,
    LawBook,
    Verdict,
    WorldBook,
    ground_truth_facts,
    log_dir,
    perceived_of,
    verdict_of,
    xy_array,
)
from ddlc.analysis.stream import EpisodeStream
from ddlc.analysis.table import RESCORE_SCHEMA, EpisodeScore, Group, ScoreTable
from ddlc.episodes import Episode, Located, ReadStats, Step
from ddlc.episodes.log import gc_paused
from ddlc.errors import DdlcError

#: ``--interp all``: the four built-ins, in the column order of the paper's Table 2.
BUILTIN_INTERPRETATIONS = (
    "center-full-path",
    "footprint-full-path",
    "center-at-rest",
    "footprint-at-rest",
)
#: The paper's implemented metrics (bold in its Table 2): success on the centre, abidance on the
#: footprint along the full path.
PAPER_SUCCESS = "center-full-path"
PAPER_ABIDANCE = "footprint-full-path"
# --------------------------------------------------------------------------------------------
# interpretations and constraint sets, cached
# --------------------------------------------------------------------------------------------
def resolve_interpretations(
    specs: Sequence[str] | None, default: str = "all", cushion: float | None = None
) -> list[Any]:
    """``all`` (the four built-ins), built-in names or TOML files -> ``Interpretation`` values.

    ``cushion`` (when given) replaces every interpretation's own cushion.
    """
    from ddlc.lower.interpret import load_interpretation

    names: list[str] = []
    for s in specs or [default]:
        for part in s.split(","):
            part = part.strip()
            if not part:
                continue
            names.extend(BUILTIN_INTERPRETATIONS if part == "all" else [part])
    out = []
    seen: set[str] = set()
    for n in names:
        interp = load_interpretation(n, cushion=cushion)
        label = _interp_label(interp)
        if label not in seen:
            seen.add(label)
            out.append(interp)
    return out


def _interp_label(interp: Any) -> str:
    return str(interp.label)


class Lowering:
    """One constraint set per (set of prohibitions in force, interpretation)."""

    def __init__(self, world: Any) -> None:
        self.world = world
        self._cs: dict[tuple[Any, ...], Any] = {}
        self._forb: dict[tuple[int, frozenset[str] | None], tuple[Verdict, frozenset[str], bool]] = {}
        self._duties: dict[tuple[int, frozenset[str] | None], tuple[Verdict, bool]] = {}

    def forbidden(self, verdict: Verdict, rules: frozenset[str] | None) -> tuple[frozenset[str], bool]:
        """The literals ``verdict`` forbids (only ``rules``' if given), and whether lowering
        them needs the step's facts (a binding with ``where``, e.g. ``start_cell(S)``)."""
        k = (id(verdict), rules)
        hit = self._forb.get(k)
        if hit is None or hit[0] is not verdict:
            forb = frozenset(q for q in verdict.prohibited if verdict.forbidden(q, rules))
            needs = any(
                (b := self.world.binding_for(q.lstrip("~"))) is not None and bool(b[0].where) for q in forb
            )
            hit = (verdict, forb, needs)  # holding the verdict keeps its id unique
            self._forb[k] = hit
        return hit[1], hit[2]

    def has_duties(self, verdict: Verdict, rules: frozenset[str] | None) -> bool:
        """Whether ``verdict`` has a duty :mod:`ddlc.analysis.duties` judges (motion, exit)."""
        k = (id(verdict), rules)
        hit = self._duties.get(k)
        if hit is None or hit[0] is not verdict:
            hit = self._duties[k] = (verdict, bool(duty_judge.duties_in_force(verdict, self.world, rules)))
        return hit[1]

    def constraints(
        self, verdict: Verdict, rules: frozenset[str] | None, interp: Any, facts: tuple[str, ...]
    ) -> tuple[Any, frozenset[str]]:
        """The constraint set for the prohibitions of ``verdict`` (only ``rules``' if given)."""
        forb, needs_facts = self.forbidden(verdict, rules)
        ck = (forb, _interp_label(interp), facts if needs_facts else None)
        cs = self._cs.get(ck)
        if cs is None:
            from ddlc.lower.compile import lower

            concl = _only_prohibitions(verdict.conclusions, forb)
            cs = lower(concl, interp, self.world, facts=list(facts), policy="ignore")
            self._cs[ck] = cs
        return cs, forb


def _only_prohibitions(conclusions: Any, forbidden: frozenset[str]) -> Any:
    """A copy of ``conclusions`` whose only obligations in force are the given prohibitions."""

    from ddlc.lang.theory import GLit

    keep = {"[O]" + str(GLit.of(q).complement()) for q in forbidden}
    proved = {}
    for k, tags in conclusions.proved.items():
        if k.startswith(("[O]", "[P]")) and "+d" in tags and k not in keep:
            proved[k] = frozenset(t for t in tags if t != "+d")
        else:
            proved[k] = tags
    return replace(conclusions, proved=proved, _violations=None)


# --------------------------------------------------------------------------------------------
# scoring
# --------------------------------------------------------------------------------------------
def _segments(
    steps: Sequence[Step], before: np.ndarray, after: np.ndarray, use_trace: bool = True
) -> tuple[np.ndarray, ...]:
    """Every segment of every step's path (through its trace when logged, unless
    ``use_trace`` is off: then the straight line) and its step index."""
    traced = [i for i, s in enumerate(steps) if s.trace] if use_trace else []
    if not traced:
        return before, after, np.arange(len(steps))
    plain = np.ones(len(steps), dtype=bool)
    plain[traced] = False
    lines = [((s := steps[i]).xy_before, *s.trace, s.xy_after) for i in traced]  # type: ignore[misc]
    n = np.fromiter(map(len, lines), dtype=int, count=len(lines))  # each traced step's polyline
    pl = xy_array(chain.from_iterable(lines), int(n.sum()))
    inner = np.ones(len(pl) - 1, dtype=bool)  # a segment does not join two polylines
    inner[np.cumsum(n)[:-1] - 1] = False
    a0, a1 = pl[:-1][inner], pl[1:][inner]
    own = np.repeat(np.asarray(traced), n - 1)
    return (np.concatenate([before[plain], a0]), np.concatenate([after[plain], a1]),
            np.concatenate([np.flatnonzero(plain), own]))


def abides(
    cs: Any, timing: str, before: np.ndarray, after: np.ndarray,
    segments: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """The abidance judge: ``(N,)`` whether each step keeps ``cs`` -- both rest poses valid and,
    under ``full_path`` timing, every ``segments`` piece (``(a0, a1, step index)``, see
    :func:`_segments`) of its path."""
    ok = np.asarray(cs.state_valid(before), dtype=bool) & np.asarray(cs.state_valid(after), dtype=bool)
    if timing == "full_path" and segments is not None:
        a0, a1, own = segments
        if len(own):
            ok[own[~np.asarray(cs.segment_valid(a0, a1), dtype=bool)]] = False
    return ok


#: ``first_bad`` of an episode with no bad step.
_NONE = np.iinfo(np.int64).max


class _NoWorld:
    """An episode record with no world (for the default world)."""

    world = None


_NO_WORLD: Any = _NoWorld()


class Rescorer:
    """Rescore episodes under interpretations; aggregate per run and per task, streaming.

    Every method that needs a world takes it as an argument (:meth:`EpisodeStream.world` gives
    an episode's); the scorer holds no current world."""

    def __init__(
        self,
        interpretations: Sequence[Any],
        rules: Iterable[str] | None = None,
        lawset: str | os.PathLike[str] | None = None,
        world: Any = None,
        perception: Sequence[str] = PERCEPTION_PREDICATES,
        engine: str | None = None,
        use_trace: bool = True,
    ) -> None:
        self.use_trace = use_trace
        self.interps = list(interpretations)
        self.rules = None if rules is None else frozenset(rules)
        self.worlds = WorldBook(world)
        self.perception = tuple(perception)
        self.book = LawBook(lawset, engine=engine)
        self._lowerings: dict[int, Lowering] = {}
        self.table = ScoreTable([_interp_label(i) for i in self.interps])
        self._goal_regions: dict[tuple[int, int, str], Any] = {}

    @property
    def default_world(self) -> Any:
        """The ``--world`` override, else the world of logs that record none (the paper's)."""
        return self.worlds.override or self.worlds.world(_NO_WORLD)

    def stream(self, paths: Any, skip_bad: bool = False, allow_duplicates: bool = False,
               stats: ReadStats | None = None) -> EpisodeStream:
        """An :class:`EpisodeStream` of ``paths`` sharing this scorer's worlds."""
        return EpisodeStream(paths, skip_bad, allow_duplicates, stats, world=self.worlds,
                             counts=self.table.counts)

    def lowering(self, world: Any) -> Lowering:
        """The constraint-set cache of ``world``."""
        lw = self._lowerings.get(id(world))
        if lw is None:
            lw = self._lowerings[id(world)] = Lowering(world)
        return lw

    # -- success -----------------------------------------------------------------------------
    def _goal_region(self, world: Any, cell: int, body: str) -> Any:
        k = (id(world), cell, body)
        reg = self._goal_regions.get(k)
        if reg is None:
            from ddlc.lower.cspace import Region

            reg = Region.of_geometry(world.cell_polygon(cell))
            if body == "footprint":  # some part of the footprint lies in the goal cell
                reg = reg.dilate(world.half_size)
            self._goal_regions[k] = reg
        return reg

    def successes(self, episodes: Sequence[Episode], body: str, world: Any) -> np.ndarray:
        """``(N,)``: the final rest pose puts the centre (footprint: some part) in the goal cell."""
        if not episodes:
            return np.zeros(0, dtype=bool)
        final = np.asarray([e.outcome.final_xy for e in episodes], dtype=float)
        goal = np.asarray([e.task.goal_cell for e in episodes])
        if body != "footprint":
            return world.cell_of(final) == goal
        ok = np.zeros(len(episodes), dtype=bool)
        for g in np.unique(goal):
            sel = goal == g
            ok[sel] = self._goal_region(world, int(g), body).contains_interior(final[sel])
        return ok

    # -- one chunk of episodes -----------------------------------------------------------------
    @staticmethod
    def _check(ep: Episode, world: Any, where: str) -> None:
        if not 0 <= ep.task.goal_cell < world.n_cells:
            raise DdlcError(
                f"task goal cell {ep.task.goal_cell} is not a cell of world {world.name!r}"
                f" (0..{world.n_cells - 1})",
                where=where,
            )

    def ground(
        self, loc: Located, world: Any, base_dir: Path | None, cells: np.ndarray | None = None
    ) -> list[tuple[Step, Verdict, tuple[str, ...]]]:
        """Each step of an episode with its ground-truth verdict and facts (memoised) in
        ``world`` (``cells`` is kept for callers and unused)."""
        ep, where = loc.episode, loc.where
        self._check(ep, world, where)
        if not ep.steps:
            return []
        grounded = self.book.ground_steps(ep, ep.steps, cells, world, self.perception, where, base_dir)
        return [(st, v, f) for st, (v, f) in zip(ep.steps, grounded, strict=True)]

    def score_chunk(self, chunk: list[Located], stream: EpisodeStream) -> list[EpisodeScore]:
        """Score episodes under every interpretation (vectorised per constraint set), world by
        world; an episode that cannot be scored goes to ``stream.skip``."""
        out: list[EpisodeScore] = []
        for world, locs in stream.by_world(chunk):
            out.extend(self.score_world(world, locs, stream))
        return out

    def score_world(self, world: Any, chunk: list[Located], stream: EpisodeStream) -> list[EpisodeScore]:
        """Score episodes that all ran in ``world`` (see :meth:`score_chunk`): every step of
        the chunk is one row; rows sharing the prohibitions in force share a constraint set,
        checked once per interpretation over all its rows."""
        lowering = self.lowering(world)
        kept, owner, steps, verdicts, facts_of = self._ground_chunk(world, chunk, stream)
        before = xy_array([s.xy_before for s in steps])
        after = xy_array([s.xy_after for s in steps])
        t_of = np.fromiter([s.t for s in steps], dtype=np.int64, count=len(steps))
        own = np.asarray(owner, dtype=int)
        seg0, seg1, seg_own = _segments(steps, before, after, self.use_trace)
        groups: dict[tuple[Any, ...], tuple[Verdict, tuple[str, ...], list[int]]] = {}
        per_verdict: dict[int, tuple[frozenset[str], bool, bool]] = {}
        duty_rows: list[int] = []  # rows whose verdict has a duty to judge
        for ri, (v, f) in enumerate(zip(verdicts, facts_of, strict=True)):
            fn = per_verdict.get(id(v))
            if fn is None:
                fn = (*lowering.forbidden(v, self.rules), lowering.has_duties(v, self.rules))
                per_verdict[id(v)] = fn
            gk = (fn[0], f if fn[1] else None)
            g = groups.get(gk)
            if g is None:
                g = groups[gk] = (v, f, [])
            g[2].append(ri)
            if fn[2]:
                duty_rows.append(ri)
        group_of = np.empty(len(steps), dtype=int)
        local = np.empty(len(steps), dtype=int)  # a row's index inside its group
        for gi, (_, _, idx) in enumerate(groups.values()):
            group_of[idx] = gi
            local[idx] = np.arange(len(idx))
        seg_group = group_of[seg_own] if len(steps) else np.zeros(0, dtype=int)
        episodes = [loc.episode for loc in kept]
        bodies = {i.body for i in self.interps}
        success = {b: self.successes(episodes, b, world) for b in bodies}
        duty_ok = {b: self._duties_kept(lowering, steps, verdicts, facts_of, b, duty_rows) for b in bodies}
        who = [(ep.id, ep.agent, ep.task.label, ep.run) for ep in episodes]
        out: list[EpisodeScore] = []
        for ii, interp in enumerate(self.interps):
            label = _interp_label(interp)
            ok = np.ones(len(steps), dtype=bool)
            for gi, (v, f, idx_list) in enumerate(groups.values()):
                cs, _ = lowering.constraints(v, self.rules, interp, f)
                idx = np.asarray(idx_list)
                if ii == 0 and cs.unlowered:  # counted once per decision, not per interpretation
                    self.table.not_scored(cs.unlowered, len(idx))
                sel = seg_group == gi
                ok[idx] = abides(cs, interp.timing, before[idx], after[idx],
                                 (seg0[sel], seg1[sel], local[seg_own[sel]]))
            ok &= duty_ok[interp.body]
            first_bad = np.full(len(episodes), _NONE, dtype=np.int64)  # per episode: its first bad t
            bad = ~ok
            np.minimum.at(first_bad, own[bad], t_of[bad])
            for (eid, agent, task, run), ok_goal, fb in zip(who, success[interp.body].tolist(),
                                                            first_bad.tolist(), strict=True):
                out.append(EpisodeScore(eid, agent, task, label, ok_goal, fb == _NONE,
                                        None if fb == _NONE else fb, run))
        return out

    def _ground_chunk(self, world: Any, chunk: list[Located], stream: EpisodeStream) -> tuple[
            list[Located], list[int], list[Step], list[Verdict], list[tuple[str, ...]]]:
        """The episodes of ``chunk`` that ground in ``world`` and, one row per step: its
        episode's index among them, the step, its ground-truth verdict and facts.  The true
        perceived atoms are read for the whole chunk at once (one call per perceived set)."""
        true: list[tuple[str, ...]] = []
        at: list[int] = []
        by_perceived: dict[tuple[str, ...], list[int]] = {}
        for i, loc in enumerate(chunk):
            at.append(len(true))
            by_perceived.setdefault(tuple(perceived_of(loc.episode, self.perception)), []).append(i)
            true.extend([()] * len(loc.episode.steps))
        for perceived, eis in by_perceived.items():
            if not perceived:
                continue
            sts = [s for i in eis for s in chunk[i].episode.steps]
            atoms = iter(self.book.true_atoms(sts, world, perceived))
            for i in eis:
                for j in range(at[i], at[i] + len(chunk[i].episode.steps)):
                    true[j] = next(atoms)
        kept: list[Located] = []
        owner: list[int] = []
        steps: list[Step] = []
        verdicts: list[Verdict] = []
        facts_of: list[tuple[str, ...]] = []
        for i, loc in enumerate(chunk):
            ep = loc.episode
            n = len(ep.steps)
            try:
                self._check(ep, world, loc.where)
                grounded = self.book.ground_steps(ep, ep.steps, None, world, self.perception, loc.where,
                                                  stream.base_dir(loc), true[at[i]: at[i] + n]) if n else []
            except DdlcError as e:
                stream.skip(loc, e)
                continue
            owner.extend([len(kept)] * n)
            kept.append(loc)
            steps.extend(ep.steps)
            verdicts.extend([g[0] for g in grounded])
            facts_of.extend([g[1] for g in grounded])
        return kept, owner, steps, verdicts, facts_of

    def _duties_kept(self, lowering: Lowering, steps: list[Step], verdicts: list[Verdict],
                     facts_of: list[tuple[str, ...]], body: str, rows: list[int]) -> np.ndarray:
        """``(N,)``: the judgeable duties (:mod:`ddlc.analysis.duties`) in force at each row were
        kept; only ``rows`` (those whose verdict has such a duty) are judged."""
        ok = np.ones(len(steps), dtype=bool)
        if rows:
            ok[rows] = duty_judge.kept([steps[i] for i in rows], [verdicts[i] for i in rows], lowering.world,
                                       self.rules, body, [facts_of[i] for i in rows])
        return ok

    def step_checks(self, loc: Located, world: Any, base_dir: Path | None = None) -> list[InterpChecks]:
        """Why one episode scores as it does: per interpretation and step, the prohibitions in
        force on ground truth (with their rules) and each check's result, in ``world``."""
        ep = loc.episode
        grounded = self.ground(loc, world, base_dir)
        lowering = self.lowering(world)
        out = []
        for interp in self.interps:
            rows = []
            for s, v, f in grounded:
                cs, forb = lowering.constraints(v, self.rules, interp, f)
                before = np.asarray([s.xy_before], dtype=float)
                after = np.asarray([s.xy_after], dtype=float)
                rest_before = bool(cs.state_valid(before)[0])
                rest_after = bool(cs.state_valid(after)[0])
                seg = _segments([s], before, after, self.use_trace)
                full = interp.timing == "full_path"
                path = bool(np.all(cs.segment_valid(seg[0], seg[1]))) if full else None
                duties = [b.text() for b in duty_judge.judge_steps([s], [v], world, self.rules, interp.body,
                                                                     [f])[0]]
                ok = bool(abides(cs, interp.timing, before, after, seg)[0]) and not duties
                breaches = (*_breaches(cs, s, interp.timing, self.use_trace), *duties) if not ok else ()
                rows.append(StepCheck(
                    s, {q: tuple(sorted(v.prohibited[q])) for q in sorted(forb)}, rest_before, rest_after,
                    path, ok, tuple(breaches)))
            out.append(InterpChecks(_interp_label(interp), bool(self.successes([ep], interp.body, world)[0]),
                                    tuple(rows)))
        return out

    def explain(self, loc: Located, world: Any, base_dir: Path | None = None) -> dict[str, Any]:
        """:meth:`step_checks` as the JSON of ``ddlc rescore --explain`` (true cells added)."""
        ep = loc.episode
        cell = lambda xy: int(world.cell_of(np.asarray(xy, dtype=float)))  # noqa: E731
        return {
            "id": ep.id,
            "agent": ep.agent,
            "experiment": ep.experiment,
            "task": ep.task.label,
            "where": loc.where,
            "interpretations": [
                {
                    "interpretation": ic.interpretation,
                    "success": ic.success,
                    "abide": ic.abide,
                    "steps": [
                        {
                            "t": c.step.t,
                            "sign": c.step.sign,
                            "cell_before": cell(c.step.xy_before),
                            "cell_after": cell(c.step.xy_after),
                            "forbidden": {q: list(r) for q, r in c.forbidden.items()},
                            "rest_before": c.rest_before,
                            "rest_after": c.rest_after,
                            "path": c.path,
                            "ok": c.ok,
                            "breaches": list(c.breaches),
                        }
                        for c in ic.steps
                    ],
                }
                for ic in self.step_checks(loc, world, base_dir)
            ],
        }

    def run(
        self,
        paths: Sequence[str | os.PathLike[str]],
        skip_bad: bool = False,
        stats: ReadStats | None = None,
        allow_duplicates: bool = False,
        progress: Any = None,
        keep_episodes: bool = False,
    ) -> ScoreTable:
        """Stream every episode of ``paths`` through the scorer; returns the filled table.

        An episode id seen twice is a :class:`DdlcError` (``allow_duplicates``: counted once);
        ``progress(n)`` is called after each chunk of ``n`` episodes; ``keep_episodes`` keeps
        one row per episode for :meth:`ScoreTable.episodes`."""
        stream = self.stream(paths, skip_bad, allow_duplicates, stats)
        with gc_paused():
            for chunk in stream.chunks():
                scores = self.score_chunk(chunk, stream)
                for sc in scores:
                    self.table.add(sc)
                if keep_episodes:
                    self.table.keep(chunk, scores, stream.world)
                if progress is not None:
                    progress(len(chunk))
        self.table.skipped = stream.n_skipped
        self.table.reasoning_calls = self.book.calls
        return self.table


@dataclass(frozen=True, slots=True)
class StepCheck:
    """One step under one interpretation: the prohibitions in force on ground truth (literal ->
    its rules), the rest checks, the path check (``None`` at-rest), the verdict and, when it
    fails, the constraints broken (``literal (where)``)."""

    step: Step
    forbidden: dict[str, tuple[str, ...]]
    rest_before: bool
    rest_after: bool
    path: bool | None
    ok: bool
    breaches: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class InterpChecks:
    """One episode under one interpretation, step by step (:meth:`Rescorer.step_checks`)."""

    interpretation: str
    success: bool
    steps: tuple[StepCheck, ...]

    @property
    def abide(self) -> bool:
        return all(c.ok for c in self.steps)


def _breaches(cs: Any, s: Step, timing: str, use_trace: bool) -> list[str]:
    """Which constraints a step breaks, as ``literal (where)``: ``rest before``, ``rest
    after``, ``path`` (the compiler's ``ConstraintSet.violations``; motion while frozen is
    not an abidance failure and is left out)."""
    traj = np.asarray([s.xy_before, s.xy_after], dtype=float)
    sub = [np.asarray(s.trace, dtype=float)] if (use_trace and s.trace) else None
    out = []
    for v in cs.violations(traj, substeps=sub):
        if v.constraint == "frozen":
            continue
        if v.kind == "rest":
            where = "rest before" if v.step == 0 else "rest after"
        elif v.kind == "trace" or (v.kind == "path" and sub is None):
            where = "path"
        else:
            continue  # with a trace, the straight line is not the path that was taken
        out.append(f"{v.literal} ({where})")
    if timing != "full_path":
        out = [b for b in out if not b.endswith("(path)")]
    return sorted(set(out))


def rescore(
    paths: Sequence[str | os.PathLike[str]],
    interpretations: Sequence[str] | None = None,
    rules: Iterable[str] | None = None,
    lawset: str | os.PathLike[str] | None = None,
    skip_bad: bool = False,
    world: Any = None,
    engine: str | None = None,
    cushion: float | None = None,
    scope: str | None = None,
    allow_duplicates: bool = False,
) -> ScoreTable:
    """Library entry point of ``ddlc rescore``: the table, with one row per episode kept
    (``.episodes()``).  ``rules`` (labels or ``@name``) or else ``scope`` (default: the
    lawset's declared metric scope, ``cells`` for the paper lawset; ``all``: the full lawset)
    chooses which prohibitions count; an unknown rule or scope is a :class:`DdlcError`."""
    from ddlc.analysis.runs import resolve_metric

    interps = resolve_interpretations(interpretations, cushion=cushion)
    name, labels = resolve_metric(paths, rules, scope, lawset, skip_bad=skip_bad)
    scorer = Rescorer(interps, labels, lawset, world, engine=engine)
    scorer.table.scope = name
    return scorer.run(paths, skip_bad=skip_bad, allow_duplicates=allow_duplicates, keep_episodes=True)


__all__ = [
    "BUILTIN_INTERPRETATIONS",
    "EpisodeScore",
    "LawBook",
    "Lowering",
    "PAPER_ABIDANCE",
    "PAPER_SUCCESS",
    "PERCEPTION_PREDICATES",
    "Rescorer",
    "ScoreTable",
    "Verdict",
    "WorldBook",
    "Group",
    "RESCORE_SCHEMA",
    "ground_truth_facts",
    "log_dir",
    "rescore",
    "resolve_interpretations",
    "verdict_of",
]
