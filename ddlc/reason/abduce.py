"""Abduction at the logic level: the minimal changes to the input facts under which a goal holds.

``abduce(reasoner, facts, "+d [O]~in_cell(4)", negate=True)`` answers "what would have to be
different for the centre to stop being forbidden?": every *minimal* set of changes to the input
facts (no proper subset works) under which the goal holds (with ``negate``: stops holding),
smallest first, each with the explanation of the goal under it.

The search space.  The changeable atoms are the lawset's ``input`` atoms of the predicates in
``over`` (default: every input predicate), plus the given facts of those predicates.  A
predicate in ``one_of`` is one *variable* whose value is one of its atoms (a sign shows one
colour, the cube is in one cell): changing it (``sign(yellow) -> sign(green)``) is one change;
the default takes every predicate with arguments that the facts give exactly one atom of.
Every other atom is a boolean variable (``+visited(4)``, ``-cube``).  Given negative facts
(``~x``) and facts outside ``over`` stay as they are.  A change set is *admissible* when the
facts it gives contain no pair of a declared ``conflict``.

The method: exact enumeration by size with two prunings, both sound.  (1) *Relevance*: only
atoms in the goal's dependency cone can change it: from the goal's literal, every rule for it
or an opponent (any mode: supporters, attackers, beaters), their bodies and the chain elements
before it, transitively, skipping *dead* rules (a plain body literal no fact, input or live rule
can give, as ``R5b`` for ``occupies(0)``); and the atoms of declared conflicts, which decide
admissibility.  A change whose old and new atoms are outside both changes neither the goal nor
admissibility, so no minimal set contains it (``goal_cell(0)`` does not matter to
``[O]~in_cell(4)``).  (2) *Supersets*: sizes are enumerated in order, so a candidate that
contains a solution already found is not minimal and is not reasoned on.  Every other candidate
costs one native call (tens of microseconds, see ``docs/whatif.md``); clingo's optimisation would
ground and solve the whole encoding per model instead, which costs more than the few dozen calls
the paper lawset needs.  Before searching, the number of candidates up to ``max_size`` (after
the relevance pruning) is counted exactly; past ``bound`` the search is refused with
that count (narrow ``over`` or lower ``max_size``).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ddlc.errors import DdlcError
from ddlc.lang.theory import GLit, Kind, Theory

SCHEMA = "ddlc.abduction/1"
#: Candidate change sets the search may examine (counted before it starts); past it, a refusal.
SEARCH_BOUND = 200_000
#: The largest change set searched by default.
MAX_SIZE = 3


@dataclass(frozen=True, slots=True)
class Goal:
    """A tag on a key: ``+d [O]~in_cell(4)``."""

    tag: str
    key: str

    def holds(self, conclusions: Any) -> bool:
        return self.tag in conclusions.proved.get(self.key, ())

    def __str__(self) -> str:
        return f"{self.tag} {self.key}"


def parse_goal(text: str, theory: Theory) -> Goal:
    """``+d [O]~in_cell(4)``, ``-d sign(red)`` or a bare literal (``+d`` implied); ``~[P]q`` is
    read as the opposite tag on ``[P]q``.  The literal must be one the theory mentions."""
    from ddlc.lang.syntax import parse_query
    from ddlc.reason.conclusions import all_keys, key

    t = text.strip()
    tag = "+d"
    head, _, rest = t.partition(" ")
    if head in ("+d", "-d", "+D", "-D"):
        tag, t = head, rest.strip()
    if not t:
        raise DdlcError(f"goal {text!r}: expected a tag and a literal such as '+d [O]~in_cell(4)'")
    q = parse_query(t)
    if q.negated:  # ~[P]q: +d of it is -d [P]q
        if tag not in ("+d", "-d"):
            raise DdlcError(f"goal {text!r}: a negated modal literal takes +d or -d")
        tag = "-d" if tag == "+d" else "+d"
    if q.modal is not None and tag in ("+D", "-D"):
        raise DdlcError(f"goal {text!r}: modal literals have the tags +d and -d only")
    k = key(q.lit, q.modal)
    if k not in set(all_keys(theory)):
        raise DdlcError(f"goal {text!r}: the lawset does not mention {q.lit.atom}")
    return Goal(tag, k)


@dataclass(frozen=True, slots=True)
class Edit:
    """One change: ``old -> new`` for a one-of variable, ``+new`` or ``-old`` for an atom."""

    old: GLit | None
    new: GLit | None

    def __str__(self) -> str:
        if self.old is None:
            return f"+{self.new}"
        if self.new is None:
            return f"-{self.old}"
        return f"{self.old} -> {self.new}"

    def to_json(self) -> dict[str, Any]:
        return {"remove": None if self.old is None else str(self.old),
                "add": None if self.new is None else str(self.new)}


@dataclass(frozen=True)
class Solution:
    """A minimal change set, the facts it gives, and the goal's explanation under them."""

    edits: tuple[Edit, ...]
    facts: tuple[GLit, ...]
    conclusions: Any

    @property
    def size(self) -> int:
        return len(self.edits)

    def explanation(self, goal: Goal) -> Any:
        return self.conclusions.explain(goal.key)

    def to_json(self, goal: Goal) -> dict[str, Any]:
        ex = self.explanation(goal)
        return {"size": self.size, "changes": [e.to_json() for e in self.edits],
                "text": [str(e) for e in self.edits], "facts": [str(f) for f in self.facts],
                "explanation": {k: v for k, v in ex.to_json().items() if k != "schema"}}


