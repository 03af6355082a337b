"""The native index's bulk path (``index._common``: every rule factual, defeasible, with a plain
body, no declared conflict; numpy from ``slots.BULK`` rules on) builds the arrays its
per-rule loop builds, atoms numbered in the same first-seen order."""

from __future__ import annotations

from array import array

import numpy as np
import pytest

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason.conclusions import Semantics
from ddlc.reason.families import build
from ddlc.reason.native import index as index_mod
from ddlc.reason.native.index import Index

SEMANTICS = [Semantics(), Semantics(ambiguity="propagation"), Semantics(team_defeat=False),
             Semantics(ambiguity="propagation", team_defeat=False)]


def _fields(ix: Index) -> dict[str, object]:
    out: dict[str, object] = {}
    for k, v in vars(ix).items():
        if k in ("theory", "layout"):
            continue
        if k == "keyspace":
            v = (v.atoms, v.labels, v.nl)
        elif isinstance(v, array):
            v = (v.typecode, v.tolist())
        out[k] = v
    return out


def _both(theory: Theory, sem: Semantics, monkeypatch: pytest.MonkeyPatch) -> tuple[dict, dict, bool]:
    loop = _fields(Index(theory, sem))
    took: list[bool] = []
    real = index_mod._common

    def spy(*a: object) -> object:
        got = real(*a)  # type: ignore[arg-type]
        took.append(got is not None)
        return got

    with monkeypatch.context() as m:
        m.setattr(index_mod, "bulk_numpy", lambda n: np)  # the bulk path at any size
        m.setattr(index_mod, "_common", spy)
        bulk = _fields(Index(theory, sem))
    return loop, bulk, bool(took) and took[0]


@pytest.mark.parametrize("family,params", [("chain", (30,)), ("tree", (4, 3)), ("dag", (20, 3)),
                                           ("teams", (6,)), ("circle", (12,)), ("levels-", (5,))])
