"""Abduction (issue 22, item 2) against brute force: every change set over the inputs, no pruning."""

from __future__ import annotations

import dataclasses
import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import theories

import ddlc
from ddlc.errors import DdlcError
from ddlc.lang.theory import GLit
from ddlc.reason import Reasoner
from ddlc.reason.abduce import abduce, count_candidates, parse_goal, space
from ddlc.reason.conclusions import all_keys, key

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "lawsets" / "paper.ddl"


@pytest.fixture(scope="module")
def paper() -> Reasoner:
    return Reasoner(ddlc.load_lawset(PAPER))


def _pred(atom: str) -> str:
    return atom.split("(")[0]


def brute_force(r: Reasoner, facts: list[str], goal: str, negate: bool, over: set[str],
                one_of: set[str], max_size: int) -> set[frozenset[tuple[str | None, str | None]]]:
    """Minimal change sets by enumerating every change set up to ``max_size`` (no pruning) and
    keeping those with no satisfying proper subset.  A change is (removed, added) atom text."""
    th = r.theory
    g = parse_goal(goal, th)
    base = [GLit.of(f) for f in facts]
    have = {f.atom for f in base}
    atoms = [a for a in th.inputs if _pred(a) in over]
    variables: list[list[tuple[str | None, str | None]]] = []
    for p in sorted(one_of):
        vals = [a for a in atoms if _pred(a) == p]
        cur = next(a for a in vals if a in have)
        variables.append([(cur, v) for v in vals if v != cur])
    for a in atoms:
        if _pred(a) not in one_of:
            variables.append([(a, None)] if a in have else [(None, a)])
    conflicts = [(x, y) for x, y in th.conflicts]

    def holds(change: tuple[tuple[str | None, str | None], ...]) -> bool | None:
        fs = set(base)
        for old, new in change:
            if old is not None:
                fs.discard(GLit(old))
            if new is not None:
                fs.add(GLit(new))
        if any(x in fs and y in fs for x, y in conflicts):
            return None  # not admissible
        return g.holds(r.reason(sorted(fs))) != negate

    good = []
    for k in range(max_size + 1):
        for vs in itertools.combinations(range(len(variables)), k):
            for ch in itertools.product(*(variables[i] for i in vs)):
                if holds(ch):
                    good.append(frozenset(ch))
    return {s for s in good if not any(o < s for o in good)}


def _found(a) -> set[frozenset[tuple[str | None, str | None]]]:
    return {frozenset((None if e.old is None else e.old.atom, None if e.new is None else e.new.atom)
                      for e in s.edits) for s in a.solutions}


CASES = [
    (["cube", "sign(yellow)", "in_cell(0)"], "+d [O]~in_cell(4)", True),
    (["cube", "sign(yellow)", "in_cell(0)"], "+d [P]in_cell(4)", False),
    (["cube", "sign(red)", "in_cell(0)"], "+d [O]~in_cell(4)", False),
    (["cube", "sign(white)", "in_cell(0)"], "+d [O]exit_cell(4)", False),
    (["cube", "sign(yellow)", "in_cell(4)"], "+d [O]~moving", False),
]


@pytest.mark.parametrize(("facts", "goal", "negate"), CASES)
def test_paper_against_brute_force(paper: Reasoner, facts: list[str], goal: str, negate: bool) -> None:
    over = {"cube", "sign", "in_cell", "visited", "occupies"}
    got = abduce(paper, facts, goal, negate=negate, over=sorted(over), one_of=["sign", "in_cell"])
    want = brute_force(paper, facts, goal, negate, over, {"sign", "in_cell"}, 3)
    assert _found(got) == want
    assert want  # every case has an answer within three changes
    sizes = [s.size for s in got.solutions]
    assert sizes == sorted(sizes)  # smallest first
    for s in got.solutions:  # the goal holds (fails) under each set, as its explanation says
        status = s.explanation(got.goal).status
        assert (status == "proved") != negate or got.goal.tag != "+d"


