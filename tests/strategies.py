"""Hypothesis strategies for random ground DDL theories (engine agreement and property tests).

A theory draws a small pool of atoms (so rules collide, attack each other and loop), then
strict / defeasible / defeater rules with modes O and P, compensation chains on O rules,
plain, modal and negated modal body literals, an acyclic superiority relation, declared
conflicts and facts.  :func:`cases` pairs a theory with a few fact sets for multi-shot use.
"""

from __future__ import annotations

from dataclasses import dataclass

from hypothesis import strategies as st

from ddlc.theory import GBody, GLit, GRule, Kind, Theory

ATOMS = ("a", "b", "c", "d", "e", "f")


@dataclass(frozen=True)
class Profile:
    """What the generator may produce (switch constructs off to isolate a divergence)."""

    max_atoms: int = 5
    max_rules: int = 8
    max_body: int = 3
    modes: bool = True  # O and P rules
    modal_body: bool = True  # [O]a, [P]a, ~[O]a, ~[P]a in bodies
    chains: bool = True  # a (x) b (x) c on O rules
    conflicts: bool = True
    strict: bool = True
    defeaters: bool = True


DEFAULT = Profile()


def literals(atoms: tuple[str, ...]) -> st.SearchStrategy[GLit]:
    return st.builds(GLit, st.sampled_from(atoms), st.booleans())


@st.composite
def body_elements(draw: st.DrawFn, atoms: tuple[str, ...], modal: bool) -> GBody:
    lit = draw(literals(atoms))
    if not modal or draw(st.integers(0, 2)) > 0:
        return GBody(lit)
    return GBody(lit, draw(st.sampled_from(("O", "P"))), draw(st.booleans()))


@st.composite
def rules(draw: st.DrawFn, rid: str, atoms: tuple[str, ...], p: Profile) -> GRule:
    kinds = [Kind.DEFEASIBLE, Kind.DEFEASIBLE]
    if p.strict:
        kinds.append(Kind.STRICT)
    if p.defeaters:
        kinds.append(Kind.DEFEATER)
    kind = draw(st.sampled_from(kinds))
    mode = None
    if p.modes and kind is not Kind.STRICT:
        mode = draw(st.sampled_from((None, None, "O", "P")))
    # strict rules only take plain bodies: their +D/-D reading of a modal literal is undefined
    modal = p.modal_body and kind is not Kind.STRICT
    body = tuple(draw(st.lists(body_elements(atoms, modal), max_size=p.max_body)))
    head_len = 1
    if p.chains and mode == "O" and kind is Kind.DEFEASIBLE:
        head_len = draw(st.integers(1, 3))
    head_atoms = draw(
        st.lists(st.sampled_from(atoms), min_size=head_len, max_size=head_len, unique=True)
        if len(atoms) >= head_len
        else st.just(list(atoms[:1]))
    )
    head = tuple(GLit(a, draw(st.booleans())) for a in head_atoms)
    return GRule(rid, rid, kind, mode, body, head)


@st.composite
def theories(draw: st.DrawFn, p: Profile = DEFAULT) -> Theory:
    """A random ground theory over a small atom pool."""
    n_atoms = draw(st.integers(2, p.max_atoms))
    atoms = ATOMS[:n_atoms]
    n_rules = draw(st.integers(1, p.max_rules))
    rs = [draw(rules(f"r{i}", atoms, p)) for i in range(n_rules)]
    # acyclic superiority: only from earlier to later in a random order
    order = draw(st.permutations(range(n_rules)))
    pairs = [(i, j) for i in range(n_rules) for j in range(n_rules) if i < j]
    chosen = draw(st.lists(st.sampled_from(pairs), max_size=4, unique=True)) if pairs else []
    sup = tuple((rs[order[i]].id, rs[order[j]].id) for i, j in chosen)
    conflicts: tuple[tuple[GLit, GLit], ...] = ()
    if p.conflicts and n_atoms >= 2:
        cands = st.tuples(literals(atoms), literals(atoms)).filter(lambda c: c[0].atom != c[1].atom)
        conflicts = tuple(dict.fromkeys(draw(st.lists(cands, max_size=2))))
    facts = tuple(dict.fromkeys(draw(st.lists(literals(atoms), max_size=2))))
    return Theory(facts=facts, rules=tuple(rs), superiority=sup, conflicts=conflicts)


def fact_sets(th: Theory) -> st.SearchStrategy[list[GLit]]:
    """Input facts for one decision, over the theory's atoms (and now and then a new atom)."""
    atoms = tuple(th.atoms()) + ("fresh",)
    return st.lists(literals(atoms), max_size=3, unique=True)


@st.composite
def cases(draw: st.DrawFn, p: Profile = DEFAULT, decisions: int = 3) -> tuple[Theory, list]:
    """A theory and ``decisions`` fact sets to reason with on one live engine."""
    th = draw(theories(p))
    return th, [draw(fact_sets(th)) for _ in range(decisions)]
