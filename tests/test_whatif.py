"""What-if (issue 22, item 1): the diff of a changed fact set against a full re-reasoning."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from strategies import cases

import ddlc
from ddlc.errors import DdlcError
from ddlc.lang.theory import GLit
from ddlc.reason import Reasoner
from ddlc.reason.whatif import ALL_TAGS, apply_changes

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "lawsets" / "paper.ddl"


def fresh_changes(theory, before: list, after: list, tags=ALL_TAGS) -> tuple[set, set]:
    """Gained and lost ``(tag, key, rule)`` from two fresh reasoners (no state shared with the
    reasoner under test, no diff code): every conclusion of each side, as plain dicts."""
    a, b = Reasoner(theory).reason(before), Reasoner(theory).reason(after)
    pa, pb = dict(a.proved.items()), dict(b.proved.items())
    ra, rb = dict(a.rules.items()), dict(b.rules.items())
    sa = {(t, k) for k, ts in pa.items() for t in ts if t in tags}
    sb = {(t, k) for k, ts in pb.items() for t in ts if t in tags}
    return ({(t, k, rb.get((t, k))) for t, k in sb - sa}, {(t, k, ra.get((t, k))) for t, k in sa - sb})


def as_sets(diff) -> tuple[set, set]:
    def one(side) -> set:
        return {(c.tag, c.literal, c.rule) for c in side}

    return one(diff.gained), one(diff.lost)


BASE = ["cube", "sign(yellow)", "in_cell(0)"]
CHANGES = [
    (["in_cell(4)"], ["in_cell(0)"]),
    (["sign(green)"], ["sign(yellow)"]),
    (["sign(red)"], ["sign(yellow)"]),
    (["occupies(3)", "visited(4)"], []),
    ([], ["cube"]),
    (["goal_cell(4)"], []),
    (["~cube"], []),
]


@pytest.mark.parametrize(("add", "remove"), CHANGES)
def test_paper_against_full_reasoning(add: list[str], remove: list[str]) -> None:
    law = ddlc.load_lawset(PAPER)
    r = Reasoner(law)
    w = r.whatif(BASE, add=add, remove=remove, tags=ALL_TAGS)
    after = [str(f) for f in w.facts_after]
    assert as_sets(w.diff) == fresh_changes(law.theory, BASE, after)
    assert w.diff  # each of these changes changes something
    # the default reports what `ddlc reason` prints: +D and +d only
    short = r.whatif(BASE, add=add, remove=remove).diff
    assert {c.tag for c in (*short.gained, *short.lost)} <= {"+D", "+d"}
    assert as_sets(short) == fresh_changes(law.theory, BASE, after, ("+D", "+d"))


def test_paper_diff_names_the_rules() -> None:
    r = Reasoner(ddlc.load_lawset(PAPER))
    w = r.whatif(BASE, add=["sign(green)"], remove=["sign(yellow)"])
    assert ("+d", "[P]in_cell(4)", "R4") in as_sets(w.diff)[0]
    assert ("+d", "[O]~in_cell(4)") in {(c.tag, c.literal) for c in w.diff.lost}
    # Conclusions.diff is the same function
    assert as_sets(w.before.diff(w.after)) == as_sets(w.diff)
    assert not w.before.diff(w.before)


def test_clingo_agrees() -> None:
    pytest.importorskip("clingo")
    law = ddlc.load_lawset(PAPER)
    for add, remove in CHANGES:
        a = Reasoner(law, engine="clingo").whatif(BASE, add=add, remove=remove, tags=ALL_TAGS)
        b = Reasoner(law).whatif(BASE, add=add, remove=remove, tags=ALL_TAGS)
        assert {(c.tag, c.literal) for c in a.diff.gained} == {(c.tag, c.literal) for c in b.diff.gained}
        assert {(c.tag, c.literal) for c in a.diff.lost} == {(c.tag, c.literal) for c in b.diff.lost}


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases(decisions=2))
def test_random_theories_against_full_reasoning(case) -> None:
    th, (before, after) = case
    r = Reasoner(th)
    add = [f for f in after if f not in before]
    remove = [f for f in before if f not in after and f.complement() not in add]
    w = r.whatif(before, add=add, remove=remove, tags=ALL_TAGS)
    assert as_sets(w.diff) == fresh_changes(th, list(w.facts_before), list(w.facts_after))
    # the second what-if on the same base reuses its conclusions and agrees
    assert as_sets(r.whatif(before, add=add, remove=remove, tags=ALL_TAGS).diff) == as_sets(w.diff)


def test_base_is_not_reused_across_an_amendment() -> None:
    r = Reasoner(ddlc.load_lawset(PAPER))
    base = ["cube", "sign(yellow)", "in_cell(0)", "start_cell(0)", "occupies(0)"]
    w0 = r.whatif(base, add=["sign(white)"], remove=["sign(yellow)"])
    r.amend(ddlc.load_lawset(ROOT / "lawsets" / "paper-r11.ddl"))
    w1 = r.whatif(base, add=["sign(white)"], remove=["sign(yellow)"])
    assert ("+d", "[O]in_start_cell", "R11") in as_sets(w1.diff)[0]
    assert ("+d", "[O]in_start_cell", "R11") not in as_sets(w0.diff)[0]


def test_apply_changes() -> None:
    f = [GLit.of(x) for x in BASE]
    assert [str(x) for x in apply_changes(f, [GLit.of("~cube")])] == ["sign(yellow)", "in_cell(0)", "~cube"]
    with pytest.raises(DdlcError, match="cannot remove sign\\(red\\)"):
        apply_changes(f, remove=[GLit.of("sign(red)")])
    with pytest.raises(DdlcError, match="both added and removed"):
        apply_changes(f, [GLit.of("cube")], [GLit.of("cube")])


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "ddlc", "whatif", str(PAPER), "-f", "cube", "-f", "sign(yellow)", "-f",
           "in_cell(0)", *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)


def test_cli_whatif() -> None:
    r = _cli("--add", "in_cell(4)", "--remove", "in_cell(0)", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["schema"] == "ddlc.whatif/1" and doc["facts_after"] == ["cube", "sign(yellow)", "in_cell(4)"]
    assert {"tag": "+d", "literal": "[O]exit_cell(4)", "rule": "R10"} in doc["gained"]
    r = _cli("--add", "in_cell(4)", "--remove", "in_cell(0)", "--format", "csv")
    assert r.stdout.splitlines()[0] == "change,tag,literal,rule"
    assert "gained,+d,[O]exit_cell(4),R10" in r.stdout.splitlines()
    r = _cli("--add", "in_cell(4)", "--remove", "in_cell(0)")
    assert "what changes with +in_cell(4) -in_cell(0)" in r.stdout and "R10" in r.stdout
    r = _cli("--add", "start_cell(3)")
    assert r.returncode == 0 and "no conclusion changes" not in r.stdout  # its own +D/+d change
    r = _cli("--remove", "sign(red)")
    assert r.returncode == 1 and r.stderr.startswith("error: cannot remove sign(red)")
    r = _cli()
    assert r.returncode == 1 and "nothing to change" in r.stderr
