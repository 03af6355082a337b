"""Engine answers that were wrong (issue 26): each test fails on the code before its fix.

- a fact about an atom no rule mentions gets its minus tags too (``-D ~x``, ``-d [O]x`` ...);
- ``--well-founded`` refutes loops through ``~[O]x`` / ``~[P]x`` (both engines);
- ``--ambiguity propagation --well-founded`` refutes support loops (both engines);
- ``--no-team-defeat`` keeps an index linear in the theory (native engine).
"""

from __future__ import annotations

from array import array

import pytest
from engines import engine_params
from hypothesis import HealthCheck, given, settings
from strategies import Profile, cases
from test_native import reference

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason import Reasoner
from ddlc.reason.asp import ClingoEngine
from ddlc.reason.conclusions import Semantics, all_keys
from ddlc.reason.native import NativeEngine

D = Kind.DEFEASIBLE


def _rule(rid: str, body: list[GBody], head: list[GLit], mode: str | None = None) -> GRule:
    return GRule(rid, rid, D, mode, tuple(body), tuple(head))


@pytest.mark.parametrize("engine", engine_params())
def test_fact_about_an_unknown_atom_has_its_minus_tags(engine: str) -> None:
    th = Theory(facts=(GLit("a"),), rules=(_rule("r1", [GBody(GLit("a"))], [GLit("b")]),))
    got = Reasoner(th, engine=engine).reason(["x", "~y", "z", "~z"])
    assert got.tags("x") == {"+D", "+d"}
    assert got.tags("~x") == {"-D", "-d"}
    assert got.tags("y") == {"-D", "-d"}
    assert got.tags("z") == got.tags("~z") == {"+D", "+d"}
    for k in ("[O]x", "[O]~x", "[P]x", "[P]~x", "[O]~y", "[P]z"):
        assert got.tags(k) == {"-d"}, k
    # exactly what the same facts give when the theory itself states them
    facts = (GLit("x"), GLit("y", True), GLit("z"), GLit("z", True))
    stated = Reasoner(Theory(facts=th.facts + facts, rules=th.rules), engine=engine).reason([])
    for k in all_keys(stated.theory):
        assert got.tags(k) == stated.tags(k), k


@pytest.mark.parametrize("engine", engine_params())
def test_well_founded_refutes_a_loop_through_a_negated_modal(engine: str) -> None:
    """Fact p3, ``r1: ~[O]p1 => [O]p3``, ``r2: => [O]~p3 (x) p1``: +d [O]~p3 needs r1
    discarded, i.e. +d [O]p1, which needs r2 at index 2, i.e. +d [O]~p3 again.  Every
    derivation loops, so the well-founded option gives -d [O]~p3 (and -d [O]p1)."""
    p1, p3 = GLit("p1"), GLit("p3")
    th = Theory(facts=(p3,), rules=(
        _rule("r1", [GBody(p1, "O", True)], [p3], "O"),
        _rule("r2", [], [p3.complement(), p1], "O")))
    plain = Reasoner(th, engine=engine).reason([])
    assert plain.tags("[O]~p3") == set()  # a loop: undecided without the option
    got = Reasoner(th, engine=engine, well_founded=True).reason([])
    assert "-d" in got.tags("[O]~p3")
    assert "-d" in got.tags("[O]p1")
    assert "+d" not in got.tags("[O]~p3")


@pytest.mark.parametrize("engine", engine_params())
def test_well_founded_refutes_a_support_loop_under_propagation(engine: str) -> None:
    """``r0: ~p0 => ~p0``, ``r1: => p0``: the support of ~p0 only loops through itself, so
    with ambiguity propagation and the well-founded option r0 is unsupported and +d p0."""
    p0 = GLit("p0")
    th = Theory(rules=(_rule("r0", [GBody(p0.complement())], [p0.complement()]),
                       _rule("r1", [], [p0])))
    plain = Reasoner(th, engine=engine, ambiguity="propagation").reason([])
    assert plain.tags("p0") == {"-D"}  # undecided without the option
    got = Reasoner(th, engine=engine, ambiguity="propagation", well_founded=True).reason([])
    assert got.tags("p0") == {"-D", "+d"}
    assert got.tags("~p0") == {"-D", "-d"}


WF = [Semantics(a, t, True) for a in ("blocking", "propagation") for t in (True, False)]


