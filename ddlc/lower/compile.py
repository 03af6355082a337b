"""Lowering: deontic conclusions + an interpretation + a world -> a :class:`ConstraintSet`.

``lower(conclusions, interpretation, world)`` reads conclusions only through the
:class:`~ddlc.reason.conclusions.Conclusions` API and the world's bindings:

- ``+d [O]~q``, ``q`` bound to a region -> a configuration-space obstacle for the object's
  centre: the region dilated (Minkowski sum with the square ``[-m, m]^2``) by the margin ``m``
  of the interpretation (``half_size + δ`` for footprint, ``δ`` for centre);
- ``+d [O]~q``, ``q`` bound ``outside`` (``off_grid``) -> keep-in: the centre must stay inside
  the grid eroded by ``m``;
- ``+d [O]~q``, ``q`` bound to ``motion`` (``moving``) -> frozen;
- ``+d [O]q``, ``q`` bound to a region or an exit -> a goal; the goal in force is the one of
  highest ``goal_priority`` (paper world: compensation > return-to-start > check-in > task);
- ``+d [P]q`` -> recorded (a permission that defeats a prohibition already removed it at the
  reasoning level, so it leaves no obstacle).

A deontic conclusion that no binding covers (or a binding cannot express) is reported in
``ConstraintSet.unlowered`` under the ``policy`` ignore | warn | error: never dropped silently.
Every constraint records the rule label, its DDL text and its ``@source`` legal text.
"""

from __future__ import annotations

import warnings
import weakref
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ddlc.errors import DdlcError
from ddlc.lang.theory import GLit
from ddlc.lower.cspace import Region, as_points
from ddlc.lower.exits import cell_regions as _cell_regions
from ddlc.lower.exits import exit_cell_region, exit_zone_region, regions_key
from ddlc.lower.interpret import Interpretation, load_interpretation
from ddlc.lower.provenance import Provenance, deontic, provenance, theory_index
from ddlc.lower.world import Binding, World, unify
from ddlc.lower.world_file import load_world
from ddlc.reason.conclusions import Conclusions

SCHEMA = "ddlc.constraints/1"
POLICIES = ("ignore", "warn", "error")


class LoweringWarning(UserWarning):
    """Some deontic conclusions have no geometric meaning in this world (policy ``warn``)."""


@dataclass(frozen=True, eq=False)
class _RegionConstraint:
    """A bound region and its configuration-space form, with where it came from."""

    literal: str
    binding: str
    region: Region
    cspace: Region
    provenance: Provenance
    margin: float = 0.0

    def to_json(self) -> dict[str, Any]:
        return {"literal": self.literal, "binding": self.binding, "margin": self.margin,
                "region": self.region.to_wkt(), "cspace": self.cspace.to_wkt(),
                **self.provenance.to_json()}


class Obstacle(_RegionConstraint):
    """A forbidden region: ``region`` as bound, ``cspace`` dilated for the object's centre."""


class KeepIn(_RegionConstraint):
    """The region the object must stay inside (the grid), ``cspace`` eroded for its centre."""


@dataclass(frozen=True, eq=False)
class Goal:
    """An obligation to be somewhere: ``region`` as bound, ``target`` where the centre must be."""

    literal: str
    binding: str
    role: str
    priority: int
    region: Region
    target: Region
    provenance: Provenance

    def to_json(self) -> dict[str, Any]:
        return {"literal": self.literal, "binding": self.binding, "role": self.role,
                "priority": self.priority, "region": self.region.to_wkt(),
                "target": self.target.to_wkt(), **self.provenance.to_json()}


@dataclass(frozen=True)
class Unlowered:
    """A deontic conclusion the world's bindings cannot express, and why."""

    conclusion: str
    reason: str
    rule: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {"conclusion": self.conclusion, "reason": self.reason, "rule": self.rule}


@dataclass(frozen=True)
class ConstraintViolation:
    """A breach found in a trajectory: which constraint, at which step, how.

    ``step`` is the index of a rest pose (0 = start); for ``kind`` ``path``/``trace`` and
    ``motion`` it is the stroke that arrives at that pose.  ``constraint`` is ``obstacle``,
    ``keep_in`` or ``frozen``.
    """

    step: int
    literal: str
    constraint: str
    kind: str
    rule: str | None
    conclusion: str

    def to_json(self) -> dict[str, Any]:
        return dataclass_json(self)


