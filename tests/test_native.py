"""The native engine: agreement with a naive reference reading of ddl-semantics.md §2 on random
theories, the properties of §2, amend(), long chains, explanations and the CLI commands."""

from __future__ import annotations

import json
from functools import cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import ddlc
from ddlc.cli import app
from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason import Reasoner
from ddlc.reason import families as fam
from ddlc.reason.conclusions import Semantics, all_keys, body_element_holds, key
from ddlc.reason.explain import attackers, beaters, conditions, split_key, supporters
from ddlc.reason.native import NativeEngine
from ddlc.reason.native.baseline import Baselines
from ddlc.resources import data_path

PAPER_BASE = ["cube", "yellow_cell(3)", "yellow_cell(5)", "goal_cell(8)", "start_cell(0)"]


@cache
def paper():
    return ddlc.load_lawset(data_path("lawsets", "paper.ddl"))


# ------------------------------------------------------------------ naive reference engine
def reference(theory: Theory, facts: list[GLit], team: bool = True, prop: bool = False,
              well_founded: bool = False) -> dict:
    """Iterate the proof conditions of §2 literally, rule by rule, until nothing changes.

    Quadratic and slow on purpose: every condition is re-checked on every pass.  Support tags
    of ambiguity propagation are ``+S``/``-S``.  ``well_founded``: once nothing changes, the
    greatest unfounded set is found by its definition (start from every undecided tag, drop
    each whose minus condition fails while the rest read as refuted, until none is dropped),
    refuted, and the iteration resumes.
    """
    F = set(theory.facts) | set(facts)
    T: dict[str, set[str]] = {k: set() for k in all_keys(theory)}
    sup = set(theory.superiority)
    U: set[tuple[str, str]] = set()  # (key, "D" / "d" / "S") read as refuted

    def has(k: str, t: str) -> bool:
        return t in T.get(k, ()) or (t[0] == "-" and (k, t[1]) in U)

    def cstate(c, level: str) -> str:  # level "d" (proof) or "S" (support) or "D"
        k, want, _ = c
        if level == "D" and not k.startswith("["):
            want = "+D"
        elif level == "S" and want == "+d":
            want = "+S"
        opp = {"+d": "-d", "-d": "+d", "+D": "-D", "+S": "-S"}[want]
        return "holds" if has(k, want) else ("refuted" if has(k, opp) else "open")

    def applicable(inst, level="d") -> bool:
        return all(cstate(c, level) == "holds" for c in conditions(*inst))

    def discarded(inst, level="d") -> bool:
        return any(cstate(c, level) == "refuted" for c in conditions(*inst))

    def beats(t, s) -> bool:
        return (t[0].id, s[0].id) in sup

    def active(s) -> bool:
        return applicable(s, "S") if prop else applicable(s)

    def closed(s) -> bool:
        return discarded(s, "S") if prop else discarded(s)

    def plus(k: str) -> bool:
        modal, lit = split_key(k)
        if modal is None:
            if has(k, "+D"):
                return True
            if not all(has(key(m), "-D") for m in theory.opponents(lit)):
                return False
        if modal == "P" and has(key(lit, "O"), "+d"):
            return True
        sups = [r for r in supporters(theory, k) if applicable(r)]
        att = attackers(theory, k)
        if team:
            bt = [t for t in beaters(theory, k) if applicable(t)]
            return bool(sups) and all(closed(s) or any(beats(t, s) for t in bt) for s in att)
        return any(all(closed(s) or beats(r, s) for s in att) for r in sups)

    def minus(k: str) -> bool:
        modal, lit = split_key(k)
        if modal is None:
            if not has(k, "-D"):
                return False
            if any(has(key(m), "+D") for m in theory.opponents(lit)):
                return True
        if modal == "P" and not has(key(lit, "O"), "-d"):
            return False
        sups = supporters(theory, k)
        att = attackers(theory, k)
        if team:
            if all(discarded(r) for r in sups):
                return True
            bt = beaters(theory, k)
            return any(active(s) and all(discarded(t) or not beats(t, s) for t in bt)
                       for s in att)
        return all(discarded(r) or any(active(s) and not beats(r, s) for s in att)
                   for r in sups)

    def splus(k: str) -> bool:
        modal, lit = split_key(k)
        if modal is None and has(k, "+D"):
            return True
        if modal == "P" and has(key(lit, "O"), "+S"):
            return True
        att = attackers(theory, k)
        return any(applicable(r, "S") and all(discarded(s) or not beats(s, r) for s in att)
                   for r in supporters(theory, k))

    def sminus(k: str) -> bool:
        modal, lit = split_key(k)
        if modal is None and not has(k, "-D"):
            return False
        if modal == "P" and not has(key(lit, "O"), "-S"):
            return False
        att = attackers(theory, k)
        return all(discarded(r, "S") or any(applicable(s) and beats(s, r) for s in att)
                   for r in supporters(theory, k))

    def dminus(k: str) -> bool:
        return split_key(k)[1] not in F and all(
            discarded(r, "D") for r in supporters(theory, k, definite=True))

    def unfounded() -> set[tuple[str, str]]:
        fams = ("D", "d", "S") if prop else ("D", "d")
        cand = {(k, f) for k in T for f in fams if not (f == "D" and k.startswith("["))
                and not T[k] & {"+" + f, "-" + f}}
        test = {"D": dminus, "d": minus, "S": sminus}
        U.update(cand)
        while True:
            keep = {(k, f) for k, f in U if test[f](k)}
            if keep == U:
                break
            U.clear()
            U.update(keep)
        out = set(U)
        U.clear()
        return out

    changed = True
    while changed:
        changed = False
        for k in T:
            tags = T[k]
            modal, lit = split_key(k)
            new = set()
            if modal is None and not tags & {"+D", "-D"}:
                strict = supporters(theory, k, definite=True)
                if lit in F or any(applicable(r, "D") for r in strict):
                    new.add("+D")
                elif dminus(k):
                    new.add("-D")
            if not tags & {"+d", "-d"}:
                if plus(k):
                    new.add("+d")
                elif minus(k):
                    new.add("-d")
            if prop and not tags & {"+S", "-S"}:
                if splus(k):
                    new.add("+S")
                elif sminus(k):
                    new.add("-S")
            if new:
                tags |= new
                changed = True
        if not changed and well_founded:
            for k, f in unfounded():
                T[k].add("-" + f)
                changed = True
    return {k: frozenset(v - {"+S", "-S"}) for k, v in T.items() if v - {"+S", "-S"}}


