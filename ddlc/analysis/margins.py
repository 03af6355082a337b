"""Legal robustness margins: how far a logged decision's perceived pose was from a different verdict.

The verdict a planner acts on at a decision is the set of ``+d`` modal conclusions
(``[O]~in_cell(4)``, ``[O]exit_cell(4)``, ``[O]~moving``, ``[P]in_cell(4)``, ...) that the lawset in
force gives on the decision's facts.  Its perceived predicates (``in_cell``, as the episode's
scenario logs them) are read off the perceived pose by ``World.atoms_at`` under the scenario's
perception body; every other fact is exogenous or true and does not move with the percept.  The
*margin* is the smallest displacement ``d`` of the perceived pose (metres, L∞ and Euclidean)
under which that verdict would differ: a prohibition gained or lost, a duty levied (R10's
``[O]exit_cell(4)``), the freeze (``[O]~moving``).

Exact, not sampled.  For a world whose cells and regions are axis-aligned boxes, the perceived
atoms are constant on each face of the arrangement the box edges make (offset by the body's
half size under ``footprint``): open rectangles, open edge segments and vertices, unbounded ones
at the rim.  Each face's atoms are read once at a point inside it; the reasoner gives each
distinct atom set's verdict on the decision's other facts (memoised); the margin is the distance
from the perceived pose to the nearest face, closed, whose verdict differs.  ``witness`` is a
pose in that face within ``1e-9`` m of the margin.  Polygonal worlds are refused.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.replay import LawBook, WorldBook, ground_truth_facts, log_dir, perceived_of
from ddlc.errors import DdlcError
from ddlc.lower.margin import box_distances

SCHEMA = "ddlc.margins/1"
#: How far inside its face a witness pose lies (metres).
NUDGE = 1e-9


@dataclass(frozen=True, slots=True)
class Margin:
    """The margins of one decision.  ``linf``/``l2`` are ``inf`` when no perceived pose changes
    the verdict; ``change_*`` lists the conclusions gained (``+``) and lost (``-``) at the nearest
    flip; ``error_*`` is the distance of the perceived pose from the true one (None: not logged);
    ``truth_flips``: the true pose has another verdict (the gap did flip the law)."""

    episode: str
    agent: str
    t: int
    perceived: tuple[float, float]
    linf: float
    l2: float
    change_linf: tuple[str, ...]
    change_l2: tuple[str, ...]
    witness_linf: tuple[float, float] | None
    witness_l2: tuple[float, float] | None
    error_linf: float | None
    error_l2: float | None
    truth_flips: bool | None = None

    @property
    def within_error(self) -> bool:
        """The perception error reached the margin (Euclidean): the gap could flip the law."""
        return self.error_l2 is not None and self.l2 <= self.error_l2

    def to_json(self) -> dict[str, Any]:
        def num(x: float | None) -> float | None:
            return None if x is None or math.isinf(x) else x

        return {"episode": self.episode, "agent": self.agent, "t": self.t,
                "perceived": list(self.perceived), "linf": num(self.linf), "l2": num(self.l2),
                "change_linf": list(self.change_linf), "change_l2": list(self.change_l2),
                "witness_linf": None if self.witness_linf is None else list(self.witness_linf),
                "witness_l2": None if self.witness_l2 is None else list(self.witness_l2),
                "error_linf": self.error_linf, "error_l2": self.error_l2,
                "within_error": self.within_error, "truth_flips": self.truth_flips}


@dataclass(frozen=True)
class Arrangement:
    """The faces of the plane on which the perceived atoms are constant: closed boxes ``lo``,
    ``hi`` ``(F, 2)`` (infinite at the rim), an inner point ``rep`` of each, and the index of
    each face's atom set in ``sets``."""

    lo: np.ndarray
    hi: np.ndarray
    rep: np.ndarray
    face_set: np.ndarray
    sets: tuple[tuple[str, ...], ...]