@pytest.mark.parametrize("sem", SEMANTICS, ids=str)
def test_the_bulk_path_builds_the_loops_arrays(family: str, params: tuple[int, ...], sem: Semantics,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    theory = build(family, *params)
    loop, bulk, took = _both(theory, sem, monkeypatch)
    assert took  # these families are all of the common case
    assert bulk == loop


def test_a_rule_id_twice_and_superiority_over_it_read_as_in_the_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    a, b, c = GLit("a"), GLit("b"), GLit("c", True)
    rules = (GRule("r1", "r1", Kind.DEFEASIBLE, None, (GBody(a),), (b,)),
             GRule("r2", "r2", Kind.DEFEASIBLE, None, (GBody(b), GBody(a)), (c,)),
             GRule("r1", "r1", Kind.DEFEASIBLE, None, (), (GLit("b", True),)),
             GRule("r3", "r3", Kind.DEFEASIBLE, None, (GBody(GLit("z")),), (GLit("c"),)))
    theory = Theory(facts=(a, GLit("y")), rules=rules, superiority=(("r3", "r2"), ("r1", "r3")))
    for sem in SEMANTICS:
        loop, bulk, took = _both(theory, sem, monkeypatch)
        assert took and bulk == loop


@pytest.mark.parametrize("odd", ["mode", "strict", "modal body", "conflict"])
def test_a_rule_off_the_common_case_leaves_the_whole_theory_to_the_loop(
        odd: str, monkeypatch: pytest.MonkeyPatch) -> None:
    a, b = GLit("a"), GLit("b")
    plain = GRule("r1", "r1", Kind.DEFEASIBLE, None, (GBody(a),), (b,))
    other = {"mode": GRule("r2", "r2", Kind.DEFEASIBLE, "O", (GBody(a),), (b,)),
             "strict": GRule("r2", "r2", Kind.STRICT, None, (GBody(a),), (b,)),
             "modal body": GRule("r2", "r2", Kind.DEFEASIBLE, None, (GBody(a, "O"),), (b,)),
             "conflict": GRule("r2", "r2", Kind.DEFEASIBLE, None, (GBody(b),), (a,))}[odd]
    conflicts = ((a, b),) if odd == "conflict" else ()
    theory = Theory(facts=(a,), rules=(plain, other), conflicts=conflicts)
    loop, bulk, took = _both(theory, Semantics(), monkeypatch)
    assert not took and bulk == loop


@pytest.mark.parametrize("family,params", [("chain", (30,)), ("teams", (6,)), ("levels", (4,))])
@pytest.mark.parametrize("sem", SEMANTICS, ids=str)
def test_the_loop_builds_the_same_arrays_with_list_or_array_buffers(
        family: str, params: tuple[int, ...], sem: Semantics, monkeypatch: pytest.MonkeyPatch) -> None:
    """Below ``slots.LISTS`` rules the loop collects its items in lists (packed into arrays
    after it), above in arrays: the same index either way."""
    from ddlc.reason.native import slots

    theory = build(family, *params)
    with monkeypatch.context() as m:
        m.setattr(index_mod, "_common", lambda *a: None)  # the loop, not the bulk path
        lists = _fields(Index(theory, sem))
        m.setattr(index_mod, "buffers", lambda n: slots._int_array)
        arrays = _fields(Index(theory, sem))
    assert lists == arrays


def test_counts_offsets_expand_group_dense_and_sparse() -> None:
    import random

    from ddlc.reason.native.slots import counts, expand, group, ints, offsets

    rng = random.Random(4)
    for n, m in ((50, 400), (400, 20), (1, 0), (30, 30)):
        keys = [rng.randrange(-1, n) for _ in range(m)]
        want = [keys.count(i) for i in range(n)]
        for ks in (keys, ints(keys)):
            got = counts(ks, n)
            assert isinstance(got, array) and got.tolist() == want
        cnt = [rng.randrange(0, 3) for _ in range(n)]
        assert offsets(cnt).tolist() == [sum(cnt[:i]) for i in range(n + 1)]
        assert expand(cnt).tolist() == [i for i in range(n) for _ in range(cnt[i])]
        vals = list(range(m))
        ok = [k for k in keys if k >= 0]
        off, data = group([k for k in keys if k >= 0], vals[:len(ok)], n)
        assert off.tolist() == offsets([ok.count(i) for i in range(n)]).tolist()
        assert data.tolist() == sorted(range(len(ok)), key=ok.__getitem__)


def _loop_and_lean(theory: Theory, sem: Semantics,
                   monkeypatch: pytest.MonkeyPatch) -> tuple[dict, dict, bool]:
    """The per-rule loop's fields (``_common`` refusing) and those of ``_common`` without numpy
    (its lean loop, as below ``slots.BULK``), and whether the lean loop took the theory."""
    with monkeypatch.context() as m:
        m.setattr(index_mod, "_common", lambda *a: None)
        loop = _fields(Index(theory, sem))
    took: list[bool] = []
    real = index_mod._common

    def spy(np: object, *a: object) -> object:
        got = real(np, *a)  # type: ignore[arg-type]
        took.append(np is None and got is not None)
        return got

    with monkeypatch.context() as m:
        m.setattr(index_mod, "bulk_numpy", lambda n: None)
        m.setattr(index_mod, "_common", spy)
        lean = _fields(Index(theory, sem))
    return loop, lean, bool(took) and took[0]


@pytest.mark.parametrize("family,params", [("chain", (30,)), ("tree", (4, 3)), ("dag", (20, 3)),
                                           ("teams", (6,)), ("circle", (12,)), ("levels-", (5,))])
@pytest.mark.parametrize("sem", SEMANTICS, ids=str)
def test_the_lean_loop_builds_the_loops_arrays(family: str, params: tuple[int, ...], sem: Semantics,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    loop, lean, took = _loop_and_lean(build(family, *params), sem, monkeypatch)
    assert took and lean == loop


def test_the_lean_loop_reads_a_rule_id_twice_and_inputs_as_the_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    a, b, c = GLit("a"), GLit("b"), GLit("c", True)
    rules = (GRule("r1", "r1", Kind.DEFEASIBLE, None, (GBody(a),), (b,)),
             GRule("r2", "r2", Kind.DEFEASIBLE, None, (GBody(b), GBody(a)), (c,)),
             GRule("r1", "r1", Kind.DEFEASIBLE, None, (), (GLit("b", True),)),
             GRule("r3", "r3", Kind.DEFEASIBLE, None, (GBody(GLit("z")),), (GLit("c"),)))
    theory = Theory(facts=(a, GLit("y")), rules=rules, superiority=(("r3", "r2"), ("r1", "r3")),
                    inputs=("q", "b"))
    for sem in SEMANTICS:
        loop, lean, took = _loop_and_lean(theory, sem, monkeypatch)
        assert took and lean == loop


@pytest.mark.parametrize("odd", ["mode", "strict", "modal body"])
@pytest.mark.parametrize("at", [0, 1, 3])
def test_the_lean_loop_gives_a_theory_off_the_common_case_back_with_its_atoms_unnumbered(
        odd: str, at: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """A rule off the common case anywhere (first, in the middle, last): the lean loop gives
    up, takes back the atoms it numbered, and the per-rule loop builds the same index."""
    a = GLit("a")
    plain = [GRule(f"r{i}", f"r{i}", Kind.DEFEASIBLE, None, (GBody(GLit(f"x{i}")),), (GLit(f"h{i}"),))
             for i in range(3)]
    other = {"mode": GRule("o", "o", Kind.DEFEASIBLE, "O", (GBody(a),), (GLit("n"),)),
             "strict": GRule("o", "o", Kind.STRICT, None, (GBody(a),), (GLit("n"),)),
             "modal body": GRule("o", "o", Kind.DEFEASIBLE, None, (GBody(GLit("m")), GBody(a, "O")),
                                 (GLit("n"),))}[odd]
    plain.insert(at, other)
    theory = Theory(facts=(a,), rules=tuple(plain), inputs=("q",))
    loop, lean, took = _loop_and_lean(theory, Semantics(), monkeypatch)
    assert not took and lean == loop


def test_identity_ranges_are_fresh_copies_of_any_length() -> None:
    from ddlc.reason.native.slots import expand, identity, offsets

    for n in (0, 1, 5, 4, 1000, 1025, 3, 5000):
        got = identity(n)
        assert isinstance(got, array) and got.tolist() == list(range(n))
        got.append(-1)  # a copy: the kept range is untouched
        assert identity(n).tolist() == list(range(n))
        assert offsets([1] * n).tolist() == list(range(n + 1)) and expand([1] * n).tolist() == list(range(n))