# ------------------------------------------------------------------ random theories
ATOMS = ["a", "b", "c", "d"]


@st.composite
def theories(draw, negated_modal: bool = True, max_rules: int = 7):
    lit = st.builds(GLit, st.sampled_from(ATOMS), st.booleans())
    modal_choices = [None, "O", "P"]

    def body_elem():
        return st.builds(
            lambda lt, m, neg: GBody(lt, m, bool(m) and neg and negated_modal),
            lit, st.sampled_from(modal_choices), st.booleans())

    n = draw(st.integers(1, max_rules))
    rules = []
    for i in range(n):
        mode = draw(st.sampled_from(modal_choices))
        kind = draw(st.sampled_from([Kind.DEFEASIBLE, Kind.DEFEASIBLE, Kind.DEFEATER, Kind.STRICT]))
        body = tuple(draw(st.lists(body_elem(), max_size=2)))
        head = [draw(lit)]
        if mode == "O" and kind is Kind.DEFEASIBLE and draw(st.booleans()):
            h2 = draw(lit)
            if h2 != head[0]:
                head.append(h2)
        rules.append(GRule(f"r{i}", f"r{i}", kind, mode, body, tuple(head)))
    pairs = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=4))
    superiority = tuple(dict.fromkeys((f"r{i}", f"r{j}") for i, j in pairs if i < j))
    facts = tuple(draw(st.lists(lit, max_size=3, unique=True)))
    conflicts = ()
    if draw(st.booleans()):
        conflicts = ((GLit("a"), GLit("b")),)
    return Theory(facts=facts, rules=tuple(rules), superiority=superiority, conflicts=conflicts)


SEMANTICS = [
    Semantics(),
    Semantics(team_defeat=False),
    Semantics(ambiguity="propagation"),
    Semantics(ambiguity="propagation", team_defeat=False),
]