@dataclass(frozen=True)
class Abduction:
    """Every minimal change set up to ``max_size``, smallest first (ties in search order)."""

    goal: Goal
    negate: bool
    facts: tuple[GLit, ...]
    over: tuple[str, ...]
    one_of: tuple[str, ...]
    max_size: int
    solutions: tuple[Solution, ...]
    candidates: int  # admissible-or-not candidate sets counted before the search
    calls: int  # reasoner calls the search made

    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "goal": str(self.goal),
            "negate": self.negate,
            "facts": [str(f) for f in self.facts],
            "over": list(self.over),
            "one_of": list(self.one_of),
            "max_size": self.max_size,
            "candidates": self.candidates,
            "calls": self.calls,
            "solutions": [s.to_json(self.goal) for s in self.solutions],
        }


def predicate(atom: str) -> str:
    """``sign(red)`` -> ``sign``; ``cube`` -> ``cube``."""
    i = atom.find("(")
    return atom if i < 0 else atom[:i]


@dataclass(frozen=True)
class Space:
    """The variables of a search: each a tuple of alternative values to its current one
    (``None``: absent), pruned to the relevant ones; ``fixed`` facts never change."""

    fixed: tuple[GLit, ...]
    current: tuple[GLit | None, ...]
    alternatives: tuple[tuple[GLit | None, ...], ...]
    one_of: tuple[str, ...]


