"""Generators of the benchmark families of ddl-semantics.md section 3 as ground theories.

Maher et al. (TPLP 2001) and the Deimos DTScale suite scale defeasible reasoners with these
families; both engines (native and clingo), the tests and ``benchmarks/`` build them from here.
Each generator returns a plain :class:`~ddlc.lang.theory.Theory`; atoms are ``a0``, ``a1``, … (``p``
for the distinguished literal of ``teams`` and ``mix``), rule ids ``r0``, ``r1``, ….
:func:`build` dispatches by family name and :func:`for_size` picks parameters that reach a
target number of rules.
"""

from __future__ import annotations

from collections.abc import Callable

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory

FAMILIES = ("chain", "chain-strict", "circle", "levels", "levels-", "teams", "tree", "dag", "mix")


def _rule(rid: str, body: list[GLit], head: GLit, kind: Kind = Kind.DEFEASIBLE) -> GRule:
    return GRule(rid, rid, kind, None, tuple(GBody(b) for b in body), (head,))


def _a(i: int) -> GLit:
    return GLit(f"a{i}")


def chain(n: int, strict: bool = False) -> Theory:
    """Fact ``a0``; ``r_i: a_{i-1} => a_i`` (``->`` when ``strict``).  Expect +d (and +D) a0..an."""
    kind = Kind.STRICT if strict else Kind.DEFEASIBLE
    rules = tuple(_rule(f"r{i}", [_a(i - 1)], _a(i), kind) for i in range(1, n + 1))
    return Theory(facts=(_a(0),), rules=rules)


def circle(n: int) -> Theory:
    """``r_i: a_i => a_{(i+1) mod n}``.  Expect a_i undecided (-d with well-founded), -d ~a_i."""
    return Theory(rules=tuple(_rule(f"r{i}", [_a(i)], _a((i + 1) % n)) for i in range(n)))


def levels(n: int, priorities: bool = True) -> Theory:
    """The levels family: ``r0: => a0``; per i the four rules of section 3 and ``r_{4i+3} > r_{4i+2}``.

    With ``priorities=False`` it is levels-(n), which separates ambiguity blocking from
    propagation.
    """
    rules = [_rule("r0", [], _a(0))]
    sup: list[tuple[str, str]] = []
    for i in range(n + 1):
        rules.append(_rule(f"r{4 * i + 1}", [_a(2 * i + 1)], _a(2 * i).complement()))
        rules.append(_rule(f"r{4 * i + 2}", [], _a(2 * i + 1)))
        rules.append(_rule(f"r{4 * i + 3}", [_a(2 * i + 2)], _a(2 * i + 1).complement()))
        rules.append(_rule(f"r{4 * i + 4}", [], _a(2 * i + 2)))
        if priorities:
            sup.append((f"r{4 * i + 3}", f"r{4 * i + 2}"))
    return Theory(rules=tuple(rules), superiority=tuple(sup))


def teams(n: int) -> Theory:
    """``block(p, n)``: two rules for p beat two for ~p pairwise; each body is a fresh block.

    Expect +d and -d~ for every positive literal with team defeat, -d for both without it.
    Size: (4^(n+2) - 4) / 3 rules.
    """
    rules: list[GRule] = []
    sup: list[tuple[str, str]] = []
    counter = [0]

    def fresh() -> GLit:
        counter[0] += 1
        return _a(counter[0])

    # explicit stack instead of recursion: (literal, depth)
    stack: list[tuple[GLit, int]] = [(GLit("p"), n)]
    while stack:
        p, depth = stack.pop()
        bodies: list[list[GLit]] = [[], [], [], []]
        if depth > 0:
            fresh_lits = [fresh() for _ in range(4)]
            bodies = [[x] for x in fresh_lits]
            stack.extend((x, depth - 1) for x in fresh_lits)
        base = len(rules)
        ids = [f"r{base + j + 1}" for j in range(4)]
        heads = [p, p, p.complement(), p.complement()]
        rules.extend(_rule(ids[j], bodies[j], heads[j]) for j in range(4))
        sup.extend([(ids[0], ids[2]), (ids[1], ids[3])])
    return Theory(rules=tuple(rules), superiority=tuple(sup))


