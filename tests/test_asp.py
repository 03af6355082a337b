"""Unit tests of the clingo engine (ddlc/reason/asp.py + ddl.lp) on small hand theories."""

from __future__ import annotations

import pytest

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason import Reasoner
from ddlc.reason import families as F
from ddlc.reason.asp import ClingoEngine
from ddlc.reason.conclusions import Semantics

BLOCK = Semantics()
PROP = Semantics(ambiguity="propagation")
NOTEAM = Semantics(team_defeat=False)
WF = Semantics(well_founded=True)


def body(text: str) -> GBody:
    """``a``, ``~a``, ``[O]a``, ``~[P]~a`` -> GBody."""
    neg = False
    if text.startswith("~["):
        neg, text = True, text[1:]
    if text.startswith("["):
        return GBody(GLit.of(text[3:]), text[1], neg)
    return GBody(GLit.of(text))


def rule(rid: str, bodies: str, head: str, kind: str = "=>", mode: str | None = None) -> GRule:
    k = {"->": Kind.STRICT, "=>": Kind.DEFEASIBLE, "~>": Kind.DEFEATER}[kind]
    b = tuple(body(x.strip()) for x in bodies.split(",") if x.strip())
    h = tuple(GLit.of(x.strip()) for x in head.split("(x)"))
    return GRule(rid, rid, k, mode, b, h)


def tags(theory: Theory, sem: Semantics = BLOCK, facts: tuple[str, ...] = ()) -> dict[str, set]:
    c = ClingoEngine(theory, sem).reason([GLit.of(f) for f in facts])
    return {k: set(v) for k, v in c.proved.items()}


# -- factual layer ---------------------------------------------------------------------------
def test_chain_defeasible_and_strict() -> None:
    t = tags(F.chain(5))
    assert all("+d" in t[f"a{i}"] for i in range(6))
    assert "+D" in t["a0"] and all("-D" in t[f"a{i}"] for i in range(1, 6))
    assert all("-d" in t[f"~a{i}"] for i in range(6))
    s = tags(F.chain(5, strict=True))
    assert all({"+D", "+d"} <= s[f"a{i}"] for i in range(6))


def test_circle_undecided_unless_well_founded() -> None:
    t = tags(F.circle(4))
    for i in range(4):
        assert t[f"a{i}"] == {"-D"}  # neither +d nor -d
        assert "-d" in t[f"~a{i}"]
    w = tags(F.circle(4), WF)
    assert all("-d" in w[f"a{i}"] for i in range(4))


def test_levels_priorities() -> None:
    n = 3
    t = tags(F.levels(n))
    for j in range(n + 1):
        assert "+d" in t[f"a{2 * j}"] and "-d" in t[f"~a{2 * j}"]
        assert "+d" in t[f"~a{2 * j + 1}"] and "-d" in t[f"a{2 * j + 1}"]


def test_levels_minus_separates_blocking_from_propagation() -> None:
    n = 3
    b = tags(F.levels(n, priorities=False), BLOCK)
    p = tags(F.levels(n, priorities=False), PROP)
    assert all("+d" in b[f"a{2 * j}"] for j in range(n + 2))
    assert "+d" in p[f"a{2 * n + 2}"]
    assert "-d" in p["a0"]
    assert not any("+d" in p[f"a{2 * j}"] for j in range(n + 1))


@pytest.mark.parametrize("sem", [BLOCK, NOTEAM])
def test_teams(sem: Semantics) -> None:
    t = tags(F.teams(2), sem)
    pos = [k for k in t if not k.startswith(("~", "["))]
    assert pos
    if sem.team_defeat:
        assert all("+d" in t[k] and "-d" in t["~" + k] for k in pos)
    else:
        assert all("-d" in t[k] and "-d" in t["~" + k] for k in pos)


def test_defeater_blocks_but_proves_nothing() -> None:
    th = Theory(rules=(rule("r1", "", "a"), rule("d1", "", "~a", "~>")))
    t = tags(th)
    assert "-d" in t["a"] and "-d" in t["~a"]
    th2 = Theory(rules=th.rules, superiority=(("r1", "d1"),))
    assert "+d" in tags(th2)["a"]


def test_declared_conflict_opposes() -> None:
    rules = (rule("r1", "", "sign(green)"), rule("r2", "", "sign(red)"))
    conflict = ((GLit("sign(green)"), GLit("sign(red)")),)
    t = tags(Theory(rules=rules, conflicts=conflict))
    assert "-d" in t["sign(green)"] and "-d" in t["sign(red)"]
    t = tags(Theory(rules=rules, conflicts=conflict, superiority=(("r2", "r1"),)))
    assert "+d" in t["sign(red)"] and "-d" in t["sign(green)"]
    # a strict opponent blocks outright
    t = tags(Theory(rules=rules, conflicts=conflict, facts=(GLit("sign(red)"),)))
    assert "-d" in t["sign(green)"]


