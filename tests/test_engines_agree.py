"""The native and clingo engines agree, and both keep the properties of ddl-semantics.md §2.

Random ground theories come from :mod:`strategies` (rules of every kind and mode, ⊗ chains,
modal and negated modal bodies, acyclic superiority, conflicts, facts); each is reasoned over
with three fact sets on one live engine per engine, under one of the eight option
combinations drawn with it.  Hypothesis runs derandomized, so CI sees the same 2,080 distinct
theories (about 260 per option) every time.

To keep this cheap, the theories come in batches of 16 over disjoint atoms
(:class:`strategies.Batch`): one engine of each kind (one clingo grounding) reasons over the
16 at once.  Conclusions are local to the atoms a rule graph connects, so the batch's
conclusions are the union of its parts'; :func:`test_a_batch_is_the_union_of_its_parts`
checks that on the native engine and the naive reference of test_native.py.
"""

from __future__ import annotations

from itertools import product

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import Batch, Profile, batches
from test_native import reference

from ddlc.lang.theory import GLit, Theory
from ddlc.reason.asp import ClingoEngine
from ddlc.reason.conclusions import Semantics, all_keys, key
from ddlc.reason.native import NativeEngine

OPTIONS = [Semantics(a, t, w) for a, t, w in product(("blocking", "propagation"), (True, False),
                                                     (False, True))]
N_THEORIES = 2080
BATCH = 16  # theories per engine (see the module docstring)

