"""The native engine's slot layout (issue 25): a theory without a mode or a modal body element
gets slots for Δ and ∂ only (and ∫ under ambiguity propagation), and answers every key -- the
[O]/[P] ones included -- exactly as the full layout does; an amend that brings a mode in
switches to the full layout."""

from __future__ import annotations

from array import array
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason.conclusions import Conclusions, Semantics, all_keys
from ddlc.reason.native import NativeEngine
from ddlc.reason.native import index as index_module
from ddlc.reason.native.slots import D, layout
from tests.strategies import Profile, cases
from tests.test_native import reference

ALL_SEMANTICS = [Semantics(a, t, w) for a in ("blocking", "propagation") for t in (True, False)
                 for w in (False, True)]
MODE_FREE = Profile(modes=False, modal_body=False, negated_modal=False, chains=False)
_SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _sem_id(s: Semantics) -> str:
    return f"{s.ambiguity}-team{s.team_defeat}-wf{s.well_founded}"


@contextmanager
def full_layout() -> Iterator[None]:
    """Engines built inside hold every layer (as they did before the short layout)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(index_module, "reaches_modal", lambda theory: True)
        yield


def everything(c: Conclusions) -> dict[str, Any]:
    """All a result says: tags and rules (whole and per key), violations, lines, rows, JSON and
    the explanation of every key."""
    keys = all_keys(c.theory)
    return {
        "proved": dict(c.proved),
        "get": [c.proved.get(k) for k in keys],
        "in": [k in c.proved for k in keys],
        "rules": dict(c.rules),
        "rule_of": [c.rules.get((t, k)) for k in keys for t in ("+D", "+d", "-d")],
        "violations": [v.to_json() for v in c.violations()],
        "lines": c.lines(True, "all"),
        "reachable": c.lines(False, "reachable"),
        "text": "".join(c.text(False, "all", refuted=False)),
        "rows": list(c.rows(True)),
        "json": c.to_json(),
        "explain": [c.explain(k).to_json() for k in keys],
    }


def _known(c: Conclusions, theory: Theory) -> dict[str, frozenset[str]]:
    keys = set(all_keys(theory))
    return {k: v for k, v in c.proved.items() if k in keys}


@pytest.mark.parametrize("sem", ALL_SEMANTICS, ids=_sem_id)
@_SETTINGS
@given(case=cases(MODE_FREE))
def test_mode_free_theory_gets_the_short_layout_and_the_same_conclusions(
        sem: Semantics, case: tuple[Theory, list[list[GLit]]]) -> None:
    theory, decisions = case
    prop = sem.ambiguity == "propagation"
    short = NativeEngine(theory, sem)
    with full_layout():
        full = NativeEngine(theory, sem)
    assert (short._ix.L, short._ix.layout.modal) == ((3, False) if prop else (2, False))
    assert (full._ix.L, full._ix.layout.modal) == ((7, True) if prop else (4, True))
    modal_keys = [k for k in all_keys(theory) if k[:1] == "["]
    before = None
    for facts in [[], *decisions]:
        a, b = short.reason(facts), full.reason(facts)
        assert everything(a) == everything(b)
        assert all(a.proved.get(k) == frozenset({"-d"}) for k in modal_keys)
        assert _known(a, theory) == reference(theory, facts, team=sem.team_defeat, prop=prop,
                                              well_founded=sem.well_founded)
        texts = [str(f) for f in facts]
        assert everything(short.reason_texts(texts)) == everything(full.reason_texts(texts))
        if before is not None:  # the what-if diff compares the layout's per-key codes
            assert before[0].diff(a).to_json() == before[1].diff(b).to_json()
        before = (a, b)


def _rule_ids(theory: Theory, tag: str) -> Theory:
    """``theory`` with its rule ids (and labels) prefixed by ``tag``, atoms kept."""
    rules = tuple(GRule(tag + r.id, tag + r.label, r.kind, r.mode, r.body, r.head) for r in theory.rules)
    return Theory(facts=theory.facts, rules=rules, conflicts=theory.conflicts,
                  superiority=tuple((tag + a, tag + b) for a, b in theory.superiority))


@pytest.mark.parametrize("sem", ALL_SEMANTICS, ids=_sem_id)
@_SETTINGS
@given(case=cases(MODE_FREE), more=cases(), plain=cases(MODE_FREE))
def test_amend_switches_to_the_full_layout_when_a_mode_comes_in(
        sem: Semantics, case: tuple[Theory, list[list[GLit]]],
        more: tuple[Theory, list[list[GLit]]], plain: tuple[Theory, list[list[GLit]]]) -> None:
    theory, decisions = case
    engine = NativeEngine(theory, sem)
    old = engine.reason(decisions[0])
    old_view = everything(old)
    # a mode-free amendment keeps the short layout
    engine.amend(_rule_ids(plain[0], "p_"))
    assert not engine._ix.layout.modal
    # a modal one (over the same atoms) switches to the full layout
    modal = _rule_ids(more[0], "m_")
    engine.amend(modal)
    merged = engine.theory
    reaches = any(r.mode or any(b.modal for b in r.body) for r in merged.rules)
    assert engine._ix.layout.modal == reaches
    fresh = NativeEngine(merged, sem)
    with full_layout():
        full = NativeEngine(merged, sem)
    prop = sem.ambiguity == "propagation"
    for facts in decisions:
        got = engine.reason(facts)
        assert everything(got) == everything(fresh.reason(facts)) == everything(full.reason(facts))
        assert _known(got, merged) == reference(merged, facts, team=sem.team_defeat, prop=prop,
                                                well_founded=sem.well_founded)
    assert everything(old) == old_view  # a result from before the amend reads as it did


def test_each_layouts_then_table_names_what_a_tag_guards() -> None:
    """``Layout.then`` (the fixpoint's dispatch per layer): 1 at Δ, 2 at ∂O and ∫O, else 0
    (the layer after ∂O and ∫O guards nothing: the fixpoint inlines its ``derived``)."""
    for modal in (False, True):
        for prop in (False, True):
            ly = layout(modal, prop)
            want = [1 if lay == D else 2 if lay in (ly.OB, ly.SO) else 0 for lay in range(ly.L)]
            assert list(ly.then) == want
            assert all(ly.then[lay + 1] == 0 for lay in (ly.OB, ly.SO) if lay >= 0)  # ∂P, ∫P: nothing


@pytest.mark.parametrize("sem", ALL_SEMANTICS, ids=_sem_id)
@_SETTINGS
@given(case=cases())
def test_a_small_index_reads_lists_and_rows_with_the_arrays_conclusions(
        sem: Semantics, case: tuple[Theory, list[list[GLit]]]) -> None:
    """Below ``SMALL`` the index keeps the arrays the fixpoint reads as lists, up to ``ROWS``
    slot events and rule instances their rows as tuples, and the baselines' counters as bytes
    (``Index.narrow``); kept as arrays and CSR rows (as a large index keeps them) every result
    is the same."""
    theory, decisions = case
    small = NativeEngine(theory, sem)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(index_module, "ROWS", -1)
        lists = NativeEngine(theory, sem)
        mp.setattr(index_module, "SMALL", 0)
        arrays = NativeEngine(theory, sem)
    for rows in ("c_rows", "i_rows"):
        assert getattr(small._ix, rows) is not None
        assert getattr(lists._ix, rows) is None and getattr(arrays._ix, rows) is None
    assert all(type(getattr(lists._ix, k)) is list for k in index_module._READ)
    assert small._ix.narrow and not arrays._ix.narrow  # the counters as bytes, and as arrays
    assert type(small._bases.baseline.state.unmet) is bytearray
    assert all(type(getattr(arrays._ix, k)) is array for k in index_module._READ)
    for facts in [[], *decisions]:
        want = everything(arrays.reason(facts))
        assert everything(lists.reason(facts)) == want
        assert everything(small.reason(facts)) == want


def test_an_index_whose_counters_pass_255_keeps_them_as_arrays() -> None:
    """300 rules for one head: 300 supporters of ∂p, more than a byte holds, so the baselines
    keep the counters as arrays; the conclusions are those of the rules."""
    p, a = GLit("p"), GLit("a")
    rules = tuple(GRule(f"r{i}", f"r{i}", Kind.DEFEASIBLE, None, (GBody(a),), (p,)) for i in range(300))
    engine = NativeEngine(Theory(rules=rules))
    assert not engine._ix.narrow
    assert type(engine._bases.baseline.state.live_supporters) is array
    assert engine.reason([a]).tags("p") == {"-D", "+d"}
    assert engine.reason([]).tags("p") == {"-D", "-d"}