def test_no_team_defeat_needs_one_winner() -> None:
    # r1 beats s1 only, r2 beats s2 only: a team wins, no single rule does
    th = Theory(
        rules=(rule("r1", "", "p"), rule("r2", "", "p"), rule("s1", "", "~p"), rule("s2", "", "~p")),
        superiority=(("r1", "s1"), ("r2", "s2")),
    )
    assert "+d" in tags(th, BLOCK)["p"]
    assert "-d" in tags(th, NOTEAM)["p"]
    th = Theory(rules=th.rules, superiority=(("r1", "s1"), ("r1", "s2")))
    assert "+d" in tags(th, NOTEAM)["p"]


def test_self_support_loop_well_founded() -> None:
    th = Theory(rules=(rule("r1", "a", "a"), rule("r2", "a", "b", "->"), rule("r3", "c", "c", "->")))
    t = tags(th)
    assert "+d" not in t["a"] and "-d" not in t["a"]
    assert "-D" in t["b"] and "+d" not in t["b"] and "-d" not in t["b"]
    assert "c" not in t  # a strict loop: not even -D
    w = tags(th, WF)
    assert "-d" in w["a"] and "-d" in w["b"] and {"-D", "-d"} <= w["c"]


def test_well_founded_loop_through_a_beater() -> None:
    # q's only way past s is t, whose body x needs q: every derivation of q loops
    th = Theory(
        rules=(rule("r", "", "q"), rule("s", "", "~q"), rule("t", "x", "q"), rule("u", "q", "x")),
        superiority=(("t", "s"),),
    )
    assert "-d" not in tags(th)["q"]
    w = tags(th, WF)
    assert "-d" in w["q"] and "-d" in w["x"]


def test_well_founded_keeps_genuine_undecided() -> None:
    # p's proof needs its own refutation: not a loop of support, stays undecided
    th = Theory(rules=(rule("r1", "", "p"), rule("r2", "p", "~p")))
    w = tags(th, WF)
    assert "+d" not in w["p"] and "-d" not in w["p"]


# -- deontic layer ---------------------------------------------------------------------------
def test_compensation_chain_index_needs_violation() -> None:
    th = Theory(rules=(rule("r", "", "a (x) b (x) c", mode="O"),))
    t = tags(th)
    assert "+d" in t["[O]a"] and "-d" in t["[O]b"] and "-d" in t["[O]c"]
    t = tags(th, facts=("~a",))
    assert "+d" in t["[O]a"] and "+d" in t["[O]b"] and "-d" in t["[O]c"]
    t = tags(th, facts=("~a", "~b"))
    assert "+d" in t["[O]c"]
    t = tags(th, facts=("a",))  # fulfilled: no compensation in force
    assert "-d" in t["[O]b"]


def test_obligation_versus_permission() -> None:
    rules = (rule("r1", "", "~a", mode="O"), rule("r2", "", "a", mode="P"))
    t = tags(Theory(rules=rules))
    assert "-d" in t["[O]~a"] and "-d" in t["[P]a"]
    t = tags(Theory(rules=rules, superiority=(("r2", "r1"),)))
    assert "+d" in t["[P]a"] and "-d" in t["[O]~a"]
    t = tags(Theory(rules=rules, superiority=(("r1", "r2"),)))
    assert "+d" in t["[O]~a"] and "+d" in t["[P]~a"] and "-d" in t["[P]a"]


def test_permissions_never_attack_permissions() -> None:
    t = tags(Theory(rules=(rule("r1", "", "a", mode="P"), rule("r2", "", "~a", mode="P"))))
    assert "+d" in t["[P]a"] and "+d" in t["[P]~a"]


def test_negated_modal_body() -> None:
    base = (rule("r1", "~[O]x", "y"), rule("r2", "~[P]z", "w"))
    t = tags(Theory(rules=base))
    assert "+d" in t["y"] and "+d" in t["w"]
    t = tags(Theory(rules=base + (rule("o", "", "x", mode="O"), rule("p", "", "z", mode="P"))))
    assert "-d" in t["y"] and "-d" in t["w"]


def test_modal_body_literal() -> None:
    th = Theory(rules=(rule("o", "c", "x", mode="O"), rule("r", "[O]x", "y")))
    assert "-d" in tags(th)["y"]
    assert "+d" in tags(th, facts=("c",))["y"]


