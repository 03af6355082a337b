"""Exogenous inputs as data: what a scenario's ``[[events]]`` do to the lawset's ``input`` atoms.

Any declared ``input`` predicate of the lawset (``permit``, ``person``, ``sign(C)``) is driven by
events.  An event *fires* at a decision when all its triggers hold:

- ``at = N`` (that decision) or ``after = N`` (every decision from ``N`` on; ``until = M``
  stops before ``M``);
- ``when = "in_zone, ~permit"``: a conjunction of literals over the **true** state at the
  decision: atoms of the world's region/outside bindings read off the true pose (with the
  scenario's body), history atoms (``visited(7)``) and the inputs held.  It fires where the
  conjunction becomes true (it did not hold at the previous decision): the cube *enters* a
  region; ``once = true`` fires it at most once per episode;
- ``probability = p`` (with ``seed``): a Bernoulli draw per decision from a generator seeded
  by (the event's seed, the episode's seed, the event's index): reproducible per episode.

What it does: ``set = [atoms]`` makes input atoms hold, ``clear = [atoms]`` stops them holding,
``for = K`` reverts a ``set`` after ``K`` decisions.  A predicate listed in ``[inputs]
exclusive`` (default ``["sign"]``) holds one value at a time: setting ``sign(green)`` clears
``sign(yellow)``.  ``set_sign = "green"`` is short for ``set = ["sign(green)"]``; the sign is one
such input (the simulator also paints it).  ``[inputs] initial`` lists atoms held at t = 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddlc.errors import DdlcError

#: Keys of an ``[[events]]`` table that trigger or shape an input event.
TRIGGER_KEYS = {"at", "after", "until", "when", "once", "probability", "seed"}
ACTION_KEYS = {"set", "clear", "for"}


def pred_of(atom: str) -> str:
    """``sign(red)`` -> ``sign``; ``~permit`` -> ``permit``."""
    a = atom.lstrip("~").strip()
    i = a.find("(")
    return a if i < 0 else a[:i]


@dataclass(frozen=True)
class Trigger:
    """When an event fires (see the module docstring); ``None`` fields are not constraints."""

    at: int | None = None
    after: int | None = None
    until: int | None = None
    when: tuple[str, ...] = ()
    once: bool = False
    probability: float | None = None
    seed: int = 0

    @property
    def scheduled(self) -> bool:
        """Fires at one known decision only (``at``, nothing else)."""
        return (self.at is not None and self.after is None and not self.when
                and self.probability is None)

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {}
        for k in ("at", "after", "until", "probability"):
            if getattr(self, k) is not None:
                d[k] = getattr(self, k)
        if self.when:
            d["when"] = ", ".join(self.when)
        if self.once:
            d["once"] = True
        if self.probability is not None:
            d["seed"] = self.seed
        return d


def parse_trigger(e: dict[str, Any], ctx: str, where: str, max_steps: int) -> Trigger:
    """The trigger keys of one ``[[events]]`` table, checked."""
    def step(k: str) -> int | None:
        if k not in e:
            return None
        v = e[k]
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise DdlcError(f"{ctx}.{k}: expected an integer >= 0, got {v!r}", where=where)
        if k != "until" and v >= max_steps:
            raise DdlcError(f"{ctx}.{k}: step {v} is past the horizon (max_steps = {max_steps})",
                            where=where)
        return int(v)

    at, after, until = step("at"), step("after"), step("until")
    if at is not None and (after is not None or until is not None):
        raise DdlcError(f"{ctx}: give at, or after/until, not both", where=where)
    when: tuple[str, ...] = ()
    if "when" in e:
        w = e["when"]
        if not isinstance(w, str) or not w.strip():
            raise DdlcError(f"{ctx}.when: expected literals like \"in_zone, ~permit\"", where=where)
        when = tuple(p.strip() for p in w.split(",") if p.strip())
        for lit in when:
            if not _is_literal(lit):
                raise DdlcError(f"{ctx}.when: {lit!r} is not a ground literal", where=where)
    p = e.get("probability")
    if p is not None and (isinstance(p, bool) or not isinstance(p, int | float) or not 0 <= p <= 1):
        raise DdlcError(f"{ctx}.probability: expected a number in [0, 1], got {p!r}", where=where)
    seed = e.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise DdlcError(f"{ctx}.seed: expected an integer >= 0, got {seed!r}", where=where)
    if "seed" in e and p is None:
        raise DdlcError(f"{ctx}.seed: only a stochastic event (probability) takes a seed", where=where)
    once = e.get("once", False)
    if not isinstance(once, bool):
        raise DdlcError(f"{ctx}.once: expected true or false", where=where)
    if at is None and after is None and not when and p is None:
        raise DdlcError(f"{ctx}: expected a trigger: at, after, when or probability", where=where)
    return Trigger(at, after, until, when, once, None if p is None else float(p), int(seed))


def _is_literal(text: str) -> bool:
    from ddlc.lower.world import split_atom

    return split_atom(text.lstrip("~")) is not None and text.count("~") <= 1


def parse_atoms(v: Any, key: str, where: str, inputs: set[str]) -> tuple[str, ...]:
    """A list of ground input atoms (``permit``, ``sign(red)``) of the lawset's inputs."""
    from ddlc.lower.world import is_variable, split_atom

    if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
        raise DdlcError(f"{key}: expected a list of ground atoms", where=where)
    out = []
    for a in v:
        parts = split_atom(a)
        if parts is None or a.startswith("~") or any(is_variable(x) for x in parts[1]):
            raise DdlcError(f"{key}: {a!r} is not a ground atom", where=where)
        if parts[0] not in inputs:
            raise DdlcError(f"{key}: {parts[0]!r} is not an input of the lawset"
                            f" (inputs: {', '.join(sorted(inputs)) or 'none'})", where=where)
        out.append(f"{parts[0]}({','.join(parts[1])})" if parts[1] else parts[0])
    return tuple(out)