@pytest.mark.slow
@pytest.mark.parametrize("sem", WF, ids=lambda s: f"{s.ambiguity}-team{s.team_defeat}")
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=cases(Profile(max_atoms=4, max_rules=6), decisions=2))
def test_well_founded_agrees_with_a_naive_reference(sem: Semantics, case) -> None:
    """Both engines give the well-founded model that the naive reference of test_native.py
    computes from the definition of the greatest unfounded set, call after call."""
    theory, decisions = case
    keys = set(all_keys(theory))
    engines = [NativeEngine(theory, sem), ClingoEngine(theory, sem)]
    for facts in decisions:
        want = reference(theory, facts, team=sem.team_defeat,
                         prop=sem.ambiguity == "propagation", well_founded=True)
        for e in engines:
            got = {k: v for k, v in e.reason(facts).proved.items() if k in keys}
            assert got == want, e.name


def _no_team_theory(n: int, chain: bool = False, champion: bool = False) -> Theory:
    """``n`` rules alternating ``=> p`` / ``=> ~p``; ``chain``: r0 > r1 > ... ; ``champion``:
    one more rule for p superior to every rule for ~p."""
    p = GLit("p")
    rules = [_rule(f"r{i}", [], [p if i % 2 == 0 else p.complement()]) for i in range(n)]
    sup = [(f"r{i}", f"r{i + 1}") for i in range(n - 1)] if chain else []
    if champion:
        rules.append(_rule("w", [], [p]))
        sup += [("w", f"r{i}") for i in range(1, n, 2)]
    return Theory(rules=tuple(rules), superiority=tuple(sup))


def _index_entries(engine: NativeEngine) -> int:
    """Entries of every array, byte array and container the engine's index keeps."""
    return sum(len(v) for v in vars(engine).values()
               if isinstance(v, (array, bytearray, set, dict, list)))


@pytest.mark.parametrize("variant", [{}, {"chain": True}, {"champion": True}],
                         ids=["same-head", "sup-chain", "champion"])
def test_no_team_defeat_index_is_linear(variant: dict) -> None:
    """Without team defeat the index grows linearly with the rules (it held a table per attack
    and supporter: 10,000 rules for one literal and its complement took over 1 GB); the
    answers stay those of the naive reference, and 10,000 rules reason."""
    sem = Semantics(team_defeat=False)
    small, large = (NativeEngine(_no_team_theory(n, **variant), sem) for n in (400, 3200))
    assert _index_entries(large) <= 10 * _index_entries(small)  # 8x the rules; quadratic: 64x
    for n in (2, 3, 6):
        th = _no_team_theory(n, **variant)
        want = reference(th, [], team=False)
        for e in (NativeEngine(th, sem), ClingoEngine(th, sem)):
            assert {k: v for k, v in e.reason([]).proved.items() if k in want} == want
    big = NativeEngine(_no_team_theory(10_000, **variant), sem).reason([])
    win = variant.get("champion", False)
    assert big.tags("p") == ({"-D", "+d"} if win else {"-D", "-d"})
    assert big.tags("~p") == {"-D", "-d"}
    if win:
        assert big.rule_for("p") == "w"


def test_a_fact_the_declared_inputs_baseline_already_proved_names_no_rule() -> None:
    """Found by hypothesis (test_native::test_declared_inputs_change_nothing): with ``b``
    declared an input, the prefix proves ~b strictly (r0: [O]a -> ~b, [O]a from r4); a call
    giving the fact ~b then kept naming r0 for +D/+d ~b, where the engine without declared
    inputs names no rule for a fact."""
    a, not_b = GLit("a", False), GLit("b", True)
    rules = (GRule("r0", "r0", Kind.STRICT, None, (GBody(a, "O", False),), (not_b,)),
             GRule("r1", "r1", Kind.DEFEASIBLE, None, (), (a,)),
             GRule("r4", "r4", Kind.DEFEASIBLE, "O", (GBody(a, None, False),), (a,)))
    sem = Semantics("blocking", True, False)
    plain = NativeEngine(Theory((), rules, (), (), ()), sem).reason([not_b])
    declared = NativeEngine(Theory((), rules, (), (), ("b",)), sem).reason([not_b])
    assert dict(declared.proved) == dict(plain.proved)
    assert dict(declared.rules) == dict(plain.rules)
    assert ("+D", "~b") not in dict(declared.rules) and "+D" in dict(declared.proved)["~b"]