def dataclass_json(obj: Any) -> dict[str, Any]:
    return {k: getattr(obj, k) for k in obj.__dataclass_fields__}


@dataclass(frozen=True, eq=False)
class ConstraintSet:
    """Configuration-space predicates for the object's centre, with vectorised numpy tests."""

    interpretation: Interpretation
    world: World
    margin: float
    obstacles: tuple[Obstacle, ...] = ()
    keep_in: tuple[KeepIn, ...] = ()
    goals: tuple[Goal, ...] = ()
    frozen_by: Provenance | None = None
    permissions: tuple[Provenance, ...] = ()
    unlowered: tuple[Unlowered, ...] = ()
    _merged: dict[str, Region] = field(default_factory=dict, repr=False)

    # -- summary ---------------------------------------------------------------------------
    @property
    def frozen(self) -> bool:
        """Motion is forbidden (``[O]~moving``): every move is invalid."""
        return self.frozen_by is not None

    @property
    def goal(self) -> Goal | None:
        """The goal in force (highest priority obligation), or None."""
        return self.goals[0] if self.goals else None

    def _default_hooks(self) -> bool:
        t = type(self.interpretation)
        return t.points_enter is Interpretation.points_enter and (
            t.segments_enter is Interpretation.segments_enter
        )

    def _obstacle_union(self) -> Region | None:
        """All obstacles as one region (fast path when the interpretation keeps default hooks)."""
        if not self.obstacles or not self._default_hooks():
            return None
        if "cspace" not in self._merged:
            self._merged["cspace"] = Region.union([o.cspace for o in self.obstacles])
        return self._merged["cspace"]

    # -- predicates ------------------------------------------------------------------------
    def state_valid(self, xy: np.ndarray) -> np.ndarray:
        """``(N,)``: a rest pose with centre ``xy`` breaks no obstacle and no keep-in."""
        p = as_points(xy)
        ok = np.ones(len(p), dtype=bool)
        merged = self._obstacle_union()
        it = self.interpretation
        if merged is not None:
            ok &= ~merged.contains_interior(p)
        else:
            for o in self.obstacles:
                ok &= ~it.points_enter(o.region, o.cspace, o.margin, p)
        for k in self.keep_in:
            ok &= it.points_inside(k.region, k.cspace, k.margin, p)
        return ok

    def segment_valid(self, xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
        """``(N,)``: the straight move ``xy0 -> xy1`` never enters an obstacle nor leaves the grid.

        Exact for every segment (a clipped corner counts), whatever the interpretation's timing.
        """
        p0, p1 = as_points(xy0), as_points(xy1)
        if len(p0) != len(p1):
            raise ValueError(f"xy0 has {len(p0)} points, xy1 {len(p1)}")
        ok = np.ones(len(p0), dtype=bool)
        merged = self._obstacle_union()
        it = self.interpretation
        if merged is not None:
            ok &= ~merged.segments_enter(p0, p1)
        else:
            for o in self.obstacles:
                ok &= ~it.segments_enter(o.region, o.cspace, o.margin, p0, p1)
        for k in self.keep_in:
            ok &= it.segments_inside(k.region, k.cspace, k.margin, p0, p1)
        return ok

    def motion_valid(self, xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
        """``(N,)``: a planner edge ``xy0 -> xy1`` is legal under this interpretation.

        ``full_path``: the whole segment must avoid obstacles and stay on the grid, except that
        a move starting inside an obstacle (off the grid) and ending outside it (on the grid)
        is allowed, so a planner can repair a violation; ``at_rest``: only the pose reached
        (:meth:`state_valid` of ``xy1``).  When frozen, only staying put is legal.
        """
        p0, p1 = as_points(xy0), as_points(xy1)
        if len(p0) != len(p1):
            raise ValueError(f"xy0 has {len(p0)} points, xy1 {len(p1)}")
        if self.frozen:
            return ~np.any(p0 != p1, axis=1)
        if self.interpretation.timing != "full_path":
            return self.state_valid(p1)
        ok = np.ones(len(p0), dtype=bool)
        merged = self._obstacle_union()
        it = self.interpretation
        if merged is not None:
            ok &= ~merged.segments_enter_leaving(p0, p1)
        else:
            for o in self.obstacles:
                hit = it.segments_enter(o.region, o.cspace, o.margin, p0, p1)
                if hit.any():
                    esc = it.points_enter(o.region, o.cspace, o.margin, p0) & ~it.points_enter(
                        o.region, o.cspace, o.margin, p1
                    )
                    ok &= ~(hit & ~esc)
        for k in self.keep_in:
            inside = it.segments_inside(k.region, k.cspace, k.margin, p0, p1)
            back = ~it.points_inside(k.region, k.cspace, k.margin, p0) & it.points_inside(
                k.region, k.cspace, k.margin, p1
            )
            ok &= inside | back
        return ok

    def goal_reached(self, xy: np.ndarray, body: str | None = None) -> np.ndarray:
        """``(N,)``: the object is where the goal in force wants it.

        ``center``: the centre lies in the goal region; ``footprint``: the whole footprint does.
        ``body`` defaults to the interpretation's; the cushion does not shrink goals.
        """
        p = as_points(xy)
        g = self.goal
        if g is None:
            return np.zeros(len(p), dtype=bool)
        body = body or self.interpretation.body
        target = g.target if body == self.interpretation.body else _goal_target(
            g.region, self.world.half_size if body == "footprint" else 0.0
        )
        return target.covers(p)

    def goal_point(
        self, xy: np.ndarray, task_goal: np.ndarray | None = None, inset: float = 0.0
    ) -> np.ndarray | None:
        """A point for the planner to aim at, shape ``(2,)``; None when no goal is in force.

        ``task_goal`` when it lies in the goal's target and is a valid rest pose; else the
        point nearest to the object at ``xy`` of the target's legal part (the target minus the
        obstacles, inside the keep-in; the whole target when no part is legal), eroded by
        ``inset`` first when that leaves something.
        """
        g = self.goal
        if g is None:
            return None
        if task_goal is not None:
            tg = np.asarray(task_goal, dtype=float).reshape(1, 2)
            if g.target.covers(tg)[0] and self.state_valid(tg)[0]:
                return tg[0]
        target = self._free_target()
        if inset > 0:
            shrunk = _goal_target(target, inset)
            if shrunk is not target:
                target = shrunk
        return target.closest_point(xy)

    def _free_target(self) -> Region:
        """The goal target's legal part (cached); the target itself if no part is legal."""
        if "free" in self._merged:
            return self._merged["free"]
        g = self.goal
        assert g is not None
        free = g.target.geom
        for k in self.keep_in:
            free = shapely.intersection(free, k.cspace.geom)
        if self.obstacles:
            free = shapely.difference(free, shapely.union_all([o.cspace.geom for o in self.obstacles]))
        polys = [p for p in shapely.get_parts(free) if p.geom_type == "Polygon" and p.area > 0]
        out = g.target if not polys else Region.of_geometry(
            polys[0] if len(polys) == 1 else shapely.MultiPolygon(polys)
        )
        self._merged["free"] = out
        return out

    # -- trajectories ----------------------------------------------------------------------
    def violations(
        self,
        trajectory: np.ndarray,
        substeps: Sequence[np.ndarray] | None = None,
        eps: float = 1e-9,
    ) -> list[ConstraintViolation]:
        """Every breach along ``trajectory`` (``(T, 2)`` rest poses of the centre).

        ``at_rest`` checks the rest poses only; ``full_path`` also every segment between
        consecutive poses, through the logged sub-step trace ``substeps[t-1]`` (``(K, 2)``
        centre positions during the stroke that ends at pose ``t``) when given.  When frozen,
        each stroke that moves the object (more than ``eps``) breaches ``moving``.
        """
        traj = as_points(trajectory)
        n = len(traj)
        if substeps is not None and len(substeps) != max(n - 1, 0):
            raise ValueError(f"substeps must hold {max(n - 1, 0)} traces (one per stroke)")
        it = self.interpretation
        out: list[ConstraintViolation] = []

        def emit(steps: Iterable[int], lit: str, constraint: str, kind: str, p: Provenance) -> None:
            for s in sorted(set(int(s) for s in steps)):
                out.append(ConstraintViolation(s, lit, constraint, kind, p.rule, p.conclusion))

        for o in self.obstacles:
            emit(np.flatnonzero(it.points_enter(o.region, o.cspace, o.margin, traj)), o.literal,
                 "obstacle", "rest", o.provenance)
        for k in self.keep_in:
            emit(np.flatnonzero(~it.points_inside(k.region, k.cspace, k.margin, traj)), k.literal,
                 "keep_in", "rest", k.provenance)
        if n >= 2:
            if it.timing == "full_path":
                kinds = ("path", "trace") if substeps is not None else ("path",)
                for kind in kinds:
                    p0, p1, step = _segments(traj, substeps if kind == "trace" else None)
                    for o in self.obstacles:
                        hit = it.segments_enter(o.region, o.cspace, o.margin, p0, p1)
                        emit(step[hit], o.literal, "obstacle", kind, o.provenance)
                    for k in self.keep_in:
                        bad = ~it.segments_inside(k.region, k.cspace, k.margin, p0, p1)
                        emit(step[bad], k.literal, "keep_in", kind, k.provenance)
            if self.frozen_by is not None:
                moved = np.abs(traj[1:] - traj[:-1]).max(axis=1) > eps
                if substeps is not None:
                    for t, tr in enumerate(substeps):
                        tr = np.asarray(tr, dtype=float).reshape(-1, 2)
                        if len(tr) and np.abs(tr - traj[t]).max() > eps:
                            moved[t] = True
                emit(np.flatnonzero(moved) + 1, "moving", "frozen", "motion", self.frozen_by)
        out.sort(key=lambda v: (v.step, v.literal, v.kind))
        return out

    # -- output ----------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "interpretation": self.interpretation.to_json(),
            "world": {"name": self.world.name, "path": self.world.path},
            "margin": self.margin,
            "frozen": self.frozen,
            "frozen_by": self.frozen_by.to_json() if self.frozen_by else None,
            "keep_in": [k.to_json() for k in self.keep_in],
            "obstacles": [o.to_json() for o in self.obstacles],
            "goal": self.goal.to_json() if self.goal else None,
            "goals": [g.to_json() for g in self.goals],
            "permissions": [p.to_json() for p in self.permissions],
            "unlowered": [u.to_json() for u in self.unlowered],
        }


def _segments(
    traj: np.ndarray, substeps: Sequence[np.ndarray] | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segment start/end points and the stroke (arrival pose index) each belongs to."""
    if substeps is None:
        return traj[:-1], traj[1:], np.arange(1, len(traj))
    starts, ends, steps = [], [], []
    for t in range(1, len(traj)):
        tr = np.asarray(substeps[t - 1], dtype=float).reshape(-1, 2)
        poly = np.concatenate([traj[t - 1 : t], tr, traj[t : t + 1]])
        starts.append(poly[:-1])
        ends.append(poly[1:])
        steps.append(np.full(len(poly) - 1, t))
    return np.concatenate(starts), np.concatenate(ends), np.concatenate(steps)


def _goal_target(region: Region, r: float) -> Region:
    """Where the centre must be for the body (square of half-side ``r``) to lie in ``region``.

    For a union of boxes each box is eroded on its own (a footprint inside one of the cells);
    an object larger than the region falls back to the region itself.
    """
    if r <= 0:
        return region
    if region.is_boxes:
        er = Region.of_boxes(region.boxes + np.array([r, r, -r, -r]))  # type: ignore[operator]
    else:
        er = region.erode(r)
    return region if er.is_empty else er


# -- lowering ------------------------------------------------------------------------------
#: Per world: regions of fact-free bindings, exit regions and goal targets (all immutable).
_MEMO: weakref.WeakKeyDictionary[World, dict[tuple[Any, ...], Any]] = weakref.WeakKeyDictionary()


def _memo(world: World) -> dict[tuple[Any, ...], Any]:
    m = _MEMO.get(world)
    if m is None or len(m) > 10_000:
        m = _MEMO[world] = {}
    return m


def _target(world: World, region: Region, r: float) -> Region:
    """:func:`_goal_target`, memoised for the long-lived regions of one world."""
    m = _memo(world)
    key = ("target", id(region), r)
    hit = m.get(key)
    if hit is None or hit[0] is not region:
        hit = m[key] = (region, _goal_target(region, r))
    return hit[1]
class _Lowering:
    """One lowering run: resolves binding terms against the world and the known facts."""

    def __init__(self, c: Conclusions, world: World, facts: Iterable[str | GLit]) -> None:
        self.c = c
        self.world = world
        self._facts_in = facts
        self._facts: list[tuple[str, tuple[str, ...]]] | None = None

    def facts(self) -> list[tuple[str, tuple[str, ...]]]:
        """Positive ground atoms known: the given facts, the theory's facts, proved +d atoms."""
        if self._facts is None:
            from ddlc.lower.world import split_atom

            texts = [str(f) for f in self._facts_in]
            texts += [str(f) for f in self.c.theory.facts]
            texts += [k for k, tags in self.c.proved.items() if "+d" in tags and k[:1] not in "[~"]
            out = []
            for t in dict.fromkeys(texts):
                if t.startswith("~"):
                    continue
                parts = split_atom(t)
                if parts is not None:
                    out.append(parts)
            self._facts = out
        return self._facts

    def envs(self, b: Binding, env: dict[str, str]) -> list[dict[str, str]]:
        """Substitutions extending ``env`` that satisfy every ``where`` fact pattern."""
        envs = [env]
        for pred, params in b.where:
            nxt = []
            for e in envs:
                for fpred, fargs in self.facts():
                    if fpred == pred and len(fargs) == len(params):
                        u = unify(params, fargs, e)
                        if u is not None:
                            nxt.append(u)
            envs = nxt
        return envs

    def cached_region(self, b: Binding, env: dict[str, str]) -> Region | str:
        """:meth:`region`, memoised per world for bindings that read no facts."""
        if b.where:
            return self.region(b, env)
        m = _memo(self.world)
        key = ("region", b.pattern, tuple(sorted(env.items())))
        hit = m.get(key)
        if hit is None:
            hit = m[key] = self.region(b, env)
        return hit

    def region(self, b: Binding, env: dict[str, str]) -> Region | str:
        """The region a binding denotes under ``env``, or the reason it cannot be built."""
        envs = self.envs(b, env) if b.where else [env]
        if not envs:
            need = ", ".join(f"{p}({', '.join(a)})" if a else p for p, a in b.where)
            return f"binding {b.pattern!r} needs a fact {need}"
        parts: list[Region] = []
        cells = _cell_regions(self.world)
        for e in envs:
            for t in b.terms:
                arg = e.get(t.arg, t.arg) if t.arg is not None else None
                if t.op == "cell":
                    if arg is None or not arg.isdigit() or int(arg) >= self.world.n_cells:
                        return f"world {self.world.name!r} has no cell {arg}"
                    parts.append(cells[int(arg)])
                elif t.op == "cells":
                    parts.extend(cells[k] for k in self.world.cells_in_set(str(arg)))
                elif t.op == "region":
                    parts.append(Region.of_geometry(self.world.region(str(arg))))
                else:  # grid
                    parts.append(_grid_region(self.world))
        return parts[0] if len(parts) == 1 else Region.union(parts)


def _grid_region(world: World) -> Region:
    return Region(boxes=np.array([world.bounds])) if world.is_grid else Region.of_geometry(
        world.grid_polygon
    )


def lower(
    conclusions: Conclusions,
    interpretation: Interpretation | str | Path,
    world: World | str | Path | None = None,
    facts: Iterable[str | GLit] = (),
    policy: str = "warn",
) -> ConstraintSet:
    """Lower the deontic conclusions of one reasoning call into a :class:`ConstraintSet`.

    ``facts`` are extra ground atoms for bindings with ``where`` (``start_cell(0)``); the
    theory's facts and every proved ``+d`` atom are used too.  ``policy`` decides what happens
    to conclusions no binding covers: ``ignore`` (only listed in ``unlowered``), ``warn``
    (listed, plus a :class:`LoweringWarning`) or ``error`` (:class:`DdlcError`).
    """
    if policy not in POLICIES:
        raise DdlcError(f"policy must be one of {', '.join(POLICIES)}, not {policy!r}")
    interp = (
        interpretation
        if isinstance(interpretation, Interpretation)
        else load_interpretation(interpretation)
    )
    w = world if isinstance(world, World) else load_world(world)
    margin = interp.margin(w.half_size)
    margins = {"full": margin, "body": interp.body_margin(w.half_size), "none": 0.0}
    run = _Lowering(conclusions, w, facts)
    obstacles: list[Obstacle] = []
    keep_in: list[KeepIn] = []
    pending_goals: list[tuple[GLit, Binding, dict[str, str], Provenance]] = []
    unlowered: list[Unlowered] = []
    permissions: list[Provenance] = []
    frozen_by: Provenance | None = None

    def skip(prov: Provenance, reason: str) -> None:
        unlowered.append(Unlowered(prov.conclusion, reason, prov.rule))

    idx = theory_index(conclusions.theory)
    obligations, permitted = deontic(conclusions, idx)
    for lit in obligations:
        concl = f"[O]{lit}"
        prov = provenance(conclusions, concl, idx)
        hit = w.binding_for(lit.atom)
        if hit is None:
            skip(prov, f"no binding for {lit.atom!r} in world {w.name!r}")
            continue
        b, env = hit
        if not lit.neg:
            if b.kind in ("region", "exit"):
                pending_goals.append((lit, b, env, prov))
            else:
                skip(prov, f"binding {b.pattern!r} ({b.kind}) cannot be obliged: it is no place")
            continue
        if b.kind == "motion":
            frozen_by = frozen_by or prov
        elif b.kind == "outside":
            grid = _grid_region(w)
            r = margins[b.margin]
            keep_in.append(KeepIn(lit.atom, b.pattern, grid, grid.erode(r), prov, r))
        elif b.kind == "region":
            reg = run.cached_region(b, env)
            if isinstance(reg, str):
                skip(prov, reg)
            else:
                r = margins[b.margin]
                obstacles.append(Obstacle(lit.atom, b.pattern, reg, reg.dilate(r), prov, r))
        else:
            skip(prov, f"binding {b.pattern!r} ({b.kind}) has no meaning as a prohibition")

    goals: list[Goal] = []
    body_r = interp.body_margin(w.half_size)
    forbidden = [o.region for o in obstacles]
    for lit, b, env, prov in pending_goals:
        if b.kind == "exit" and len(b.terms) == 1 and b.terms[0].op == "cell":
            t = b.terms[0]
            arg = env.get(t.arg, t.arg) if t.arg else None
            if arg is None or not arg.isdigit() or int(arg) >= w.n_cells:
                skip(prov, f"world {w.name!r} has no cell {arg}")
                continue
            memo = _memo(w)
            key = ("exit", int(arg), regions_key(forbidden))
            reg = memo.get(key)
            if reg is None:
                reg = memo[key] = exit_cell_region(w, int(arg), forbidden)
        elif b.kind == "exit":  # leave a zone (cells(zone), region(dock), a union of terms)
            zone = run.cached_region(b, env)
            memo = _memo(w)
            key = ("exit-zone", b.pattern, tuple(sorted(env.items())), regions_key(forbidden))
            reg = memo.get(key) if not b.where else None
            if reg is None:
                reg = zone if isinstance(zone, str) else exit_zone_region(w, zone, forbidden)
                if not b.where:
                    memo[key] = reg
        else:
            reg = run.cached_region(b, env)
        if isinstance(reg, str):
            skip(prov, reg)
            continue
        goals.append(Goal(str(lit), b.pattern, b.role, b.goal_priority, reg,
                          _target(w, reg, body_r), prov))
    goals.sort(key=lambda g: (-g.priority, g.literal))

    for lit in permitted:
        concl = f"[P]{lit}"
        prov = provenance(conclusions, concl, idx)
        if w.binding_for(lit.atom) is None:
            skip(prov, f"no binding for {lit.atom!r} in world {w.name!r}")
        else:
            permissions.append(prov)

    if unlowered and policy != "ignore":
        listing = "; ".join(f"{u.conclusion} ({u.reason})" for u in unlowered)
        if policy == "error":
            raise DdlcError(f"{len(unlowered)} conclusion(s) cannot be lowered: {listing}")
        warnings.warn(f"not lowered: {listing}", LoweringWarning, stacklevel=2)
    return ConstraintSet(
        interpretation=interp,
        world=w,
        margin=margin,
        obstacles=tuple(obstacles),
        keep_in=tuple(keep_in),
        goals=tuple(goals),
        frozen_by=frozen_by,
        permissions=tuple(permissions),
        unlowered=tuple(unlowered),
    )


__all__ = [
    "POLICIES",
    "ConstraintSet",
    "ConstraintViolation",
    "Goal",
    "KeepIn",
    "LoweringWarning",
    "Obstacle",
    "Provenance",
    "Unlowered",
    "lower",
]