FAST = settings(
    max_examples=N_THEORIES // BATCH,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def check_properties(th: Theory, proved: dict[str, frozenset[str]], who: str) -> None:
    """Coherence, consistency, +D ⊆ +d, and no obligation of both q and ~q."""
    for k, tags in proved.items():
        for t in ("D", "d"):
            assert not ({f"+{t}", f"-{t}"} <= tags), f"{who}: incoherent {t} {k}: {sorted(tags)}"
        if "+D" in tags:
            assert "+d" in tags, f"{who}: +D without +d for {k}"
    for atom in th.atoms():
        q = GLit(atom)
        for m in th.opponents(q):
            pq, pm = proved.get(key(q), frozenset()), proved.get(key(m), frozenset())
            if "+d" in pq and "+d" in pm:
                assert "+D" in pq and "+D" in pm, f"{who}: inconsistent +d {q} and +d {m}"
            oq, om = proved.get(key(q, "O"), frozenset()), proved.get(key(m, "O"), frozenset())
            assert not ("+d" in oq and "+d" in om), f"{who}: +d [O]{q} and +d [O]{m}"


def _diff(a: dict, b: dict) -> dict:
    return {k: (sorted(a.get(k, ())), sorted(b.get(k, ()))) for k in set(a) | set(b)
            if a.get(k) != b.get(k)}


def _diff_by_part(batch: Batch, a: dict, b: dict) -> str:
    """The first differing part of a batch: its theory and the differing keys."""
    d = _diff(a, b)
    k = min(batch.part_of(x) for x in d)
    th = batch.parts[k][0]
    mine = {x: v for x, v in d.items() if batch.part_of(x) == k}
    return (f"part {k} (prefix {Batch.tag(k)}): rules {[str(r) for r in th.rules]}, "
            f"superiority {th.superiority}, conflicts {th.conflicts}, facts {th.facts}: {mine}")


@pytest.mark.slow
@FAST
@given(sem=st.sampled_from(OPTIONS), batch=batches(size=BATCH))
def test_engines_agree_and_keep_properties(sem: Semantics, batch: Batch) -> None:
    th = batch.theory
    asp, nat = ClingoEngine(th, sem), NativeEngine(th, sem)
    for i, facts in enumerate(batch.decisions):
        a, n = asp.reason(facts).proved, nat.reason(facts).proved
        check_properties(th, a, "clingo")
        check_properties(th, n, "native")
        assert a == n, f"decision {i}: (clingo, native) differ on {_diff_by_part(batch, a, n)}"


@settings(FAST, max_examples=12)
@given(sem=st.sampled_from(OPTIONS), batch=batches(size=8))
def test_a_batch_is_the_union_of_its_parts(sem: Semantics, batch: Batch) -> None:
    # what makes batching sound: each part reasoned alone gives the batch's conclusions on
    # that part's (renamed) atoms, on the native engine and on the naive reference
    whole = NativeEngine(batch.theory, sem)
    alone = [NativeEngine(th, sem) for th, _ in batch.parts]
    for i, facts in enumerate(batch.decisions):
        got = whole.reason(facts).proved
        want: dict[str, frozenset[str]] = {}
        for k, (_, ds) in enumerate(batch.parts):
            tag = Batch.tag(k)
            for x, tags in alone[k].reason(ds[i]).proved.items():
                pre, _, lit = x.rpartition("]")
                neg = lit.startswith("~")
                want[(pre + "]" if pre else "") + ("~" if neg else "") + tag + lit.lstrip("~")] = tags
        assert got == want, _diff(got, want)
        if not sem.well_founded:
            ref = reference(batch.theory, facts, team=sem.team_defeat,
                            prop=sem.ambiguity == "propagation")
            keys = set(all_keys(batch.theory))
            assert {k: v for k, v in got.items() if k in keys} == {k: v for k, v in ref.items() if v}


def _plus(proved: dict[str, frozenset[str]]) -> set[tuple[str, str]]:
    return {(k, t) for k, tags in proved.items() for t in tags if t.startswith("+")}


MONO = settings(FAST, max_examples=120 // 8)  # 120 theories, in batches of 8


@pytest.mark.parametrize("engine", [NativeEngine, ClingoEngine], ids=["native", "clingo"])
@MONO
@given(batch=batches(Profile(flat=True), size=8))
def test_no_team_defeat_never_proves_more(engine: type, batch: Batch) -> None:
    # On flat theories (bodies over inputs only).  In general it fails: without team defeat a
    # literal can lose (-d p) and so discard an attacker of another literal (p => ~q), which
    # then becomes provable; see test_no_team_defeat_is_not_monotone_in_general.
    th, decisions = batch.theory, batch.decisions
    for wf in (False, True):
        team, solo = engine(th, Semantics(well_founded=wf)), engine(
            th, Semantics(team_defeat=False, well_founded=wf))
        for facts in decisions:
            assert _plus(solo.reason(facts).proved) <= _plus(team.reason(facts).proved)


@pytest.mark.parametrize("engine", [NativeEngine, ClingoEngine], ids=["native", "clingo"])
@MONO
@given(batch=batches(Profile(negated_modal=False), size=8))
def test_propagation_never_proves_more(engine: type, batch: Batch) -> None:
    # Without negated modal bodies: ~[O]a is proved by -d [O]a, and propagation proves more -.
    th, decisions = batch.theory, batch.decisions
    for team in (True, False):
        blocking = engine(th, Semantics(team_defeat=team))
        prop = engine(th, Semantics("propagation", team_defeat=team))
        for facts in decisions:
            assert _plus(prop.reason(facts).proved) <= _plus(blocking.reason(facts).proved)


@pytest.mark.parametrize("engine", [NativeEngine, ClingoEngine], ids=["native", "clingo"])
def test_no_team_defeat_is_not_monotone_in_general(engine: type) -> None:
    from test_asp import rule

    th = Theory(
        rules=(rule("r1", "", "p"), rule("r2", "", "p"), rule("s1", "", "~p"), rule("s2", "", "~p"),
               rule("t", "", "q"), rule("u", "p", "~q")),
        superiority=(("r1", "s1"), ("r2", "s2")),
    )
    team = engine(th, Semantics()).reason([]).proved
    solo = engine(th, Semantics(team_defeat=False)).reason([]).proved
    assert "+d" in team["p"] and "-d" in team["q"]
    assert "-d" in solo["p"] and "+d" in solo["q"]


# Two shrunk divergences of the random run (fixed in native 41a5198): an unfounded set must
# take attackers and +D opponents into account, not only whether some rule has a founded body.
def test_well_founded_loop_through_a_beater_agrees() -> None:
    # q's only way past s is t, whose body needs q: every derivation of q loops
    from test_asp import rule

    th = Theory(
        rules=(rule("r", "", "q"), rule("s", "", "~q"), rule("t", "x", "q"), rule("u", "q", "x")),
        superiority=(("t", "s"),),
    )
    sem = Semantics(well_founded=True)
    a, n = ClingoEngine(th, sem).reason([]).proved, NativeEngine(th, sem).reason([]).proved
    assert "-d" in a["q"] and "-d" in a["x"]
    assert a == n, _diff(a, n)


def test_well_founded_loop_past_a_definite_opponent_agrees() -> None:
    # +d a only through +D a (r1 is blocked outright by +D ~a), and +D a needs +d [P]b, which
    # needs [O]b in force at index 2 of r2, which needs +d a: a loop, so -D a, -d a, -d [O]b
    from test_asp import rule

    th = Theory(rules=(rule("r0", "", "~a", "->"), rule("r1", "", "a"),
                       rule("r2", "", "~a (x) b", mode="O"), rule("r3", "[P]b", "a", "->")))
    sem = Semantics(well_founded=True)
    a, n = ClingoEngine(th, sem).reason([]).proved, NativeEngine(th, sem).reason([]).proved
    assert {"-D", "-d"} <= a["a"] and "-d" in a["[O]b"] and "-d" in a["[P]b"]
    assert "a" not in ClingoEngine(th, Semantics()).reason([]).proved  # undecided without wf
    assert a == n, _diff(a, n)