@pytest.mark.parametrize("sem", [BLOCK, PROP, NOTEAM, WF])
def test_obligations_with_every_option(sem: Semantics) -> None:
    th = Theory(rules=(rule("r1", "", "~a", mode="O"), rule("r2", "b", "a", mode="O")),
                superiority=(("r2", "r1"),))
    assert "+d" in tags(th, sem)["[O]~a"]
    t = tags(th, sem, facts=("b",))
    assert "+d" in t["[O]a"] and "-d" in t["[O]~a"]


# -- multi-shot ------------------------------------------------------------------------------
def test_many_decisions_on_one_engine_match_fresh_engines() -> None:
    th = Theory(
        rules=(
            rule("r1", "a", "p"), rule("r2", "b", "~p"), rule("r3", "p", "q", mode="O"),
            rule("r4", "~[O]q", "z"), rule("r5", "c", "~q", mode="P"),
        ),
        superiority=(("r2", "r1"), ("r5", "r3")),
    )
    live = ClingoEngine(th, BLOCK)
    seqs = [("a",), ("a", "b"), (), ("a", "c"), ("b",), ("a",), ("~a", "c"), ("a", "b", "c")] * 3
    for facts in seqs:
        lits = [GLit.of(f) for f in facts]
        assert live.reason(lits).proved == ClingoEngine(th, BLOCK).reason(lits).proved, facts


def test_amend_adds_rules_without_regrounding_the_theory() -> None:
    th = Theory(rules=(rule("r1", "a", "p"),))
    extra = Theory(rules=(rule("r2", "b", "~p"), rule("r3", "", "n", mode="O")),
                   superiority=(("r2", "r1"),))
    eng = ClingoEngine(th, BLOCK)
    assert "+d" in eng.reason([GLit("a"), GLit("b")]).proved["p"]
    eng.amend(extra)
    c = eng.reason([GLit("a"), GLit("b")])
    fresh = ClingoEngine(th.merged(extra), BLOCK).reason([GLit("a"), GLit("b")])
    assert c.proved == fresh.proved
    assert "-d" in c.proved["p"] and "+d" in c.proved["~p"] and "+d" in c.proved["[O]n"]
    assert "+d" in eng.reason([GLit("a")]).proved["p"]
    # a second amendment that refers back to an old rule
    eng.amend(Theory(rules=(rule("r4", "a", "p"),), superiority=(("r4", "r2"),)))
    assert "+d" in eng.reason([GLit("a"), GLit("b")]).proved["p"]
    assert {r.id for r in eng.theory.rules} == {"r1", "r2", "r3", "r4"}


def test_amend_well_founded() -> None:
    eng = ClingoEngine(Theory(rules=(rule("r1", "a", "a"),)), WF)
    assert "-d" in eng.reason([]).proved["a"]
    eng.amend(Theory(rules=(rule("r2", "", "a"),)))
    assert "+d" in eng.reason([]).proved["a"]


def test_facts_over_new_atoms() -> None:
    c = ClingoEngine(Theory(rules=(rule("r1", "a", "p"),)), BLOCK).reason([GLit("zz"), GLit("a")])
    assert c.proved["zz"] == {"+D", "+d"}
    assert "+d" in c.proved["p"]


def test_rules_name_the_proving_rule() -> None:
    th = Theory(rules=(rule("s1", "a", "b", "->"), rule("r1", "b", "[O]c".replace("[O]", ""), mode="O"),
                       rule("r2", "", "x")), facts=(GLit("a"),))
    c = ClingoEngine(th, BLOCK).reason([])
    assert c.rule_for("b", "+D") == "s1" and c.rule_for("b") == "s1"
    assert c.rule_for("[O]c") == "r1" and c.rule_for("x") == "r2"
    assert c.rule_for("a") is None  # a fact


