"""The planner's fact path (``NativeEngine.reason_texts``) gives what ``reason`` gives.

``reason_texts`` reasons the relevant facts once per set of them and writes the local facts'
slots from what each fact alone sets (ddlc/reason/native/engine.py).  Every call here is checked
against ``NativeEngine.reason`` on the parsed facts of a fresh engine: every tag and every rule
behind one, the violations and the planner's ledger; on random theories (with and without
declared inputs, every semantics option), on random paper fact sets, and after rules are
inserted into the live engine.
"""

from __future__ import annotations

import dataclasses
import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ddlc
from ddlc.errors import DdlcError
from ddlc.lang.facts import literal
from ddlc.lang.theory import GRule, Theory
from ddlc.reason import Reasoner
from ddlc.reason.conclusions import Semantics
from ddlc.reason.ledger import ledger_entries
from ddlc.reason.native import NativeEngine
from ddlc.resources import data_path
from tests.strategies import cases

SEMANTICS = [Semantics(), Semantics("propagation"), Semantics(team_defeat=False),
             Semantics(well_founded=True)]


def same(got, want) -> None:
    """Two conclusions agree tag for tag, rule for rule, violation for violation."""
    assert dict(got.proved.items()) == dict(want.proved.items())
    assert dict(got.rules.items()) == dict(want.rules.items())
    assert got.violations() == want.violations()


def inserted(th: Theory) -> Theory:
    """``th`` with its rule ids renamed, to insert into a theory with the same ids."""
    rules = tuple(GRule("x" + r.id, "x" + r.label, r.kind, r.mode, r.body, r.head) for r in th.rules)
    sup = tuple(("x" + a, "x" + b) for a, b in th.superiority)
    return dataclasses.replace(th, rules=rules, superiority=sup)


def spaced(text: str) -> str:
    """The same literal as a non-canonical text (the grammar reads it)."""
    return text.replace("~", "~ ", 1) if text.startswith("~") else " " + text


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=cases(decisions=5), sem=st.sampled_from(SEMANTICS), inputs=st.integers(0, 3),
       canonical=st.booleans(), amend_at=st.integers(0, 5), extra=cases(decisions=1))
def test_reason_texts_equals_reason_on_random_theories(case, sem, inputs, canonical, amend_at, extra):
    th, decisions = case
    th = dataclasses.replace(th, inputs=tuple(th.atoms()[:inputs]))
    live = NativeEngine(th, sem)
    for n, facts in enumerate(decisions):
        if n == amend_at:  # rules inserted into the live engine: the kept states are dropped
            more = inserted(extra[0])
            live.amend(more)
            th = th.merged(more)
        texts = [str(f) if canonical else spaced(str(f)) for f in facts]
        for _ in range(2):  # the second call finds the kept state
            same(live.reason_texts(texts + texts[:1]), NativeEngine(th, sem).reason(facts))


def _paper_facts(rng: random.Random) -> list[str]:
    """A random decision's facts on the paper lawset, as the scenario writes them (and now
    and then a negated input, a repeated fact, both literals of one atom, or an unknown atom)."""
    cells = range(9)
    facts = ["cube"] if rng.random() < 0.9 else []
    facts += [f"sign({rng.choice(['white', 'yellow', 'green', 'red'])})"]
    c = rng.choice(cells)
    facts += [f"in_cell({c})", f"occupies({rng.choice([c, rng.choice(cells)])})"]
    facts += [f"visited({v})" for v in rng.sample(cells, rng.randint(1, 4))]
    facts += [f"goal_cell({rng.choice(cells)})", f"start_cell({rng.choice(cells)})"]
    odd = rng.random()
    if odd < 0.1:
        facts.append(f"~in_cell({rng.choice(cells)})")
    elif odd < 0.15:
        facts.append(facts[-1])
    elif odd < 0.2:
        facts.append("~" + facts[-1])
    elif odd < 0.22:
        facts.append("raining")
    elif odd < 0.25:
        facts.append("yellow_cell(4)")  # not a declared input: the general baseline
    rng.shuffle(facts)
    return facts