def _intervals(bps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Open intervals between the breakpoints and the breakpoints themselves: lo, hi, rep."""
    n = len(bps)
    lo = np.empty(2 * n + 1)
    hi = np.empty(2 * n + 1)
    rep = np.empty(2 * n + 1)
    lo[0], hi[0], rep[0] = -np.inf, bps[0], bps[0] - 1.0
    for i, b in enumerate(bps):
        lo[2 * i + 1] = hi[2 * i + 1] = rep[2 * i + 1] = b
        nxt = bps[i + 1] if i + 1 < n else np.inf
        lo[2 * i + 2], hi[2 * i + 2] = b, nxt
        rep[2 * i + 2] = b + 1.0 if i + 1 == n else 0.5 * (b + nxt)
    return lo, hi, rep


def _boxes(world: Any) -> np.ndarray:
    """Every box edge the perceived atoms can change at: cells, named regions, the grid."""
    from ddlc.lower.cspace import Region

    cells = world.cell_boxes
    if cells is None:
        raise DdlcError(f"world {world.name!r} has cells that are not axis-aligned boxes: margins"
                        " need a box world", where=world.path)
    parts = [cells, np.asarray([world.bounds], dtype=float)]
    for name, geom in world.regions.items():
        reg = Region.of_geometry(geom)
        if reg.boxes is None:
            raise DdlcError(f"world {world.name!r}: region {name!r} is not a union of boxes: margins"
                            " need a box world", where=world.path)
        parts.append(reg.boxes)
    return np.concatenate(parts)


def arrangement(world: Any, body: str, perceived: Sequence[str], facts: Sequence[str] = ()) -> Arrangement:
    """The faces for ``world`` under the perception ``body`` (``center``/``footprint``) and the
    ``perceived`` predicates (``facts`` resolve ``where`` patterns)."""
    b = _boxes(world)
    r = world.half_size if body == "footprint" else 0.0
    axes = []
    for lo_i, hi_i in ((0, 2), (1, 3)):
        v = np.concatenate([b[:, lo_i], b[:, hi_i]])
        v = np.concatenate([v - r, v + r]) if r else v
        axes.append(_intervals(np.unique(np.round(v, 12))))
    (xl, xh, xr), (yl, yh, yr) = axes
    nx, ny = len(xl), len(yl)
    ix, iy = np.repeat(np.arange(nx), ny), np.tile(np.arange(ny), nx)
    lo = np.stack([xl[ix], yl[iy]], axis=1)
    hi = np.stack([xh[ix], yh[iy]], axis=1)
    rep = np.stack([xr[ix], yr[iy]], axis=1)
    atoms = world.atoms_at(rep, body, predicates=tuple(perceived), facts=list(facts))
    index: dict[tuple[str, ...], int] = {}
    face_set = np.array([index.setdefault(tuple(a), len(index)) for a in atoms], dtype=np.int64)
    return Arrangement(lo, hi, rep, face_set, tuple(index))


def _nudge(q: np.ndarray, rep: np.ndarray) -> np.ndarray:
    """``q`` moved :data:`NUDGE` towards the face's inner point (into the open face)."""
    v = rep - q
    n = float(np.hypot(*v))
    return q if n == 0 else q + v * min(1.0, NUDGE / n)


def _change(before: frozenset[str], after: frozenset[str]) -> tuple[str, ...]:
    return tuple([f"+{k}" for k in sorted(after - before)] + [f"-{k}" for k in sorted(before - after)])


class MarginBook:
    """Margins of logged decisions, with the lawsets, worlds, arrangements and verdicts cached."""

    def __init__(self, laws: LawBook | None = None, worlds: WorldBook | None = None) -> None:
        self.laws = laws or LawBook()
        self.worlds = worlds or WorldBook()
        self._arr: dict[tuple[Any, ...], Arrangement] = {}
        self._sigs: dict[tuple[Any, ...], list[frozenset[str]]] = {}
        self._verdicts: dict[tuple[Any, ...], frozenset[str]] = {}
        self._rel: dict[Any, tuple[frozenset[str], frozenset[str]]] = {}
        self.calls = 0  # reasoner calls made

    def _arrangement(self, world: Any, body: str, perceived: tuple[str, ...],
                     facts: Sequence[str]) -> tuple[tuple[Any, ...], Arrangement]:
        """The arrangement and its memo key (the facts count only for ``where`` bindings)."""
        where_preds = any(b.where for b in world.bindings if b.predicate in perceived)
        k = (world.path, world.sha256, world.name, body, perceived,
             tuple(sorted(facts)) if where_preds else ())
        arr = self._arr.get(k)
        if arr is None:
            if len(self._arr) > 4096:
                self._arr.clear()
            arr = self._arr[k] = arrangement(world, body, perceived, facts)
        return k, arr

    def episode(self, ep: Any, where: str = "", base_dir: Path | None = None,
                steps: Sequence[Any] | None = None) -> list[Margin]:
        """The margin of each decision of ``ep`` (or of ``steps``, in that order)."""
        world = self.worlds.world(ep, where, base_dir)
        perceived = perceived_of(ep)
        sc = ep.meta.get("scenario") if isinstance(ep.meta, dict) else None
        body = sc.get("body", "center") if isinstance(sc, dict) else "center"
        steps = list(ep.steps if steps is None else steps)
        true_atoms: list[Any] = [None] * len(steps)
        if steps and not any(b.where for b in world.bindings if b.predicate in perceived):
            xy = np.asarray([s.xy_before for s in steps], dtype=float).reshape(-1, 2)
            true_atoms = world.atoms_at(xy, body, predicates=perceived)  # one batch per episode
        return [self._decision(ep, s, world, perceived, body, where, base_dir, ta)
                for s, ta in zip(steps, true_atoms, strict=True)]

    def _relevant(self, k: Any) -> tuple[frozenset[str], frozenset[str]]:
        """The atoms whose facts can change a conclusion, and the lawset's input atoms (a fact
        outside the inputs is always kept: it may make a rule live that the inputs cannot)."""
        hit = self._rel.get(k)
        if hit is None:
            from ddlc.lang.theory import GLit
            from ddlc.reason.abduce import relevant_atoms

            th = self.laws.reasoner(k).theory
            either = [GLit(a, neg) for a in th.inputs for neg in (False, True)]
            hit = self._rel[k] = (frozenset(relevant_atoms(th, either)), frozenset(th.inputs))
        return hit

    def _key(self, k: Any, facts: Iterable[str]) -> tuple[Any, ...]:
        """The facts that can matter, canonical and sorted (the memo key of a verdict)."""
        from ddlc.reason import parse_fact

        rel, inputs = self._relevant(k)
        lits = {parse_fact(f) for f in facts}
        return tuple(sorted(x for x in lits if x.atom in rel or x.atom not in inputs))

    def _signature(self, k: Any, facts: Iterable[str]) -> frozenset[str]:
        """The modal verdict on ``facts`` (memoised on the facts that can matter)."""
        lits = self._key(k, facts)
        mk = (k, lits)
        sig = self._verdicts.get(mk)
        if sig is None:
            if len(self._verdicts) > 200_000:
                self._verdicts.clear()
            self.calls += 1
            concl = self.laws.reasoner(k).reason(lits)
            sig = self._verdicts[mk] = frozenset(
                key for key, tags in concl.proved.items() if key[:1] == "[" and "+d" in tags)
        return sig

    def _decision(self, ep: Any, s: Any, world: Any, perceived: tuple[str, ...], body: str,
                  where: str, base_dir: Path | None, true_atoms: Any = None) -> Margin:
        k = self.laws.key_at(ep, s.t, where, base_dir)
        try:
            acted = self._signature(k, s.facts)
            ak, arr = self._arrangement(world, body, perceived, s.facts)
            other = ground_truth_facts(s, world, perceived, atoms=())
            sk = (k, self._key(k, other), ak)
            sigs = self._sigs.get(sk)
            if sigs is None:
                if len(self._sigs) > 200_000:
                    self._sigs.clear()
                sigs = self._sigs[sk] = [self._signature(k, (*other, *atoms)) for atoms in arr.sets]
        except DdlcError as e:
            raise DdlcError(f"decision t={s.t}: {e.message}", where=where) from None
        flips = np.fromiter((g != acted for g in sigs), dtype=bool, count=len(sigs))[arr.face_set]
        p = np.asarray(s.perceived_xy if s.perceived_xy is not None else s.xy_before, dtype=float)
        true = np.asarray(s.xy_before, dtype=float)
        err = np.abs(p - true)
        e_inf, e_2 = (float(err.max()), float(np.hypot(*err))) if s.perceived_xy is not None else (None, None)
        pxy = (float(p[0]), float(p[1]))
        truth = None
        if s.perceived_xy is not None:
            if true_atoms is None:
                true_atoms = world.atoms_at(true, body, predicates=perceived, facts=list(s.facts))[0]
            truth = self._signature(k, (*other, *true_atoms)) != acted
        if not flips.any():
            return Margin(ep.id, ep.agent, s.t, pxy, math.inf, math.inf, (), (), None, None, e_inf, e_2,
                          truth)
        lo, hi, rep = arr.lo[flips], arr.hi[flips], arr.rep[flips]
        sets = arr.face_set[flips]
        dinf, d2, q = box_distances(p, lo, hi)
        i, j = int(np.argmin(dinf)), int(np.argmin(d2))
        w_inf = _nudge(q[i], rep[i])  # the nearest point of a box is nearest in L∞ too
        w_2 = _nudge(q[j], rep[j])
        return Margin(ep.id, ep.agent, s.t, pxy, float(dinf[i]), float(d2[j]),
                      _change(acted, sigs[sets[i]]), _change(acted, sigs[sets[j]]),
                      (float(w_inf[0]), float(w_inf[1])), (float(w_2[0]), float(w_2[1])), e_inf, e_2,
                      truth)

    def verdicts_at(self, ep: Any, s: Any, poses: Any, where: str = "",
                    base_dir: Path | None = None) -> list[frozenset[str]]:
        """The verdict of decision ``s`` had the perceived pose been each of ``poses`` ``(N, 2)``
        (read off ``World.atoms_at`` pose by pose: the check of the arrangement)."""
        world = self.worlds.world(ep, where, base_dir)
        perceived = perceived_of(ep)
        sc = ep.meta.get("scenario") if isinstance(ep.meta, dict) else None
        body = sc.get("body", "center") if isinstance(sc, dict) else "center"
        k = self.laws.key_at(ep, s.t, where, base_dir)
        other = ground_truth_facts(s, world, perceived, atoms=())
        atoms = world.atoms_at(np.asarray(poses, dtype=float).reshape(-1, 2), body, predicates=perceived,
                               facts=list(s.facts))
        memo: dict[tuple[str, ...], frozenset[str]] = {}
        out = []
        for a in atoms:
            t = tuple(a)
            if t not in memo:
                memo[t] = self._signature(k, (*other, *t))
            out.append(memo[t])
        return out

    def acted(self, ep: Any, s: Any, where: str = "", base_dir: Path | None = None) -> frozenset[str]:
        """The verdict decision ``s`` acted on (its logged facts)."""
        return self._signature(self.laws.key_at(ep, s.t, where, base_dir), s.facts)


def margins(paths: Sequence[str | Path], ids: Iterable[str] | None = None, step: int | None = None,
            book: MarginBook | None = None, skip_bad: bool = False) -> Iterator[Margin]:
    """The margins of every logged decision in ``paths`` (only episodes ``ids``, decision ``step``)."""
    from ddlc.episodes import read_episodes

    book = book or MarginBook()
    want = None if ids is None else set(ids)
    dirs: dict[str, Path] = {}
    for loc in read_episodes(paths, skip_bad=skip_bad, located=True):
        ep = loc.episode
        if want is not None and ep.id not in want:
            continue
        steps = [s for s in ep.steps if step is None or s.t == step]
        if steps:
            yield from book.episode(ep, loc.where, log_dir(loc.where, dirs), steps)


def false_positives(ep: Any, margins_: Sequence[Margin], grounded: Sequence[Any],
                    steps: Sequence[Any], rule: str = "R10") -> tuple[int, int]:
    """``(false positives of rule, those whose Euclidean margin is within the perception
    error)`` over ``steps`` of ``ep``: a logged conclusion by ``rule`` that the ground-truth
    verdict (``grounded``, as ``LawBook.ground_steps`` gives it) does not hold."""
    from ddlc.reason.conclusions import normalise_key

    fp = within = 0
    for s, m, (v, _) in zip(steps, margins_, grounded, strict=True):
        if any(c.rule == rule and not v.holds(normalise_key(c.literal), rule) for c in s.conclusions):
            fp += 1
            within += m.within_error
    return fp, within


__all__ = ["NUDGE", "SCHEMA", "Arrangement", "Margin", "MarginBook", "arrangement", "false_positives",
           "margins"]