@pytest.mark.parametrize("sem", [BLOCK, NOTEAM, PROP, WF])
def test_rules_are_read_from_the_final_tags(sem: Semantics) -> None:
    """The rule behind a + tag: the lowest-numbered applicable one (without team defeat, the
    lowest-numbered winner), at its chain index; [P] from [O]; none for a fact."""
    th = Theory(rules=(rule("r1", "", "a (x) b", mode="O"), rule("r2", "", "~a"),
                       rule("r3", "c", "x"), rule("r4", "", "x"), rule("r5", "", "x"),
                       rule("s1", "c", "d", "->"), rule("r6", "[O]b", "y"),
                       rule("r7", "", "~x", "~>")),
                superiority=(("r4", "r7"), ("r5", "r7")), facts=(GLit("c"),))
    c = ClingoEngine(th, sem).reason([GLit("e")])
    assert c.rule_for("[O]a") == "r1" and c.rule_for("[O]b") == "r1"
    assert c.rule_for("[P]b") == "r1" and c.rule_for("~a") == "r2"
    assert c.rule_for("x") == ("r3" if sem.team_defeat else "r4")  # no team: must beat r7
    assert c.rule_for("d", "+D") == "s1" and c.rule_for("d") == "s1" and c.rule_for("y") == "r6"
    assert c.rule_for("c") is None and c.rule_for("c", "+D") is None and c.rule_for("e") is None
    assert c.rule_for("~x") is None and c.rule_for("x", "-d") is None
    assert dict(c.rules) == {k: c.rules[k] for k in c.rules}
    assert set(c.rules) == {(t, k) for k, tags in c.proved.items() for t in ("+D", "+d")
                            if t in tags and k not in ("c", "e")}


def test_explanations_work_on_clingo_conclusions() -> None:
    th = Theory(rules=(rule("r1", "a", "p"), rule("r2", "b", "~p")), superiority=(("r2", "r1"),))
    c = ClingoEngine(th, BLOCK).reason([GLit("a"), GLit("b")])
    text = c.explain("~p").text()
    assert "r2" in text


def test_unknown_superiority_is_rejected() -> None:
    with pytest.raises(ValueError, match="unknown rule"):
        ClingoEngine(Theory(rules=(rule("r1", "", "a"),), superiority=(("r1", "nope"),)), BLOCK)


# -- the paper's lawset (section 4 of ddl-semantics.md) through the facade ------------------------
BASE = ("cube", "yellow_cell(3)", "yellow_cell(5)", "goal_cell(8)", "start_cell(0)")
SCENARIOS = [
    (("sign(white)", "in_cell(0)", "occupies(0)"),
     ["+d [O]~in_cell(4)", "+d [O]in_cell(8)", "+d [O]~off_grid", "-d [O]~moving", "-d [O]exit_cell(4)"]),
    (("sign(yellow)", "in_cell(0)", "occupies(0)"), ["+d [O]in_yellow_cell", "+d [O]~in_cell(4)"]),
    (("sign(yellow)", "in_cell(3)", "occupies(3)"),
     ["+d in_yellow_cell", "+d sign(green)", "-d sign(red)"]),
    (("sign(yellow)", "in_cell(3)", "occupies(3)", "visited(4)"), ["+d sign(red)", "-d sign(green)"]),
    (("sign(green)", "in_cell(1)", "occupies(1)"),
     ["+d [P]in_cell(4)", "-d [O]~in_cell(4)", "-d [O]~moving", "+d [O]in_cell(8)"]),
    (("sign(red)", "in_cell(3)", "occupies(3)"),
     ["+d [O]~moving", "-d [O]in_cell(8)", "-d [O]in_cell(4)", "-d [O]~in_cell(4)"]),
    (("sign(white)", "in_cell(4)", "occupies(4)"), ["+d [O]~in_cell(4)", "+d [O]exit_cell(4)"]),
    (("sign(green)", "in_cell(4)", "occupies(4)"),
     ["+d [P]in_cell(4)", "-d [O]exit_cell(4)", "-d [O]~moving"]),
]


@pytest.fixture(scope="module")
def paper():
    ddlc = pytest.importorskip("ddlc")
    from ddlc.resources import data_path

    return ddlc.load_lawset(data_path("lawsets", "paper.ddl"))


def test_paper_scenarios_on_one_live_reasoner(paper) -> None:
    r = Reasoner(paper, engine="clingo")
    for extra, expected in SCENARIOS * 2:
        c = r.reason(BASE + extra)
        for line in expected:
            tag, lit = line.split(" ", 1)
            assert c.holds(lit, tag), (extra, line, sorted(c.tags(lit)))
    assert not r.reason(BASE + SCENARIOS[1][0]).holds("sign(green)")


def test_paper_r11_inserted_at_run_time(paper) -> None:
    import ddlc
    from ddlc.resources import data_path

    r = Reasoner(paper, engine="clingo")
    facts = BASE + ("sign(white)", "in_cell(4)", "occupies(4)")
    assert not r.reason(facts).holds("[O]in_start_cell")
    r.amend(ddlc.load_lawset(data_path("lawsets", "paper-r11.ddl")))
    c = r.reason(facts)
    assert c.holds("[O]in_start_cell") and c.holds("[O]exit_cell(4)")
    assert c.rule_for("[O]in_start_cell") == "R11"
