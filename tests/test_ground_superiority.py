"""Superiority in the grounder: cycles are found through any rule that is both stronger and
weaker than another (the search runs only then), and a superiority of two rules without
variables relates their one instance each."""

from __future__ import annotations

from pathlib import Path

import pytest

from ddlc.lang.lawset import analyse

RULES = "".join(f"r{i}: a => b{i % 2}\n" for i in range(1, 6)) + "r6: a => ~b0\nr7: a => ~b1\n"


@pytest.mark.parametrize(("sups", "cycle", "pairs"), [
    ("r1 > r6\nr3 > r7\n", None, [("r1", "r6"), ("r3", "r7")]),  # no rule on both sides
    ("r1 > r6\nr6 > r7\n", None, [("r1", "r6"), ("r6", "r7")]),  # r6 on both sides, no cycle
    ("r1 > r6\nr6 > r7\nr7 > r1\nr2 > r7\n", "r1 > r6 > r7 > r1", [("r2", "r7")]),
    ("r1 > r1\nr3 > r7\n", "r1 > r1", [("r3", "r7")]),
    ("r7 < r2\nr2 > r7\n", None, [("r2", "r7")]),  # the same pair twice: once
])
def test_superiority_pairs_and_cycles(tmp_path: Path, sups: str, cycle: str | None, pairs) -> None:
    p = tmp_path / "s.ddl"
    p.write_text(">> a\n" + RULES + sups, encoding="utf-8")
    law = analyse(p)
    found = [d.message for d in law.diagnostics if d.code == "E103"]
    assert found == ([] if cycle is None else [f"superiority is cyclic: {cycle}"])
    assert list(law.theory.superiority) == pairs


def test_unknown_names_are_reported_in_order(tmp_path: Path) -> None:
    p = tmp_path / "u.ddl"
    p.write_text(">> a\n" + RULES + "x1 > r6\nr1 > x2\nx3 > x4\nr3 > r7\n", encoding="utf-8")
    law = analyse(p)
    got = [(d.span.line, d.message) for d in law.diagnostics if d.code == "E102"]
    assert [m.split("'")[1] for _, m in got] == ["x1", "x2", "x3", "x4"]
    assert [ln for ln, _ in got] == [9, 10, 11, 11]
    assert list(law.theory.superiority) == [("r3", "r7")]


def test_schema_rules_relate_every_instance_pair(tmp_path: Path) -> None:
    """A rule with variables among plain ones: each superiority statement naming it relates its
    instances (the path for theories where a label is not a rule id)."""
    p = tmp_path / "g.ddl"
    p.write_text("domain d = 1..2\ninput q(d)\n>> a\nr1: a => b\nr2: q(X) => ~b\nr3: a => ~c\n"
                 "r4: a => c\nr1 > r2\nr4 > r3\n", encoding="utf-8")
    law = analyse(p)
    assert not [d for d in law.diagnostics if d.is_error]
    assert list(law.theory.superiority) == [("r1", "r2[X=1]"), ("r1", "r2[X=2]"), ("r4", "r3")]


def test_a_rule_without_instances_relates_nothing(tmp_path: Path) -> None:
    """A superiority naming a rule that has no ground instance (its variable cannot be
    grounded: E105) gives no pair and no E102, while the plain pairs beside it stay."""
    p = tmp_path / "e.ddl"
    p.write_text(">> a\nr1: a => b\nr2: q(X) => ~b\nr3: a => ~c\nr4: a => c\nr1 > r2\nr4 > r3\n",
                 encoding="utf-8")
    law = analyse(p)
    assert [d.code for d in law.diagnostics if d.is_error] == ["E105"]
    assert list(law.theory.superiority) == [("r4", "r3")]
