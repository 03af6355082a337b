"""Grounding of rule schemas over declared domains, and the shipped paper lawsets."""

from __future__ import annotations

from pathlib import Path

from ddlc import load_lawset
from ddlc.lang.lawset import analyse
from ddlc.lang.theory import GBody, GLit, Kind

ROOT = Path(__file__).resolve().parent.parent


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "t.ddl"
    p.write_text(text)
    return p


def test_schema_instances_and_ids(tmp_path):
    law = load_lawset(write(tmp_path, "domain c = 0..2\ninput at(c), goal(c)\n"
                                      "R8: goal(N), ~[O]~moving => [O] at(N)\n"))
    ids = [r.id for r in law.theory.rules]
    assert ids == ["R8[N=0]", "R8[N=1]", "R8[N=2]"]
    r = law.theory.rules[2]
    assert r.label == "R8" and r.mode == "O" and r.kind is Kind.DEFEASIBLE
    assert r.body == (GBody(GLit("goal(2)")), GBody(GLit("moving", True), "O", True))
    assert r.head == (GLit("at(2)"),)
    assert r.source.text == "R8: goal(N), ~[O]~moving => [O] at(N)" and r.source.line == 3


def test_forbidden_sugar_is_desugared(tmp_path):
    law = load_lawset(write(tmp_path, "input a, b\nR1: a, [F]b => [F] c\nR2: ~[F]c => d\n"))
    r1, r2 = law.theory.rules
    assert r1.mode == "O" and r1.head == (GLit("c", True),)
    assert r1.body[1] == GBody(GLit("b", True), "O", False)
    assert r2.body[0] == GBody(GLit("c", True), "O", True)


def test_superiority_between_all_instances_and_conflicts(tmp_path):
    law = load_lawset(write(tmp_path, "domain c = 1..2\ninput s(c)\nR1: s(X) => p(X)\nR2: s(X) => ~p(X)\n"
                                      "R1 > R2\nconflict q(X), r(X)\npred q(c), r(c)\n"))
    assert len(law.theory.superiority) == 4
    assert (GLit("q(1)"), GLit("r(1)")) in law.theory.conflicts
    assert law.theory.opponents(GLit("r(2)")) == [GLit("r(2)", True), GLit("q(2)")]


def test_paper_lawsets_are_clean_and_ground():
    law = analyse(ROOT / "lawsets" / "paper.ddl")
    assert law.diagnostics == []
    labels = {r.label for r in law.theory.rules}
    assert labels == {"R1", "R2", "R3", "R4", "R5", "R5b", "R7", "R7b", "R8", "R9", "R10"}
    r10 = next(law.theory.rules_labelled("R10"))
    assert r10.head == (GLit("in_cell(4)", True), GLit("exit_cell(4)"))
    assert ("R4", "R2") in law.theory.superiority and ("R7b", "R7") in law.theory.superiority
    assert "sign(yellow)" in law.theory.inputs and "occupies(8)" in law.theory.inputs
    for r in law.theory.rules:  # every rule keeps its link to the legal text
        assert r.annotation("source") and r.annotation("name"), r.id
    r11 = analyse(ROOT / "lawsets" / "paper-r11.ddl")
    assert r11.diagnostics == []
    merged = law.theory.merged(r11.theory)
    assert "R11" in {r.label for r in merged.rules}


def test_sha256_changes_with_content(tmp_path):
    p = write(tmp_path, "input a\nR1: a => b\n")
    h1 = analyse(p).sha256
    p.write_text("input a\nR1: a => c\n")
    assert analyse(p).sha256 != h1


def test_sha256_is_independent_of_the_path_it_is_loaded_by(tmp_path, monkeypatch):
    (tmp_path / "sub").mkdir()
    p = tmp_path / "sub" / "t.ddl"
    p.write_text('include "inc.ddl"\ninput a\nR1: a => b\n')
    (tmp_path / "sub" / "inc.ddl").write_text("R2: b => c\n")
    absolute = analyse(p).sha256
    monkeypatch.chdir(tmp_path)
    assert analyse("sub/t.ddl").sha256 == absolute
    (tmp_path / "sub" / "inc.ddl").write_text("R2: b => d\n")
    assert analyse("sub/t.ddl").sha256 != absolute


def test_plain_body_is_the_element_its_constructors_build() -> None:
    """``new_plain_body`` (the grounder's builder, without ``__init__``) gives the value
    ``GBody(GLit(atom, neg))`` gives, and keeps it in the cache: equal, same hash, frozen,
    picklable."""
    import pickle
    from dataclasses import FrozenInstanceError

    import pytest

    from ddlc.lang.theory import new_plain_body

    cache: dict[str, GBody] = {}
    for atom, neg in (("a", False), ("in_cell(4)", True)):
        fast, slow = new_plain_body(cache, atom, neg), GBody(GLit(atom, neg))
        assert cache[atom] is fast
        assert fast == slow and hash(fast) == hash(slow) and repr(fast) == repr(slow)
        assert fast.lit == slow.lit and hash(fast.lit) == hash(slow.lit)
        assert pickle.loads(pickle.dumps(fast)) == slow
        with pytest.raises(FrozenInstanceError):
            fast.lit.atom = "b"  # type: ignore[misc]


def test_plain_rule_is_the_rule_its_constructor_builds() -> None:
    """``plain_rule`` (the grounder's builder for a plain line) gives the value the
    constructor gives: equal, same hash and repr, frozen, picklable, its source resolved."""
    import pickle
    from dataclasses import FrozenInstanceError

    import pytest

    from ddlc.lang.theory import GRule, SourceRef, new_plain_body, plain_rule

    body = (new_plain_body({}, "a", False), new_plain_body({}, "b", True))
    src = SourceRef("f.ddl", 3, 1, "r1: a, ~b => c")
    fast = plain_rule("r1", Kind.DEFEASIBLE, body, GLit("c", False), src)
    slow = GRule("r1", "r1", Kind.DEFEASIBLE, None, body, (GLit("c", False),), src)
    assert fast == slow and hash(fast) == hash(slow) and repr(fast) == repr(slow)
    assert fast.source == src and fast.annotations == () and fast.mode is None
    assert pickle.loads(pickle.dumps(fast)) == slow
    with pytest.raises(FrozenInstanceError):
        fast.label = "r2"  # type: ignore[misc]