_SETTINGS = settings(max_examples=80, deadline=None,
                     suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("sem", SEMANTICS, ids=lambda s: f"{s.ambiguity}-team{s.team_defeat}")
@_SETTINGS
@given(theory=theories(), extra=st.lists(st.builds(GLit, st.sampled_from(ATOMS), st.booleans()),
                                         max_size=3, unique=True))
def test_agrees_with_reference(sem: Semantics, theory: Theory, extra: list[GLit]) -> None:
    engine = NativeEngine(theory, sem)
    got = engine.reason(extra).proved
    # call facts (corrections of the baseline) and theory facts (the baseline) agree
    merged = Theory(facts=tuple(dict.fromkeys(theory.facts + tuple(extra))), rules=theory.rules,
                    superiority=theory.superiority, conflicts=theory.conflicts)
    via_theory = NativeEngine(merged, sem).reason([]).proved
    keys = set(all_keys(theory))
    assert {k: v for k, v in via_theory.items() if k in keys} == {
        k: v for k, v in got.items() if k in keys}
    assert engine.reason([]).proved == NativeEngine(theory, sem).reason([]).proved  # no leaks
    got = {k: v for k, v in got.items() if k in keys}  # facts of unknown atoms are extra
    want = reference(theory, extra, team=sem.team_defeat, prop=sem.ambiguity == "propagation")
    assert got == want


ALL_SEMANTICS = [Semantics(a, t, w) for a in ("blocking", "propagation") for t in (True, False)
                 for w in (False, True)]
#: A theory, semantics, atoms to declare as inputs and calls of up to 4 facts each.
_INPUT_CALLS = dict(
    theory=theories(), sem=st.sampled_from(ALL_SEMANTICS),
    inputs=st.lists(st.sampled_from(ATOMS), max_size=3, unique=True),
    calls=st.lists(st.lists(st.builds(GLit, st.sampled_from(ATOMS), st.booleans()), max_size=4),
                   min_size=1, max_size=4))


def _declaring(theory: Theory, inputs: list[str]) -> Theory:
    """``theory`` with those of ``inputs`` that are its atoms declared as inputs."""
    return Theory(theory.facts, theory.rules, theory.superiority, theory.conflicts,
                  tuple(a for a in inputs if a in theory.atoms()))


@_SETTINGS
@given(**_INPUT_CALLS)
def test_declared_inputs_change_nothing(theory: Theory, sem: Semantics, inputs: list[str],
                                        calls: list[list[GLit]]) -> None:
    """Declared inputs let the engine propagate the other literals once, ahead of every call;
    a call naming an undeclared literal takes the general baseline.  The tags are those of the
    same theory without declared inputs, call after call; so are the conclusions that name a
    rule, and each named rule proves its conclusion (where several do, the two engines may
    name different ones: the prefix sees some rules applicable earlier)."""
    declared = NativeEngine(_declaring(theory, inputs), sem)  # an input is an atom of the theory
    plain = NativeEngine(theory, sem)
    by_label = {r.label: r for r in theory.rules}
    for facts in calls:
        got, want = declared.reason(facts), plain.reason(facts)
        proved = dict(got.proved)
        assert proved == dict(want.proved), facts
        rules = dict(got.rules)
        assert set(rules) == set(dict(want.rules)), facts
        for (_tag, k), label in rules.items():
            r = by_label[label]
            modal, lit = split_key(k)
            assert lit in r.head and (r.mode == modal or (modal == "P" and r.mode == "O")), k
            assert all(body_element_holds(b, proved) for b in r.body), (k, label)


@_SETTINGS
@given(**_INPUT_CALLS)
def test_a_call_fact_names_no_rule(theory: Theory, sem: Semantics, inputs: list[str],
                                   calls: list[list[GLit]]) -> None:
    """A call's fact is proved by itself: no rule is named for its +D, nor for its +d where
    the fact proves it (the baseline's own slots named by a rule are cleared per call,
    ``Baselines.named``), with and without declared inputs."""
    for engine in (NativeEngine(theory, sem), NativeEngine(_declaring(theory, inputs), sem)):
        for facts in calls:
            c = engine.reason(facts)
            for f in facts:
                assert c.rule_for(str(f), "+D") is None, (f, facts)
                assert c.rule_for(str(f), "+d") is None, (f, facts)


@_SETTINGS
@given(**_INPUT_CALLS)
def test_a_replayed_fact_correction_is_the_step_by_step_one(
        theory: Theory, sem: Semantics, inputs: list[str], calls: list[list[GLit]]) -> None:
    """``Baselines.make_facts`` replays each fact's kept correction where the call's facts
    touch distinct atoms: the start state (every array and the queue) is the one
    ``Baselines.correct`` makes step by step, and the replay is taken."""
    for th in (theory, _declaring(theory, inputs)):
        bases = NativeEngine(th, sem)._bases
        aid = bases.ix.keyspace.aid()
        for facts in calls:
            ids = [2 * aid[f.atom] + f.neg for f in facts if f.atom in aid]
            first, _ = bases.start_ids(ids)  # keeps the corrections where it can
            steps = _count_steps(bases)
            again, _ = bases.start_ids(ids)
            del bases.correct
            for bl in (bases.baseline, bases.baseline_all):
                if bl is not None:
                    bl.effects.clear()
            fresh, _ = bases.start_ids(ids)
            assert first == again == fresh, facts
            if len(set(ids)) <= 1:  # one fact touches distinct atoms: replayed
                assert not steps, facts


def _count_steps(bases: Baselines) -> list[int]:
    """Make ``bases.correct`` (the step-by-step correction) note each call in the list returned."""
    steps: list[int] = []
    real = bases.correct

    def spy(*a: object) -> None:
        steps.append(1)
        real(*a)  # type: ignore[arg-type]

    bases.correct = spy  # type: ignore[method-assign]
    return steps


def test_the_paper_decisions_replay_their_fact_corrections() -> None:
    """On the paper lawset a decision's facts touch distinct atoms (save a green and a red
    sign together): from the second sight on, each call replays the kept corrections."""
    from ddlc import load_lawset
    from ddlc.resources import data_path

    engine = NativeEngine(load_lawset(data_path("lawsets", "paper.ddl")).theory)
    bases = engine._bases
    facts = [GLit.of(t) for t in ("cube", "start_cell(0)", "goal_cell(6)", "sign(red)",
                                  "in_cell(4)", "occupies(3)", "visited(4)")]
    want = engine.reason(facts)
    steps = _count_steps(bases)
    got = engine.reason(facts)
    assert not steps
    assert dict(got.proved) == dict(want.proved) and dict(got.rules) == dict(want.rules)


@_SETTINGS
@given(theory=theories())
def test_properties(theory: Theory) -> None:
    default = NativeEngine(theory).reason().proved
    for k, tags in default.items():
        assert not {"+d", "-d"} <= tags and not {"+D", "-D"} <= tags, k  # coherence
        if "+D" in tags:
            assert "+d" in tags, k  # +D ⊆ +d
        modal, lit = split_key(k)
        if modal is None and "+d" in tags and "+d" in default.get(key(lit.complement()), ()):
            assert "+D" in tags and "+D" in default[key(lit.complement())], k  # consistency
    wf = NativeEngine(theory, Semantics(well_founded=True)).reason().proved
    for k, tags in default.items():
        assert tags <= wf.get(k, frozenset()), k  # well-founded only adds conclusions
    for k, tags in wf.items():
        assert not {"+d", "-d"} <= tags, k


@_SETTINGS
@given(theory=theories(negated_modal=False))
def test_options_never_prove_more(theory: Theory) -> None:
    """Without negated modal body elements (which turn -d into applicability), no team defeat
    and ambiguity propagation prove no more positive conclusions than the default."""
    default = NativeEngine(theory).reason().proved
    for sem in SEMANTICS[1:]:
        other = NativeEngine(theory, sem).reason().proved
        for k, tags in other.items():
            if "+d" in tags:
                assert "+d" in default.get(k, ()), (sem, k)


# ------------------------------------------------------------------ deontic specifics
def _r(rid, body, head, mode=None, kind=Kind.DEFEASIBLE):
    return GRule(rid, rid, kind, mode, tuple(body), tuple(head))


def test_compensation_chain_needs_violation_at_each_index() -> None:
    a, b, c = GLit("a"), GLit("b"), GLit("c")
    t = Theory(rules=(_r("r", [], [a, b, c], "O"),))
    e = NativeEngine(t)
    none = e.reason([])
    assert none.holds("[O]a") and none.holds("[O]b", "-d") and none.holds("[O]c", "-d")
    va = e.reason([a.complement()])  # a violated: b in force, c not
    assert va.holds("[O]b") and va.holds("[O]c", "-d")
    vab = e.reason([a.complement(), b.complement()])
    assert vab.holds("[O]c")
    assert {(v.literal, v.status) for v in vab.violations()} >= {("a", "pending"), ("b", "pending")}


def test_negated_modal_body_and_strong_permission() -> None:
    a, b = GLit("a"), GLit("b")
    rules = (
        _r("r1", [GBody(a)], [b], "P"),
        _r("r2", [], [b.complement()], "O"),
        _r("r3", [GBody(b.complement(), "O", negated=True)], [GLit("free")], "O"),
    )
    t = Theory(rules=rules, superiority=(("r1", "r2"),))
    e = NativeEngine(t)
    off = e.reason([])
    assert off.holds("[O]~b") and off.holds("[O]free", "-d")
    on = e.reason([a])  # the permission beats the prohibition: ~[O]~b holds
    assert on.holds("[P]b") and on.holds("[O]~b", "-d") and on.holds("[O]free")
    assert on.rule_for("[P]b") == "r1" and on.rule_for("[O]free") == "r3"


def test_declared_conflict_attacks() -> None:
    red, green = GLit("red"), GLit("green")
    rules = (_r("r1", [], [red]), _r("r2", [], [green]))
    t = Theory(rules=rules, conflicts=((red, green),))
    c = NativeEngine(t).reason([])
    assert c.holds("red", "-d") and c.holds("green", "-d")
    c2 = NativeEngine(Theory(rules=rules, conflicts=((red, green),),
                             superiority=(("r1", "r2"),))).reason([])
    assert c2.holds("red") and c2.holds("green", "-d")


def test_strict_rules_definite_and_defeasible() -> None:
    a, b = GLit("a"), GLit("b")
    t = Theory(rules=(_r("s", [GBody(a)], [b], kind=Kind.STRICT), _r("d", [], [b.complement()])))
    c = NativeEngine(t).reason([a])
    assert c.holds("b", "+D") and c.holds("b") and c.holds("~b", "-d")
    assert c.rule_for("b", "+D") == "s"


# ------------------------------------------------------------------ the paper lawset
def test_rules_and_every_key_decided() -> None:
    e = NativeEngine(paper().theory)
    c = e.reason([GLit.of(f) for f in PAPER_BASE + ["sign(white)", "in_cell(0)", "occupies(0)"]])
    assert c.rule_for("[O]in_cell(8)") == "R8"
    assert c.rule_for("[O]~in_cell(4)") in ("R2", "R10")
    assert c.rule_for("cube") is None  # a fact
    keys = all_keys(paper().theory)
    assert set(c.proved) == set(keys)  # no loops in the paper lawset: everything decided
    assert c.to_json()["schema"] == "ddlc.conclusions/1"


def test_reason_calls_are_independent() -> None:
    e = NativeEngine(paper().theory)
    red = e.reason([GLit.of(f) for f in PAPER_BASE + ["sign(red)"]])
    white = e.reason([GLit.of(f) for f in PAPER_BASE + ["sign(white)"]])
    assert red.holds("[O]~moving") and white.holds("[O]~moving", "-d")
    again = e.reason([GLit.of(f) for f in PAPER_BASE + ["sign(red)"]])
    assert again.proved == red.proved


def test_amend_inserts_r11() -> None:
    facts = PAPER_BASE + ["sign(white)", "in_cell(4)", "occupies(4)"]
    r = Reasoner(paper())
    before = r.reason(facts)
    assert "[O]in_start_cell" not in before.proved
    r.amend(ddlc.load_lawset(data_path("lawsets", "paper-r11.ddl")))
    after = r.reason(facts)
    assert after.holds("[O]in_start_cell") and after.rule_for("[O]in_start_cell") == "R11"
    assert after.holds("[O]exit_cell(4)")
    fresh = NativeEngine(paper().theory.merged(
        ddlc.load_lawset(data_path("lawsets", "paper-r11.ddl")).theory)).reason(
        [GLit.of(f) for f in facts])
    assert fresh.proved == after.proved
    # a result taken before the amendment still reads the theory it was computed on
    again = Reasoner(paper()).reason(facts)
    assert dict(before.proved) == dict(again.proved) and dict(before.rules) == dict(again.rules)
    assert before.tags("[O]~in_cell(4)") == again.tags("[O]~in_cell(4)")
    with pytest.raises(ValueError):
        r.amend(ddlc.load_lawset(data_path("lawsets", "paper-r11.ddl")))


def test_long_chain_does_not_recurse() -> None:
    n = 50_000
    c = NativeEngine(fam.chain(n)).reason([])
    assert c.holds(f"a{n}") and c.rule_for(f"a{n}") == f"r{n}"
    ex = c.explain(f"a{n}")  # depth-limited, never a RecursionError
    assert "depth limit" in ex.text()


def test_unknown_fact_is_reported_as_fact() -> None:
    c = NativeEngine(fam.chain(2)).reason([GLit("zzz")])
    assert c.holds("zzz", "+D")


# ------------------------------------------------------------------ explanations
def _green():
    return Reasoner(paper()).reason(PAPER_BASE + ["sign(green)", "in_cell(1)", "occupies(1)"])


def test_explain_proof_tree() -> None:
    ex = _green().explain("[P]in_cell(4)")
    assert ex.status == "proved"
    root = ex.root
    assert root.claim == "+d [P]in_cell(4)"
    kinds = {(n.role, n.claim, n.verdict) for n in root.children}
    assert ("supporter", "R4", "applicable") in kinds
    assert ("attacker", "R2", "beaten") in kinds and ("attacker", "R10", "beaten") in kinds
    r4 = next(n for n in root.children if n.claim == "R4")
    assert r4.text.startswith("R4:") and "green sign" in r4.legal
    # down to facts
    leaf = r4.children[0].children[0]
    assert leaf.claim == "+D sign(green)" and leaf.why == "fact"
    text = ex.text()
    assert "beater R4: applicable" in text and "R4 > R2" in text


def test_explain_why_not() -> None:
    ex = _green().explain("[O]~in_cell(4)")
    assert ex.status == "refuted"
    att = [n for n in ex.root.children if n.role == "attacker"]
    assert att and att[0].claim == "R4" and att[0].verdict == "not beaten"
    c = Reasoner(paper()).reason(PAPER_BASE + ["sign(white)", "in_cell(0)", "occupies(0)"])
    ex2 = c.explain("[O]~moving")
    r9 = ex2.root.children[0]
    assert r9.claim == "R9" and r9.verdict == "discarded" and "~[O]~in_cell(4)" in r9.why
    assert r9.children[0].claim == "+d [O]~in_cell(4)"
    js = json.loads(json.dumps(ex2.to_json()))
    assert js["schema"] == "ddlc.explanation/1" and js["root"]["children"][0]["claim"] == "R9"


def test_explain_undecided_loop() -> None:
    c = Reasoner(fam.circle(3)).reason()
    ex = c.explain("a0")
    assert ex.status == "undecided" and ex.root.children[0].verdict == "open"


# ------------------------------------------------------------------ CLI
runner = CliRunner()
PAPER = str(data_path("lawsets", "paper.ddl"))


def _facts_args(facts: list[str]) -> list[str]:
    out = []
    for f in facts:
        out += ["--fact", f]
    return out


def test_cli_reason_text_and_json(tmp_path) -> None:
    args = ["reason", PAPER, *_facts_args(PAPER_BASE + ["sign(red)", "in_cell(3)", "occupies(3)"])]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    assert "+d [O]~moving" in lines and "-d [O]in_cell(8)" not in lines  # proved only
    lines = runner.invoke(app, [*args, "--all"]).output.splitlines()
    assert "+d [O]~moving" in lines and "-d [O]in_cell(8)" in lines
    res = runner.invoke(app, [*args, "--json"])
    js = json.loads(res.output)
    assert js["schema"] == "ddlc.conclusions/1"
    assert {"tag": "+d", "literal": "[O]~moving", "rule": "R9"} in js["conclusions"]


def test_cli_facts_file_and_errors(tmp_path) -> None:
    good = tmp_path / "facts.txt"
    good.write_text("# situation\n>> cube\nsign(green).\n\n in_cell(1)  # probe\n")
    res = runner.invoke(app, ["reason", PAPER, "--facts", str(good)])
    assert res.exit_code == 0 and "+d [P]in_cell(4)" in res.output.splitlines()
    bad = tmp_path / "bad.txt"
    bad.write_text("cube\nsign(green\n")
    from ddlc.errors import DdlcError
    from ddlc.lang.facts import read_facts_file

    with pytest.raises(DdlcError) as err:
        read_facts_file(bad)
    assert str(err.value).startswith(f"{bad}:2:") and "ground literal" in str(err.value)


def test_cli_explain_and_options() -> None:
    args = ["explain", PAPER, "[O]~in_cell(4)", *_facts_args(["cube", "sign(green)"])]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert res.output.startswith("-d [O]~in_cell(4)") and "attacker R4: not beaten" in res.output
    res = runner.invoke(app, [*args, "--json"])
    assert json.loads(res.output)["status"] == "refuted"
    res = runner.invoke(app, ["reason", PAPER, "--undecided", "--well-founded",
                              "--no-team-defeat", "--ambiguity", "propagation", "-f", "cube"])
    assert res.exit_code == 0 and "+d [O]~off_grid" in res.output


def test_well_founded_counts_attackers_and_definite_opponents() -> None:
    # q's only way past the attacker s is t, whose body needs q (through x): every derivation
    # of q loops, so with well-founded q and x are refuted; without it they stay undecided
    rules = (_r("r", [], [GLit("q")]), _r("s", [], [GLit("q").complement()]),
             _r("t", [GBody(GLit("x"))], [GLit("q")]), _r("u", [GBody(GLit("q"))], [GLit("x")]))
    th = Theory(rules=rules, superiority=(("t", "s"),))
    plain = NativeEngine(th).reason([])
    assert "q" not in plain.proved or not plain.proved["q"] & {"+d", "-d"}
    wf = NativeEngine(th, Semantics(well_founded=True)).reason([])
    assert wf.holds("q", "-d") and wf.holds("x", "-d")
    # +d a only via +D a, which loops through [P]b, [O]b at index 2 and +d a; r1 is blocked
    # outright by +D ~a, so a, [O]b and [P]b are unfounded
    a, b = GLit("a"), GLit("b")
    th2 = Theory(rules=(_r("r0", [], [a.complement()], kind=Kind.STRICT), _r("r1", [], [a]),
                        _r("r2", [], [a.complement(), b], "O"),
                        _r("r3", [GBody(b, "P")], [a], kind=Kind.STRICT)))
    w2 = NativeEngine(th2, Semantics(well_founded=True)).reason([])
    assert w2.tags("a") == {"-D", "-d"} and w2.holds("[O]b", "-d") and w2.holds("[P]b", "-d")
    assert "a" not in NativeEngine(th2).reason([]).proved


def test_explain_without_team_defeat_names_the_single_winner() -> None:
    def r(i, h):
        return _r(i, [], [GLit.of(h)])

    t = Theory(rules=(r("r1", "p"), r("r2", "p"), r("s1", "~p"), r("s2", "~p")),
               superiority=(("r1", "s1"), ("r1", "s2"), ("r2", "s1")))
    ex = Reasoner(t, team_defeat=False).reason().explain("p")
    assert ex.status == "proved" and ex.root.children[0].claim == "r1"
    assert all(n.why == "by r1" for n in ex.root.children if n.role == "attacker")


def test_lazy_result_reads_like_the_dict_it_replaces() -> None:
    # lookups read the slot arrays; iteration, ==, len, pickling give the plain dict
    import pickle

    c = Reasoner(paper()).reason(PAPER_BASE + ["sign(green)", "in_cell(1)", "occupies(1)"])
    plain = dict(c.proved.items())
    assert c.proved == plain and plain == c.proved and len(c.proved) == len(plain)
    for k, tags in plain.items():
        assert c.proved[k] == tags and c.proved.get(k) == tags and k in c.proved
    assert c.proved.get("[O]nowhere") is None and "nowhere" not in c.proved
    rules = dict(c.rules.items())
    assert all(c.rules.get(k) == v for k, v in rules.items()) and ("+d", "nowhere") not in c.rules
    assert pickle.loads(pickle.dumps(c.proved)) == plain


# ------------------------------------------------------------------ the bulk helpers (issue 25)
@_SETTINGS
@given(theory=theories(), sem=st.sampled_from(ALL_SEMANTICS),
       facts=st.lists(st.builds(GLit, st.sampled_from(ATOMS), st.booleans()), max_size=4))
def test_bulk_helpers_in_numpy_build_the_same_engine(theory: Theory, sem: Semantics,
                                                     facts: list[GLit]) -> None:
    """The array helpers hand inputs of BULK elements or more to numpy: forced on every input,
    the index arrays and every result are those of the plain-Python helpers."""
    from ddlc.reason.native import slots

    def build(bulk: int) -> tuple[dict, dict, dict]:
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(slots, "BULK", bulk)
            e = NativeEngine(theory, sem)
            c = e.reason(facts)
        ix = {k: v for k, v in vars(e._ix).items() if k not in ("theory", "keyspace")}
        return ix, dict(c.proved), dict(c.rules)

    assert build(0) == build(1 << 62)


def test_bulk_helpers_match_their_definitions() -> None:
    """counts / offsets / expand / group / marked against their definitions, on both sides of
    BULK."""
    import random
    from array import array
    from collections import Counter
    from itertools import accumulate

    from ddlc.reason.native import slots

    rng = random.Random(3)
    for n in (0, 7, slots.BULK + 17):
        keys = array("i", (rng.randrange(-1, n) for _ in range(n)))
        vals = array("i", (rng.randrange(100) for _ in range(n)))
        cnt = slots.counts(keys, n)
        c = Counter(k for k in keys if k >= 0)
        assert list(cnt) == [c[i] for i in range(n)]
        assert list(slots.offsets(cnt)) == [0, *accumulate(cnt)]
        assert list(slots.expand(cnt)) == [i for i in range(n) for _ in range(cnt[i])]
        pos = array("i", (k for k in keys if k >= 0))
        off, data = slots.group(pos, vals[:len(pos)], n)
        order = sorted(range(len(pos)), key=pos.__getitem__)
        assert list(data) == [vals[j] for j in order] and list(off) == list(slots.offsets(cnt))
        assert slots.marked(pos, n) == bytearray(1 if c[i] else 0 for i in range(n))


def test_a_theory_fact_over_a_declared_input_names_no_rule() -> None:
    """Found by test_declared_inputs_change_nothing: ``a`` is a fact and a declared input, and a
    strict rule proves it once the other literals are propagated ahead of the calls; the
    conclusion is the fact's (no rule), as without declared inputs."""
    a, d = GLit("a"), GLit("d")
    rules = (GRule("r0", "r0", Kind.DEFEASIBLE, None, (), (a,)),
             GRule("r1", "r1", Kind.STRICT, None, (GBody(d, "O", True),), (a,)),
             GRule("r4", "r4", Kind.DEFEASIBLE, "O", (GBody(GLit("b")),), (d,)))
    for inputs in ((), ("a",)):
        c = NativeEngine(Theory((a,), rules, (), (), inputs)).reason([])
        assert c.tags("a") == {"+D", "+d"} and dict(c.rules) == {}, inputs


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(theory=theories(max_rules=12), well_founded=st.booleans(),
       inputs=st.lists(st.sampled_from(ATOMS), min_size=2, max_size=3, unique=True),
       data=st.data())
def test_a_sealed_cascade_replays_what_it_would_run(
        theory: Theory, well_founded: bool, inputs: list[str], data: st.DataObject) -> None:
    """A baseline with declared inputs replays the cascade of a queued event it has sealed
    (``Baselines.macros``) where the event's gates hold: every call (facts over the declared
    inputs: that baseline's) ends in the state (every array) that running each queued event
    gives."""
    th = _declaring(theory, inputs)
    sem = Semantics(well_founded=well_founded)
    fast, slow = NativeEngine(th, sem), NativeEngine(th, sem)
    bl = slow._bases.baseline
    bl.queue = list(bl.state.stack)  # every queued event runs
    lit = st.builds(GLit, st.sampled_from(th.inputs or ATOMS), st.booleans())
    for facts in data.draw(st.lists(st.lists(lit, max_size=4), min_size=1, max_size=6)):
        assert fast._run(facts)[0] == slow._run(facts)[0], facts


def test_the_paper_decisions_replay_sealed_cascades() -> None:
    """On the paper lawset the baseline seals the cascades of most queued events (a goal cell
    not the call's discards its R8 instance), and a decision replays them, four at a time."""
    from ddlc.reason.native import fixpoint

    engine = NativeEngine(paper().theory)
    queue = engine._bases.baseline.queue
    assert sum(m.__class__ is not int for m in queue) >= 9
    s, dep, _ = engine._bases.start_state([GLit.of(t) for t in (
        "cube", "start_cell(0)", "goal_cell(6)", "sign(yellow)", "in_cell(0)", "occupies(1)")])
    # a run of macros over disjoint cells is one (Baselines.tail): its members in its first place
    roots = {r for m in s.tail if m.__class__ is not int
             for r in ((m[0],) if m[0].__class__ is int else (k[0] for k in m[0]))}
    assert any(m.__class__ is not int and m[0].__class__ is not int for m in s.tail)
    s.stack = _Pushes(s.stack)
    fixpoint.run(engine._ix, s, (), dep)
    assert len(roots - set(s.stack.log)) >= 7  # 7 goal cells at least
    # every decision, gates held or not (a red sign discards every R8 instance before the
    # queue's turn), ends in the state running each queued event gives
    plain = NativeEngine(paper().theory)
    bl = plain._bases.baseline
    bl.queue = list(bl.state.stack)
    for sign in ("white", "yellow", "green", "red"):
        for cell in (0, 3, 4):
            for visited in ([], ["visited(4)"]):
                for goal in range(9):
                    facts = [GLit.of(t) for t in ("cube", "start_cell(0)", f"goal_cell({goal})",
                             f"sign({sign})", f"in_cell({cell})", f"occupies({cell})", *visited)]
                    assert engine._run(facts)[0] == plain._run(facts)[0], facts


class _Pushes(list):
    """A worklist that notes every event pushed on it."""

    def __init__(self, events: list[int]) -> None:
        super().__init__(events)
        self.log: list[int] = []

    def append(self, ev: int) -> None:
        self.log.append(ev)
        super().append(ev)
