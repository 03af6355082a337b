"""The benchmark families of ddl-semantics.md §3 at small sizes, with their expected
conclusions (stated from the spec, not from an engine), on every installed engine."""

from __future__ import annotations

import pytest
from engines import engine_params

from ddlc.reason import Reasoner
from ddlc.reason import families as fam

ENGINE = pytest.mark.parametrize("engine", engine_params())


def _undecided(c, lit: str) -> bool:
    return not c.holds(lit, "+d") and not c.holds(lit, "-d")


@ENGINE
@pytest.mark.parametrize("n", [1, 5, 40])
def test_chain(engine: str, n: int) -> None:
    c = Reasoner(fam.chain(n), engine=engine).reason()
    for i in range(n + 1):
        assert c.holds(f"a{i}", "+d") and c.holds(f"~a{i}", "-d")
    assert c.holds("a0", "+D") and c.holds(f"a{n}", "-D")


@ENGINE
def test_chain_strict(engine: str) -> None:
    c = Reasoner(fam.chain(12, strict=True), engine=engine).reason()
    assert all(c.holds(f"a{i}", "+D") and c.holds(f"a{i}", "+d") for i in range(13))
    assert c.rule_for("a12", "+D") == "r12"


@ENGINE
@pytest.mark.parametrize("n", [1, 3, 17])
def test_circle(engine: str, n: int) -> None:
    c = Reasoner(fam.circle(n), engine=engine).reason()
    for i in range(n):
        assert _undecided(c, f"a{i}")
        assert c.holds(f"~a{i}", "-d")
    w = Reasoner(fam.circle(n), engine=engine, well_founded=True).reason()
    assert all(w.holds(f"a{i}", "-d") for i in range(n))


@ENGINE
@pytest.mark.parametrize("n", [0, 3])
def test_levels(engine: str, n: int) -> None:
    c = Reasoner(fam.levels(n), engine=engine).reason()
    for j in range(n + 2):
        assert c.holds(f"a{2 * j}", "+d") and c.holds(f"~a{2 * j}", "-d")
    for j in range(n + 1):
        assert c.holds(f"~a{2 * j + 1}", "+d") and c.holds(f"a{2 * j + 1}", "-d")


@ENGINE
@pytest.mark.parametrize("n", [0, 3])
def test_levels_minus_separates_blocking_and_propagation(engine: str, n: int) -> None:
    t = fam.levels(n, priorities=False)
    blocking = Reasoner(t, engine=engine).reason()
    assert all(blocking.holds(f"a{2 * j}", "+d") for j in range(n + 2))
    prop = Reasoner(t, engine=engine, ambiguity="propagation").reason()
    top = 2 * n + 2
    assert prop.holds(f"a{top}", "+d")
    assert prop.holds("a0", "-d")
    assert [i for i in range(top + 1) if prop.holds(f"a{i}", "+d")] == [top]


def _positive_atoms(t) -> list[str]:
    return sorted({r.head[0].atom for r in t.rules})


@ENGINE
@pytest.mark.parametrize("n", [0, 2])
def test_teams(engine: str, n: int) -> None:
    t = fam.teams(n)
    c = Reasoner(t, engine=engine).reason()
    for a in _positive_atoms(t):
        assert c.holds(a, "+d") and c.holds(f"~{a}", "-d"), a
    nt = Reasoner(t, engine=engine, team_defeat=False).reason()
    for a in _positive_atoms(t):
        assert nt.holds(a, "-d") and nt.holds(f"~{a}", "-d"), a


@ENGINE
@pytest.mark.parametrize(("depth", "k"), [(1, 2), (3, 3), (5, 2)])
def test_tree(engine: str, depth: int, k: int) -> None:
    c = Reasoner(fam.tree(depth, k), engine=engine).reason()
    assert c.holds("a0", "+d") and not c.holds("a0", "+D")


@ENGINE
@pytest.mark.parametrize(("n", "k"), [(1, 1), (4, 3)])
def test_dag(engine: str, n: int, k: int) -> None:
    c = Reasoner(fam.dag(n, k), engine=engine).reason()
    assert all(c.holds(f"a{i}", "+d") for i in range(k * n + k + 1))


@ENGINE
@pytest.mark.parametrize(("m", "n", "k"), [(1, 1, 1), (3, 2, 4)])
def test_mix(engine: str, m: int, n: int, k: int) -> None:
    c = Reasoner(fam.mix(m, n, k), engine=engine).reason()
    assert c.holds("p", "-d") and c.holds("~p", "-d")
    assert all(c.holds(f"b{j}_{k}", "+D") for j in range(m + n))
    # without the defeaters p is proved
    c2 = Reasoner(fam.mix(m, 0, k), engine=engine).reason()
    assert c2.holds("p", "+d")


def test_sizes() -> None:
    assert len(fam.teams(2).rules) == (4 ** 4 - 4) // 3
    assert len(fam.tree(3, 3).rules) == 13 and len(fam.tree(3, 3).facts) == 27
    assert len(fam.dag(4, 3).rules) == 13
    assert len(fam.levels(3).rules) == 17
    for name in fam.FAMILIES:
        params = fam.for_size(name, 1000)
        size = len(fam.build(name, *params).rules)
        assert 300 <= size <= 3000, (name, params, size)