def check_when(trigger: Trigger, ctx: str, where: str, world: Any, inputs: set[str]) -> None:
    """Each ``when`` literal names a world-bound (region, outside, history) or input predicate."""
    bound = {b.predicate for b in world.bindings if b.kind in ("region", "outside", "history")}
    for lit in trigger.when:
        q = pred_of(lit)
        if q not in bound and q not in inputs:
            raise DdlcError(
                f"{ctx}.when: {q!r} is neither bound to a region in world {world.name!r} nor an"
                f" input of the lawset", where=where)


class InputTrack:
    """The inputs held during one episode, advanced decision by decision.

    ``events`` are the scenario's events (with ``trigger``, ``set``, ``clear``, ``hold``);
    ``seed`` is the episode's.  :meth:`advance` fires the events of a decision and applies
    their ``set``/``clear`` (and the reverts of ``for``), returning what changed.
    """

    def __init__(self, events: Sequence[Any], initial: Iterable[str], exclusive: Iterable[str],
                 seed: int) -> None:
        self.events = list(events)
        self.exclusive = set(exclusive)
        self.held: set[str] = set()
        for a in initial:
            self.put(a)
        self._rngs = {i: np.random.default_rng([e.trigger.seed, int(seed), i])
                      for i, e in enumerate(self.events) if e.trigger.probability is not None}
        self._was: dict[int, bool] = {}
        self._fired: set[int] = set()
        self._reverts: list[tuple[int, str]] = []

    def put(self, atom: str) -> list[str]:
        """Make ``atom`` hold (clearing the other values of an exclusive predicate); the atoms
        cleared."""
        q = pred_of(atom)
        gone = []
        if q in self.exclusive:
            gone = sorted(a for a in self.held if pred_of(a) == q and a != atom)
            self.held.difference_update(gone)
        self.held.add(atom)
        return gone

    def value(self, predicate: str) -> str | None:
        """The argument of the held atom of a one-argument ``predicate`` (``sign`` -> ``red``)."""
        for a in self.held:
            if pred_of(a) == predicate and "(" in a:
                return a[a.index("(") + 1 : -1]
        return None

    def predicates_in_conditions(self) -> set[str]:
        return {pred_of(lit) for e in self.events for lit in e.trigger.when}

    def fires(self, t: int, truth: set[str]) -> list[Any]:
        """The events that fire at decision ``t`` given the true atoms ``truth`` (held inputs
        are added here)."""
        out = []
        state = truth | self.held
        for i, e in enumerate(self.events):
            tr = e.trigger
            draw = self._rngs[i].random() if i in self._rngs else None  # drawn every decision
            ok = True
            if tr.at is not None:
                ok = t == tr.at
            if tr.after is not None:
                ok = ok and t >= tr.after
            if tr.until is not None:
                ok = ok and t < tr.until
            if tr.when:
                now = all((lit[1:].strip() not in state) if lit.startswith("~") else (lit in state)
                          for lit in tr.when)
                ok = ok and now and not self._was.get(i, False)
                self._was[i] = now
            if tr.once and i in self._fired:
                ok = False
            if ok and draw is not None and tr.probability is not None:
                ok = draw < tr.probability
            if ok:
                self._fired.add(i)
                out.append(e)
        return out

    def apply(self, t: int, fired: Sequence[Any], skip: Iterable[str] = ()) -> list[tuple[str, str]]:
        """Apply the reverts due at ``t`` and the ``set``/``clear`` of ``fired`` (predicates in
        ``skip`` untouched); the changes as ``("set" | "cleared", atom)`` in order."""
        skip = set(skip)
        changes: list[tuple[str, str]] = []
        due = [a for (k, a) in self._reverts if k == t]
        self._reverts = [(k, a) for (k, a) in self._reverts if k != t]
        for a in due:
            if a in self.held:
                self.held.discard(a)
                changes.append(("cleared", a))
        for e in fired:
            for a in e.clear:
                if pred_of(a) not in skip and a in self.held:
                    self.held.discard(a)
                    changes.append(("cleared", a))
            for a in e.set:
                if pred_of(a) in skip:
                    continue
                if a not in self.held:
                    changes.extend(("cleared", g) for g in self.put(a))
                    changes.append(("set", a))
                if e.hold is not None:
                    self._reverts.append((t + e.hold, a))
        return changes


__all__ = ["ACTION_KEYS", "TRIGGER_KEYS", "InputTrack", "Trigger", "check_when", "parse_atoms",
           "parse_trigger", "pred_of"]
