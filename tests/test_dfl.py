"""SPINdle's DFL theory format (ddlc.lang.dfl, ``ddlc convert``, ``load_lawset`` of a ``.dfl``):
DFL read line for line, ground theories written, round trips, and what is refused."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import ddlc
from ddlc.cli import app
from ddlc.errors import DdlcError
from ddlc.lang.dfl import DflError, dfl_to_ddl, theory_to_dfl
from ddlc.reason import Reasoner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from peers import dfl as bench_dfl  # noqa: E402

from ddlc.reason import families  # noqa: E402

# Written from the DFL syntax of SPINdle 2.2 (facts, the three arrows, rule modes in the label,
# modal and negated literals, predicate literals, both superiority directions, comments).
TWEETY = """\
# a penguin
>> Bird
>> penguin
r1: Bird => flies      # birds fly
r2: penguin => -flies
r1 < r2
s1 : penguin -> Bird
d1: broken(wing) ~> flies
r3[O]: penguin, -flies => keep_warm
r4: [O]keep_warm => [P]heater(on)
=> [O]unlabelled
"""


def _rules(t) -> set[tuple]:
    return {(r.id, r.kind, r.mode, tuple(map(str, r.body)), tuple(map(str, r.head))) for r in t.rules}


def _conclusions(law) -> dict[str, frozenset[str]]:
    c = Reasoner(law).reason([])
    return {k: frozenset(v) for k, v in c.proved.items()}


def test_dfl_reads_line_for_line(tmp_path: Path) -> None:
    text, problems = dfl_to_ddl(TWEETY)
    assert problems == []
    lines = text.splitlines()
    assert len(lines) == len(TWEETY.splitlines())
    assert lines[1:7] == [">> bird", ">> penguin", "r1: bird => flies  # birds fly",
                          "r2: penguin => ~flies", "r2 > r1", "s1: penguin -> bird"]
    assert lines[8] == "r3: penguin, ~flies => [O] keep_warm"
    assert lines[9] == "r4: [O]keep_warm => [P] heater(on)"
    assert lines[10] == "r11: => [O] unlabelled"  # an unlabelled rule is named by its line
    p = tmp_path / "tweety.dfl"
    p.write_text(TWEETY)
    law = ddlc.load_lawset(p)
    c = Reasoner(law).reason([])
    assert c.holds("~flies", "+d") and c.holds("[O]keep_warm", "+d") and c.holds("[P]heater(on)", "+d")
    assert not c.holds("flies", "+d")


def test_round_trips(tmp_path: Path) -> None:
    p = tmp_path / "tweety.dfl"
    p.write_text(TWEETY)
    law = ddlc.load_lawset(p)
    once = theory_to_dfl(law.theory)
    q = tmp_path / "again.dfl"
    q.write_text(once)
    again = ddlc.load_lawset(q)
    assert theory_to_dfl(again.theory) == once  # DFL -> ddlc -> DFL is a fixed point
    assert _rules(again.theory) == _rules(law.theory)
    assert set(again.theory.superiority) == set(law.theory.superiority)
    assert _conclusions(again) == _conclusions(law)
    # ddlc -> DFL -> ddlc: the DFL of a ddlc lawset reads back to the same ground theory
    src = tmp_path / "g.ddl"
    src.write_text("domain n = 0..2\ninput at(n), raining\npred wet(n)\n"
                   "W: at(N), raining => wet(N)\nD: at(N) => [O] ~wet(N)\nP: at(2) => [P] wet(2)\n"
                   "P > D\n>> at(1)\n>> at(2)\n>> raining\n")
    orig = ddlc.load_lawset(src)
    back = tmp_path / "g.dfl"
    back.write_text(theory_to_dfl(orig.theory))
    re = ddlc.load_lawset(back)
    assert "W_N_0: at(0), raining => wet(0)" in back.read_text()  # ground ids become DFL labels
    assert _conclusions(re) == _conclusions(orig)
    assert len(re.theory.rules) == len(orig.theory.rules)


@pytest.mark.parametrize("family", families.FAMILIES)
def test_benchmark_families_round_trip(family: str, tmp_path: Path) -> None:
    t = families.build(family, *families.for_size(family, 60))
    text = bench_dfl.theory(t)
    assert text == theory_to_dfl(t)  # one writer
    p = tmp_path / "f.dfl"
    p.write_text(text)
    back = ddlc.load_lawset(p).theory
    assert _rules(back) == _rules(t) and set(back.superiority) == set(t.superiority)
    assert set(map(str, back.facts)) == set(map(str, t.facts))


def test_what_cannot_be_said_the_same_way_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.dfl"
    bad.write_text(">> a\nBEL == INT\nr1[INT]: a => b\nr2: a => [-O]c\nr3: ?x => c\n>>[O] d\n")
    with pytest.raises(DdlcError) as e:
        ddlc.load_lawset(bad)
    msg = str(e.value)
    for line, what in ((2, "mode conversions"), (3, "mode [INT]"), (4, "negated mode"),
                       (5, "literal"), (6, "modal fact")):
        assert f"{bad}:{line}:1: error[E001]" in msg and what in msg
    for name in ("paper.ddl", "grid4x5.ddl"):  # conflicts, (x) chains, ~[O]a: no DFL counterpart
        with pytest.raises(DflError):
            theory_to_dfl(ddlc.load_lawset(f"lawsets/{name}").theory)


def test_convert_cli(tmp_path: Path) -> None:
    src = tmp_path / "t.dfl"
    src.write_text(TWEETY)
    runner = CliRunner()
    r = runner.invoke(app, ["convert", str(src), str(tmp_path / "t.ddl")])
    assert r.exit_code == 0, r.output
    assert ddlc.load_lawset(tmp_path / "t.ddl").theory.rules == ddlc.load_lawset(src).theory.rules
    r = runner.invoke(app, ["convert", str(tmp_path / "t.ddl"), "-"])
    assert r.exit_code == 0 and "r3[O]: penguin, -flies => keep_warm" in r.output
    r = runner.invoke(app, ["convert", "lawsets/paper.ddl", str(tmp_path / "p.dfl")])
    assert r.exit_code == 1 and not (tmp_path / "p.dfl").exists()
    assert "conflict declarations have no DFL counterpart" in str(r.exception or r.output)