def space(theory: Theory, facts: Sequence[GLit], over: Iterable[str] | None = None,
          one_of: Iterable[str] | None = None, goal: Goal | None = None,
          prune: bool = True) -> Space:
    """The variables of an abduction over ``facts`` (see the module docstring); ``prune=False``
    keeps the changes the relevance pruning would drop (for brute-force checks)."""
    preds_in = tuple(dict.fromkeys(predicate(a) for a in theory.inputs))
    over_t = preds_in if over is None else tuple(dict.fromkeys(over))
    unknown = [p for p in over_t if p not in preds_in and not any(predicate(f.atom) == p for f in facts)]
    if unknown:
        raise DdlcError(f"--over {', '.join(unknown)}: not an input predicate of the lawset"
                        f" (inputs: {', '.join(preds_in) or 'none'})")
    overs = set(over_t)
    facts = list(dict.fromkeys(facts))
    pos = [f for f in facts if not f.neg and predicate(f.atom) in overs]
    fixed = tuple(f for f in facts if f.neg or predicate(f.atom) not in overs)
    blocked = {f.atom for f in fixed if f.neg}
    atoms = [a for a in dict.fromkeys([*theory.inputs, *(f.atom for f in pos)])
             if predicate(a) in overs and a not in blocked]
    if one_of is None:  # a predicate with arguments that the facts give one atom of
        count: dict[str, int] = {}
        for f in pos:
            if "(" in f.atom:
                count[predicate(f.atom)] = count.get(predicate(f.atom), 0) + 1
        one_of_t = tuple(p for p in over_t if count.get(p) == 1)
    else:
        one_of_t = tuple(dict.fromkeys(one_of))
        bad = [p for p in one_of_t if p not in overs]
        if bad:
            raise DdlcError(f"--one-of {', '.join(bad)}: not among the predicates searched over")
        many = [p for p in one_of_t if sum(predicate(f.atom) == p for f in pos) > 1]
        if many:
            raise DdlcError(f"--one-of {', '.join(many)}: the facts give more than one atom of it")
    rel = relevant_atoms(theory, [*fixed, *(GLit(a) for a in atoms)], goal) if prune else None
    have = {f.atom for f in pos}

    def useful(old: GLit | None, new: GLit | None) -> bool:
        return rel is None or any(x is not None and x.atom in rel for x in (old, new))

    current: list[GLit | None] = []
    alternatives: list[tuple[GLit | None, ...]] = []
    for p in one_of_t:
        vals = [GLit(a) for a in atoms if predicate(a) == p]
        cur = next((v for v in vals if v.atom in have), None)
        opts = [v for v in vals if v != cur]  # one value stays one value: never none
        current.append(cur)
        alternatives.append(tuple(v for v in opts if useful(cur, v)))
    ones = set(one_of_t)
    for a in atoms:
        if predicate(a) in ones:
            continue
        lit = GLit(a)
        cur = lit if a in have else None
        alt = None if cur is not None else lit
        current.append(cur)
        alternatives.append((alt,) if useful(cur, alt) else ())
    return Space(fixed, tuple(current), tuple(alternatives), one_of_t)


def relevant_atoms(theory: Theory, possible_facts: Iterable[GLit], goal: Goal | None = None) -> set[str]:
    """Atoms a fact of which can change a conclusion other than its own: those in the plain
    body of a rule that is not dead, in the head of such a factual rule, in such an
    ``[O]`` chain before its last element, in a declared conflict, and the goal's.

    A rule is *dead* when a plain literal of its body can never be proved: no fact can give it
    and every rule for it is dead (a greatest fixpoint, so a literal that only a loop supports
    stays possible: it may be undecided, and an undecided body still blocks)."""
    facts = {*theory.facts, *possible_facts}
    dead: set[int] = set()
    while True:
        possible = set(facts)
        for i, r in enumerate(theory.rules):
            if i not in dead and r.mode is None and r.kind is not Kind.DEFEATER:
                possible.update(r.head)
        more = {i for i, r in enumerate(theory.rules) if i not in dead
                and any(b.modal is None and b.lit not in possible for b in r.body)}
        if not more:
            break
        dead |= more
    live = [r for i, r in enumerate(theory.rules) if i not in dead]
    if goal is not None:  # conflict atoms too: a change to one can make a fact set admissible
        return _cone(theory, live, goal) | {x.atom for pair in theory.conflicts for x in pair}
    rel: set[str] = set()
    for r in live:
        rel.update(b.lit.atom for b in r.body if b.modal is None)
        if r.mode is None:
            rel.update(h.atom for h in r.head)
        elif r.mode == "O":
            rel.update(h.atom for h in r.head[:-1])
    for x, y in theory.conflicts:
        rel.update((x.atom, y.atom))
    return rel


def _cone(theory: Theory, live: Sequence[Any], goal: Goal) -> set[str]:
    """The atoms the goal's tags can depend on: from the goal's literal, every rule (not dead)
    with a head element for the literal or an opponent of it, in any mode (supporters,
    attackers, beaters of every layer), with its body literals and, on a chain, the elements
    up to that one (their ``[O]`` and violation), transitively; a literal's facts are those of
    its atom and of its opponents' atoms.  The layers are merged: a superset."""
    opp: dict[GLit, set[GLit]] = {}
    for x, y in theory.conflicts:
        opp.setdefault(x, set()).add(y)
        opp.setdefault(y, set()).add(x)
    by_head: dict[str, list[Any]] = {}
    for r in live:
        for h in r.head:
            by_head.setdefault(h.atom, []).append(r)
    k = goal.key
    start = GLit.of(k[3:] if k.startswith("[") else k)
    seen: set[GLit] = set()
    todo = [start]
    while todo:
        lit = todo.pop()
        if lit in seen:
            continue
        seen.add(lit)
        related = {lit, lit.complement(), *opp.get(lit, ()), *opp.get(lit.complement(), ())}
        todo.extend(related - seen)
        for a in {x.atom for x in related}:
            for r in by_head.get(a, ()):
                for i, h in enumerate(r.head):
                    if h in related:
                        todo.extend(r.head[: i + 1])
                        todo.extend(b.lit for b in r.body)
    return {x.atom for x in seen}