def tree(depth: int, k: int) -> Theory:
    """A complete k-ary tree of ``depth`` levels below the root ``a0``.

    Node i has children ``a_{ki+1} .. a_{ki+k}``; internal nodes have ``r_i: children => a_i``,
    leaves are facts.  Expect +d a0.  Size: (k^depth - 1)/(k - 1) rules, k^depth facts.
    """
    internal = sum(k**d for d in range(depth))
    total = sum(k**d for d in range(depth + 1))
    rules = tuple(
        _rule(f"r{i}", [_a(k * i + j) for j in range(1, k + 1)], _a(i)) for i in range(internal)
    )
    return Theory(facts=tuple(_a(i) for i in range(internal, total)), rules=rules)


def dag(n: int, k: int) -> Theory:
    """Facts ``a_{kn+1} .. a_{kn+k}``; ``r_i: a_{i+1}, …, a_{i+k} => a_i`` (i = 0..kn).  Expect +d a0."""
    facts = tuple(_a(k * n + j) for j in range(1, k + 1))
    rules = tuple(
        _rule(f"r{i}", [_a(i + j) for j in range(1, k + 1)], _a(i)) for i in range(k * n + 1)
    )
    return Theory(facts=facts, rules=rules)


def mix(m: int, n: int, k: int) -> Theory:
    """m defeasible rules for p and n defeaters for ~p; each body atom is the end of a strict chain.

    Body atom ``b{j}_k`` is reached from the fact ``b{j}_0`` by ``k`` strict rules.  Expect +D
    of every chain atom and -d p (the defeaters are applicable and nothing is superior).
    """
    facts: list[GLit] = []
    rules: list[GRule] = []
    p = GLit("p")
    for j in range(m + n):
        facts.append(GLit(f"b{j}_0"))
        for i in range(1, k + 1):
            rules.append(
                _rule(f"s{j}_{i}", [GLit(f"b{j}_{i - 1}")], GLit(f"b{j}_{i}"), Kind.STRICT)
            )
        end = GLit(f"b{j}_{k}")
        if j < m:
            rules.append(_rule(f"r{j}", [end], p))
        else:
            rules.append(_rule(f"d{j}", [end], p.complement(), Kind.DEFEATER))
    return Theory(facts=tuple(facts), rules=tuple(rules))


_BUILDERS: dict[str, Callable[..., Theory]] = {
    "chain": chain,
    "chain-strict": lambda n: chain(n, strict=True),
    "circle": circle,
    "levels": levels,
    "levels-": lambda n: levels(n, priorities=False),
    "teams": teams,
    "tree": tree,
    "dag": dag,
    "mix": mix,
}


def build(name: str, *params: int) -> Theory:
    """The theory of family ``name`` with positional parameters (``build("tree", 3, 2)``)."""
    if name not in _BUILDERS:
        raise ValueError(f"unknown family {name!r}; expected one of: {', '.join(FAMILIES)}")
    return _BUILDERS[name](*params)


def for_size(name: str, rules: int) -> tuple[int, ...]:
    """Parameters of family ``name`` whose theory has about ``rules`` rules (never far above)."""
    if name in ("chain", "chain-strict", "circle"):
        return (rules,)
    if name in ("levels", "levels-"):
        return (max(0, (rules - 1) // 4 - 1),)
    if name == "teams":
        n = 0
        while (4 ** (n + 3) - 4) // 3 <= rules * 1.5:
            n += 1
        return (n,)
    if name == "tree":
        depth = 1
        while (3 ** (depth + 1) - 1) // 2 <= rules * 1.5:
            depth += 1
        return (depth, 3)
    if name == "dag":
        return (max(1, (rules - 1) // 3), 3)
    if name == "mix":
        # (m + n) * (k + 1) rules with m = n and k = 9
        return (max(1, rules // 20), max(1, rules // 20), 9)
    raise ValueError(f"unknown family {name!r}")


__all__ = ["FAMILIES", "build", "chain", "circle", "dag", "for_size", "levels", "mix", "teams", "tree"]