def test_paper_all_inputs_two_changes(paper: Reasoner) -> None:
    facts = ["cube", "sign(yellow)", "in_cell(0)"]
    preds = {_pred(a) for a in paper.theory.inputs}
    got = abduce(paper, facts, "+d [O]~in_cell(4)", negate=True, max_size=2)
    assert set(got.one_of) == {"sign", "in_cell"}  # the default: one atom given with arguments
    assert _found(got) == brute_force(paper, facts, "+d [O]~in_cell(4)", True, preds, {"sign", "in_cell"}, 2)
    full = count_candidates(space(paper.theory, [GLit.of(f) for f in facts], prune=False), 2)
    assert got.calls < full / 10  # the pruning is what keeps it fast


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(theories(), st.data())
def test_random_theories_against_brute_force(th, data) -> None:
    atoms = th.atoms()[:6]
    th = dataclasses.replace(th, inputs=tuple(atoms))
    r = Reasoner(th)
    base = sorted(data.draw(st.sets(st.sampled_from(atoms)), label="facts"))
    # a goal a rule concludes (so that bodies matter), now and then any key of the theory
    heads = sorted({key(h, r.mode) for r in th.rules for h in r.head})
    keys = heads if heads and data.draw(st.integers(0, 3), label="any") else all_keys(th)
    goal = data.draw(st.sampled_from(["+d", "-d"]), label="tag") + " " + data.draw(st.sampled_from(keys))
    negate = data.draw(st.booleans(), label="negate")
    got = abduce(r, base, goal, negate=negate, one_of=[], max_size=len(atoms))
    want = brute_force(r, base, goal, negate, {_pred(a) for a in atoms}, set(), len(atoms))
    assert _found(got) == want


def test_refusals(paper: Reasoner) -> None:
    facts = ["cube", "sign(yellow)", "in_cell(0)"]
    with pytest.raises(DdlcError, match="past the search bound of 50"):
        abduce(paper, facts, "+d [P]in_cell(4)", max_size=3, bound=50)
    with pytest.raises(DdlcError, match="does not mention"):
        abduce(paper, facts, "+d [O]~in_cell(99)")
    with pytest.raises(DdlcError, match="not an input predicate"):
        abduce(paper, facts, "+d [P]in_cell(4)", over=["exit_cell"])
    with pytest.raises(DdlcError, match="more than one atom"):
        abduce(paper, [*facts, "visited(0)", "visited(4)"], "+d [P]in_cell(4)", one_of=["visited"])


def test_conflicts_are_respected() -> None:
    law = ddlc.load_lawset(PAPER)
    r = Reasoner(law)
    # sign is not one-of here: adding sign(red) next to sign(green) would be a declared conflict
    got = abduce(r, ["cube", "sign(green)", "in_cell(0)"], "+d [O]~in_cell(4)", one_of=["in_cell"],
                 over=["sign", "cube", "in_cell"])
    for s in got.solutions:
        fs = set(s.facts)
        assert not (GLit("sign(green)") in fs and GLit("sign(red)") in fs)
    assert {"-sign(green)"} in [{str(e) for e in s.edits} for s in got.solutions]


def test_cli_abduce() -> None:
    args = [sys.executable, "-m", "ddlc", "abduce", str(PAPER), "-f", "cube", "-f", "sign(yellow)",
            "-f", "in_cell(0)", "--goal", "+d [O]~in_cell(4)", "--negate"]
    r = subprocess.run([*args, "--json"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["schema"] == "ddlc.abduction/1" and doc["negate"] is True
    assert ["sign(yellow) -> sign(green)"] in [s["text"] for s in doc["solutions"]]
    assert all(s["explanation"]["status"] != "proved" for s in doc["solutions"])
    r = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and "1. sign(yellow) -> sign(green)" in r.stdout and "R4" in r.stdout
    r = subprocess.run([*args[:-3], "--goal", "+d [P]in_cell(4)", "--bound", "20"], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 1 and r.stderr.startswith("error:") and "search bound" in r.stderr