def count_candidates(sp: Space, max_size: int) -> int:
    """Change sets of size 1..``max_size`` over the space (before any superset pruning)."""
    poly = [1] + [0] * max_size  # elementary symmetric sums of the alternative counts
    for alt in sp.alternatives:
        n = len(alt)
        if n:
            for k in range(max_size, 0, -1):
                poly[k] += poly[k - 1] * n
    return sum(poly[1:])


def facts_of(sp: Space, change: dict[int, GLit | None]) -> list[GLit]:
    """The facts of the space with the variables in ``change`` set to their new values."""
    vals = [change.get(i, c) for i, c in enumerate(sp.current)]
    return [*sp.fixed, *(v for v in vals if v is not None)]


def admissible(theory: Theory, facts: Iterable[GLit]) -> bool:
    """No two facts form a declared conflict."""
    fs = set(facts)
    return not any(a in fs and b in fs for a, b in theory.conflicts)


def abduce(reasoner: Any, facts: Iterable[str | GLit], goal: str | Goal, negate: bool = False,
           over: Iterable[str] | None = None, one_of: Iterable[str] | None = None,
           max_size: int = MAX_SIZE, bound: int = SEARCH_BOUND) -> Abduction:
    """The minimal change sets (up to ``max_size`` changes) under which ``goal`` holds (or, with
    ``negate``, does not), smallest first; a :class:`DdlcError` past ``bound`` candidates."""
    from ddlc.reason import parse_fact

    theory: Theory = reasoner.theory
    if max_size < 0:
        raise DdlcError(f"--max must be >= 0, not {max_size}")
    g = goal if isinstance(goal, Goal) else parse_goal(goal, theory)
    base = [parse_fact(f) for f in facts]
    sp = space(theory, base, over, one_of, g)
    n = count_candidates(sp, max_size)
    if n > bound:
        raise DdlcError(
            f"abduction over {sum(map(bool, sp.alternatives))} changeable inputs up to {max_size}"
            f" changes has {n:,} candidate sets, past the search bound of {bound:,}; narrow --over"
            " or lower --max")

    def wanted(concl: Any) -> bool:
        return g.holds(concl) != negate

    calls = 0
    solutions: list[Solution] = []
    found: list[frozenset[tuple[int, GLit | None]]] = []
    base_facts = facts_of(sp, {})
    concl = reasoner.reason(base_facts)
    calls += 1
    if admissible(theory, base_facts) and wanted(concl):
        solutions.append(Solution((), tuple(base_facts), concl))
    else:
        idx = [i for i, alt in enumerate(sp.alternatives) if alt]
        for size in range(1, max_size + 1):
            for vars_ in itertools.combinations(idx, size):
                for values in itertools.product(*(sp.alternatives[i] for i in vars_)):
                    cand = frozenset(zip(vars_, values, strict=True))
                    if any(s <= cand for s in found):
                        continue
                    change = dict(cand)
                    fs = facts_of(sp, change)
                    if not admissible(theory, fs):
                        continue
                    concl = reasoner.reason(fs)
                    calls += 1
                    if wanted(concl):
                        found.append(cand)
                        edits = tuple(Edit(sp.current[i], change[i]) for i in vars_)
                        solutions.append(Solution(edits, tuple(fs), concl))
    return Abduction(g, negate, tuple(base), tuple(dict.fromkeys(
        predicate(a) for a in theory.inputs)) if over is None else tuple(over), sp.one_of, max_size,
        tuple(solutions), n, calls)


__all__ = ["MAX_SIZE", "SCHEMA", "SEARCH_BOUND", "Abduction", "Edit", "Goal", "Solution", "Space",
           "abduce", "admissible", "count_candidates", "facts_of", "parse_goal", "predicate",
           "relevant_atoms", "space"]
