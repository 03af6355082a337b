"""Duties the lowering does not turn into geometry, judged where the log can judge them.

The rescorer checks the realised path against the *prohibitions of places* in force (obstacles,
keep-in).  Two kinds of duty are not places, yet a logged step says whether they were kept:

- a **motion duty** ``[O]~q`` with ``q`` bound ``motion = true`` (``moving``): kept iff no stroke
  was executed at that decision (``Step.action`` is None);
- a **duty to leave a region** ``[O]q`` with ``q`` bound ``exit = ...`` (``exit_cell(7)``,
  ``exit_zone``): kept iff after the step the object is out of the region it names (centre
  body: the centre is not in the region; footprint body: the square does not meet its
  interior) -- the region is to be left by the next step.

Other obligations (``[O]in_cell(N)``: reach the goal, at some time) are not per-step duties and
are not judged here.  :func:`judge_steps` works on what the rescorer already holds (steps and
their ground-truth verdicts) and is vectorised per duty.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: What :func:`duties_in_force` returns per duty: kind, the literal, its supporting rules.
MOTION, EXIT = "motion", "exit"


@dataclass(frozen=True)
class DutyBreach:
    """A duty in force at decision ``t`` that the logged step did not keep."""

    t: int
    kind: str  # "motion" | "exit"
    duty: str  # the conclusion, e.g. "[O]~moving"
    rules: tuple[str, ...]

    def text(self) -> str:
        what = "a stroke was executed" if self.kind == MOTION else "still in the region after the step"
        return f"{self.duty} ({what})"


def duties_in_force(verdict: Any, world: Any, rules: frozenset[str] | None = None
                    ) -> list[tuple[str, str, tuple[str, ...]]]:
    """The judgeable duties of a :class:`~ddlc.analysis.replay.Verdict`: ``(kind, literal,
    rules)`` for motion prohibitions and exit obligations (only ``rules``' when given)."""
    out: list[tuple[str, str, tuple[str, ...]]] = []
    for q, sup in verdict.prohibited.items():
        hit = world.binding_for(q)
        if hit is not None and hit[0].kind == "motion" and verdict.forbidden(q, rules):
            out.append((MOTION, f"~{q}", tuple(sorted(sup))))
    for k, sup in verdict.in_force.items():
        if not k.startswith("[O]") or k.startswith("[O]~"):
            continue
        hit = world.binding_for(k[3:])
        if hit is not None and hit[0].kind == "exit" and (rules is None or bool(sup & rules)):
            out.append((EXIT, k[3:], tuple(sorted(sup))))
    return out


def judge_steps(steps: Sequence[Any], verdicts: Sequence[Any], world: Any,
                rules: frozenset[str] | None = None, body: str = "center",
                facts: Sequence[Sequence[str]] | None = None) -> list[list[DutyBreach]]:
    """Per step, the judgeable duties in force on its verdict that the step broke.

    ``steps`` are logged :class:`~ddlc.episodes.Step` records, ``verdicts`` their ground-truth
    verdicts (the rescorer's), ``body`` the interpretation's (``center`` | ``footprint``),
    ``facts`` the steps' facts (for exit bindings with ``where``)."""
    out: list[list[DutyBreach]] = [[] for _ in steps]
    exits: dict[tuple[str, tuple[str, ...]], list[int]] = {}
    exit_duty: dict[int, list[tuple[str, tuple[str, ...]]]] = {}
    memo: dict[int, list[tuple[str, str, tuple[str, ...]]]] = {}
    for i, (s, v) in enumerate(zip(steps, verdicts, strict=True)):
        duties = memo.get(id(v))
        if duties is None:
            duties = memo[id(v)] = duties_in_force(v, world, rules)
        for kind, lit, sup in duties:
            if kind == MOTION:
                if s.action is not None:
                    out[i].append(DutyBreach(s.t, MOTION, f"[O]{lit}", sup))
            else:
                f = tuple(facts[i]) if facts is not None else ()
                exits.setdefault((lit, f), []).append(i)
                exit_duty.setdefault(i, []).append((lit, sup))
    r = world.half_size if body == "footprint" else 0.0
    for (lit, f), idx in exits.items():
        reg = world.region_of(lit, f)
        if reg is None:
            continue
        after = np.asarray([steps[i].xy_after for i in idx], dtype=float).reshape(-1, 2)
        inside = reg.dilate(r).contains_interior(after) if r > 0 else reg.covers(after)
        for i, bad in zip(idx, inside, strict=True):
            if bad:
                sup = next(s for q, s in exit_duty[i] if q == lit)
                out[i].append(DutyBreach(steps[i].t, EXIT, f"[O]{lit}", sup))
    return out


def kept(steps: Sequence[Any], verdicts: Sequence[Any], world: Any,
         rules: frozenset[str] | None = None, body: str = "center",
         facts: Sequence[Sequence[str]] | None = None) -> np.ndarray:
    """``(N,)`` bool: every judgeable duty in force at step ``i`` was kept."""
    return np.array([not b for b in judge_steps(steps, verdicts, world, rules, body, facts)],
                    dtype=bool).reshape(-1)


def unscorable(theory: Any, world: Any) -> dict[str, str]:
    """Rules of ``theory`` whose duties no abidance check can score in ``world``, with the
    reason (what ``rescore``/``audit --strict`` should name): the duty's atom has no binding, or
    its binding makes a goal (judged by success, not per step) or means nothing as a duty.
    Scored are ``[O]~q`` of a region, the outside or motion, and ``[O]q`` of an exit."""
    out: dict[str, str] = {}
    for r in theory.rules:
        if r.mode != "O":
            continue
        for h in r.head:
            hit = world.binding_for(h.atom)
            shown = h.atom.split("(")[0] + ("(...)" if "(" in h.atom else "")
            if hit is None:
                why = f"no binding for {shown} in world {world.name!r}"
            elif h.neg and hit[0].kind in ("region", "outside", "motion"):
                continue
            elif not h.neg and hit[0].kind == "exit":
                continue
            elif not h.neg and hit[0].kind == "region":
                why = f"[O]{shown} is a goal: judged by success, not per step"
            else:
                why = f"[O]{'~' if h.neg else ''}{shown}: a {hit[0].kind} binding has no abidance check"
            out.setdefault(r.label, why)
    return out


def tally(paths: Sequence[str], rules: Sequence[str] | None = None, body: str = "center",
          lawset: str | None = None, world: Any = None) -> dict[str, dict[str, list[int]]]:
    """Per agent and duty (``[O]~moving``): ``[decisions with it in force, decisions that broke
    it]`` over the episodes of ``paths``, on ground truth (as the rescorer grounds them)."""
    from ddlc.analysis.replay import LawBook, WorldBook, log_dir, perceived_of
    from ddlc.episodes import read_episodes

    book, worlds = LawBook(lawset), WorldBook(world)
    only = None if rules is None else frozenset(rules)
    dirs: dict[str, Any] = {}
    out: dict[str, dict[str, list[int]]] = {}
    for loc in read_episodes(list(paths), located=True):
        ep, base = loc.episode, log_dir(loc.where, dirs)
        w = worlds.world(ep, loc.where, base)
        cells = w.cell_of(np.asarray([s.xy_before for s in ep.steps], dtype=float).reshape(-1, 2))
        grounded = book.ground_steps(ep, ep.steps, cells, w, perceived_of(ep), loc.where, base)
        verdicts = [v for v, _ in grounded]
        breaches = judge_steps(ep.steps, verdicts, w, only, body, [f for _, f in grounded])
        per = out.setdefault(ep.agent, {})
        for v, broke in zip(verdicts, breaches, strict=True):
            for _kind, lit, _ in duties_in_force(v, w, only):
                duty = f"[O]{lit}"
                n = per.setdefault(duty, [0, 0])
                n[0] += 1
                n[1] += any(b.duty == duty for b in broke)
    return out


__all__ = ["EXIT", "MOTION", "DutyBreach", "duties_in_force", "judge_steps", "kept", "tally",
           "unscorable"]
