"""``Conclusions.lines()`` written from the native engine's arrays (issue 25, item 1) are the
lines the generic writer makes from the ``proved`` mapping, and clingo's, for every option;
``modal="reachable"`` leaves out the modal keys of atoms no rule with a mode heads."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from strategies import cases

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason.asp import ClingoEngine
from ddlc.reason.conclusions import Conclusions, LineWriter, Semantics
from ddlc.reason.native import NativeEngine


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=cases(decisions=2))
def test_lines_from_the_arrays_are_the_generic_lines(case) -> None:
    theory, decisions = case
    native, clingo = NativeEngine(theory), ClingoEngine(theory, Semantics())
    for facts in decisions:
        c = native.reason(facts)
        assert isinstance(c.proved, LineWriter)
        generic = Conclusions(c.engine, c.semantics, c.theory, dict(c.proved.items()))
        other = clingo.reason(facts)
        for undecided in (False, True):
            for modal in ("all", "reachable"):
                want = generic.lines(undecided, modal)
                assert c.lines(undecided, modal) == want
                assert other.lines(undecided, modal) == want


def test_reachable_modal_lines() -> None:
    a, b = GLit("a"), GLit("b")
    plain = Theory(facts=(a,), rules=(GRule("r", "r", Kind.DEFEASIBLE, None, (GBody(a),), (b,)),))
    c = NativeEngine(plain).reason([])
    assert c.lines(modal="reachable") == ["+D a", "+d a", "-D ~a", "-d ~a", "-D b", "+d b",
                                          "-D ~b", "-d ~b"]
    assert any(x.startswith("-d [O]") for x in c.lines())  # the default writes every key
    deontic = plain.merged(Theory(rules=(GRule("o", "o", Kind.DEFEASIBLE, "O", (), (b,)),)))
    got = NativeEngine(deontic).reason([]).lines(modal="reachable")
    assert [x for x in got if "[" in x] == ["+d [O]b", "-d [O]~b", "+d [P]b", "-d [P]~b"]
    with pytest.raises(ValueError, match="modal"):
        c.lines(modal="some")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=cases(decisions=2))
def test_json_from_the_arrays_is_the_generic_json(case) -> None:
    theory, decisions = case
    native = NativeEngine(theory)
    for facts in decisions:
        c = native.reason(facts)
        generic = Conclusions(c.engine, c.semantics, c.theory, dict(c.proved.items()),
                              dict(c.rules.items()))
        for modal in ("all", "reachable"):
            assert c.to_json(modal) == generic.to_json(modal)
