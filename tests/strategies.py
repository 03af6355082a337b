"""Hypothesis strategies for random ground DDL theories (engine agreement and property tests).

A theory draws a small pool of atoms (so rules collide, attack each other and loop), then
strict / defeasible / defeater rules with modes O and P, compensation chains on O rules,
plain, modal and negated modal body literals, an acyclic superiority relation, declared
conflicts and facts.  :func:`cases` pairs a theory with a few fact sets for multi-shot use.

Every choice is one small integer draw (cheap to generate, and it shrinks towards plain
positive literals, defeasible rules without a mode, no superiority).
"""

from __future__ import annotations

from dataclasses import dataclass

from hypothesis import strategies as st

from ddlc.theory import GBody, GLit, GRule, Kind, Theory

ATOMS = ("a", "b", "c", "d", "e", "f")
INPUTS = ("i", "j", "k")
_KINDS = (Kind.DEFEASIBLE, Kind.STRICT, Kind.DEFEATER)
_MODES = (None, "O", "P")
# body element types: plain, [O], [P], ~[O], ~[P]
_ELEMS = ((None, False), ("O", False), ("P", False), ("O", True), ("P", True))


@dataclass(frozen=True)
class Profile:
    """What the generator may produce (switch constructs off to isolate a divergence)."""

    max_atoms: int = 5
    max_rules: int = 8
    max_body: int = 3
    modes: bool = True  # O and P rules
    modal_body: bool = True  # [O]a, [P]a in bodies
    negated_modal: bool = True  # ~[O]a, ~[P]a in bodies
    chains: bool = True  # a (x) b (x) c on O rules
    conflicts: bool = True
    strict: bool = True
    defeaters: bool = True
    # bodies only over input atoms that head no rule: every body element then has the same
    # status under every semantics option (isolates one proof condition from the rest)
    flat: bool = False


DEFAULT = Profile()


def _lit(pool: tuple[str, ...], n: int) -> GLit:
    return GLit(pool[(n >> 1) % len(pool)], bool(n & 1))


@st.composite
def rules(draw: st.DrawFn, rid: str, atoms: tuple[str, ...], p: Profile) -> GRule:
    kinds = [k for k in _KINDS if (k is not Kind.STRICT or p.strict)
             and (k is not Kind.DEFEATER or p.defeaters)]
    kind = kinds[draw(st.integers(0, len(kinds) - 1))]
    mode = _MODES[draw(st.integers(0, 2))] if p.modes and kind is not Kind.STRICT else None
    n_types = 1 + (2 if p.modal_body else 0) + (2 if p.modal_body and p.negated_modal else 0)
    pool = INPUTS if p.flat else atoms
    body = []
    for code in draw(st.lists(st.integers(0, 2 * len(pool) * 5 - 1), max_size=p.max_body)):
        modal, negated = _ELEMS[(code // (2 * len(pool))) % n_types]
        body.append(GBody(_lit(pool, code), modal, negated))
    head_len = 1
    if p.chains and mode == "O" and kind is Kind.DEFEASIBLE:
        head_len = min(draw(st.integers(1, 3)), len(atoms))
    first = draw(st.integers(0, 2 * len(atoms) - 1))
    head = [_lit(atoms, first)]
    for step in range(1, head_len):  # distinct atoms along a chain
        sign = draw(st.booleans())
        head.append(GLit(atoms[((first >> 1) + step) % len(atoms)], sign))
    return GRule(rid, rid, kind, mode, tuple(body), tuple(head))


@st.composite
def theories(draw: st.DrawFn, p: Profile = DEFAULT) -> Theory:
    """A random ground theory over a small atom pool."""
    atoms = ATOMS[: draw(st.integers(2, p.max_atoms))]
    n_rules = draw(st.integers(1, p.max_rules))
    rs = [draw(rules(f"r{i}", atoms, p)) for i in range(n_rules)]
    # acyclic superiority: a lower index beats a higher one (rule order is random anyway)
    sup: list[tuple[str, str]] = []
    for i, j in draw(st.lists(st.tuples(st.integers(0, n_rules - 1),
                                        st.integers(0, n_rules - 1)), max_size=4)):
        if i != j:
            pair = (rs[min(i, j)].id, rs[max(i, j)].id)
            if pair not in sup:
                sup.append(pair)
    conflicts: list[tuple[GLit, GLit]] = []
    if p.conflicts:
        for x, y in draw(st.lists(st.tuples(st.integers(0, 2 * len(atoms) - 1),
                                            st.integers(0, 2 * len(atoms) - 1)), max_size=2)):
            a, b = _lit(atoms, x), _lit(atoms, y)
            if a.atom != b.atom and (a, b) not in conflicts:
                conflicts.append((a, b))
    fpool = atoms + INPUTS if p.flat else atoms
    facts = {_lit(fpool, n) for n in draw(st.lists(st.integers(0, 2 * len(fpool) - 1),
                                                    max_size=2))}
    return Theory(facts=tuple(sorted(facts)), rules=tuple(rs), superiority=tuple(sup),
                  conflicts=tuple(conflicts))


def fact_sets(th: Theory) -> st.SearchStrategy[list[GLit]]:
    """Input facts for one decision, over the theory's atoms (and now and then a new atom)."""
    pool = tuple(dict.fromkeys(tuple(th.atoms()) + INPUTS + ("fresh",)))
    return st.lists(st.integers(0, 2 * len(pool) - 1), max_size=3, unique=True).map(
        lambda ns: list(dict.fromkeys(_lit(pool, n) for n in ns)))


@st.composite
def cases(draw: st.DrawFn, p: Profile = DEFAULT, decisions: int = 3) -> tuple[Theory, list]:
    """A theory and ``decisions`` fact sets to reason with on one live engine."""
    th = draw(theories(p))
    return th, [draw(fact_sets(th)) for _ in range(decisions)]