def test_reason_texts_equals_reason_on_random_paper_fact_sets():
    law = ddlc.load_lawset(data_path("lawsets", "paper.ddl"))
    r11 = ddlc.load_lawset(data_path("lawsets", "paper-r11.ddl"))
    rng = random.Random(7)
    live = Reasoner(law)
    plain = Reasoner(law)
    amended = False
    sets = [_paper_facts(rng) for _ in range(300)]
    for n, facts in enumerate(sets + sets[:100]):  # the last 100: seen before
        if n == 200:
            live.amend(r11)
            plain.amend(r11)
            amended = True
        got = live.reason_texts(facts)
        want = plain.reason([literal(f) for f in facts])
        same(got, want)
        assert ledger_entries(got) == ledger_entries(want), (n, facts)
    assert amended


def test_the_paper_facts_the_rules_never_read_are_local():
    """The split is in use: the cells, starts and history of cells other than the centre are
    local on the paper lawset, so fact sets that differ only in them share one fixpoint."""
    law = ddlc.load_lawset(data_path("lawsets", "paper.ddl"))
    e = NativeEngine(law.theory)
    base = ["cube", "sign(yellow)", "goal_cell(8)", "occupies(5)"]
    for cell in range(9):
        e.reason_texts([*base, f"in_cell({cell})", f"start_cell({cell})", f"visited({cell})"])
    kinds = {t: rec[1] is not None for t, rec in e._recs.items()}
    assert kinds["in_cell(3)"] and kinds["start_cell(0)"] and kinds["visited(3)"]
    # R10's compensation is reached when ~in_cell(4) is violated: in_cell(4) is read
    assert not kinds["in_cell(4)"] and not kinds["visited(4)"]
    assert not kinds["goal_cell(8)"] and not kinds["occupies(5)"]
    assert not kinds["cube"] and not kinds["sign(yellow)"]
    assert len(e._finals) == 2  # cell 4 (its facts are read), and every other cell


def test_a_bad_fact_text_is_the_parser_error():
    law = ddlc.load_lawset(data_path("lawsets", "paper.ddl"))
    with pytest.raises(DdlcError) as got:
        Reasoner(law).reason_texts(["cube", "in_cell("])
    with pytest.raises(DdlcError) as want:
        literal("in_cell(")
    assert got.value.message == want.value.message


@pytest.mark.parametrize("text, facts", [
    # a strict rule concludes ~a: a's Δ~a slot is the fixpoint's, not a's alone
    ("input a, b\nr1: b -> ~a\n", ["a", "b"]),
    # a declared conflict: the fact a decides the opposed ∂c, which b's rule supports
    ("input a, b\nconflict a, c\nr1: b => c\n", ["a", "b"]),
])
def test_a_fact_whose_atom_a_rule_decides_is_not_local(tmp_path, text, facts):
    (tmp_path / "t.ddl").write_text(text)
    law = ddlc.load_lawset(tmp_path / "t.ddl")
    e = NativeEngine(law.theory)
    e.reason_texts(facts[:1])  # a alone first: what it sets would be kept if it were local
    same(e.reason_texts(facts), NativeEngine(law.theory).reason([literal(f) for f in facts]))
    assert e._recs["a"][1] is None  # type: ignore[index]


def test_reason_texts_of_an_engine_without_a_fact_path_is_its_reason():
    pytest.importorskip("clingo")
    law = ddlc.load_lawset(data_path("lawsets", "paper.ddl"))
    r = Reasoner(law, engine="clingo")
    facts = ["cube", "sign(yellow)", "in_cell(5)", "occupies(5)", "goal_cell(8)"]
    same(r.reason_texts(facts), r.reason(facts))
    same(r.reason_texts(facts), Reasoner(law).reason_texts(facts))
