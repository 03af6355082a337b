"""Facts files shared by reason, explain and compile: both formats, errors with file:line."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.errors import DdlcError
from ddlc.lang.facts import gather_facts, literal, read_facts_file
from ddlc.lang.syntax import parse_ground_literal
from ddlc.lang.theory import GLit


def test_lines_and_json_lists(tmp_path):
    lines = tmp_path / "f.txt"
    lines.write_text('>> cube.\n% note\nsign(white)  # probe\n\n~in_cell( 4 )\n')
    assert read_facts_file(lines) == [GLit("cube"), GLit("sign(white)"), GLit("in_cell(4)", True)]
    js = tmp_path / "f.json"
    js.write_text('["cube", "sign(white)"]')
    assert read_facts_file(js) == [GLit("cube"), GLit("sign(white)")]
    assert gather_facts(["goal_cell(8)"], js)[0] == GLit("goal_cell(8)")


def test_bad_entries_name_the_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('["cube", "in_cell(X)"]')
    with pytest.raises(DdlcError, match="item 2"):
        read_facts_file(bad)
    broken = tmp_path / "b.json"
    broken.write_text('["cube",\n oops]')
    with pytest.raises(DdlcError) as e:
        read_facts_file(broken)
    assert str(e.value).startswith(f"{broken}:2")
    with pytest.raises(DdlcError, match="--fact"):
        gather_facts(["sign(red"])


def test_compile_reports_the_bad_line_of_a_facts_file(tmp_path):
    bad = tmp_path / "facts.txt"
    bad.write_text("cube\nsign(white\n")
    r = CliRunner().invoke(app, ["compile", "paper.ddl", "--facts", str(bad)])
    assert r.exit_code == 1
    assert isinstance(r.exception, DdlcError) and r.exception.where == f"{bad}:2"


_PIECES = ["in_cell", "sign", "red", "cube", "Red", "X", "_x", "4", "04", "-1", "0", "12", "(", ")",
           ",", " ", "~", "-", "input", "conflict", "a1", "[O]"]


@settings(max_examples=400, deadline=None)
@given(st.lists(st.sampled_from(_PIECES), min_size=1, max_size=7).map("".join))
def test_literal_shortcut_agrees_with_the_grammar(text):
    """Whatever :func:`literal` reads without Lark, Lark reads the same; what Lark refuses,
    ``literal`` refuses too (the cache never invents a literal)."""
    try:
        want = parse_ground_literal(text)
    except DdlcError:
        with pytest.raises(DdlcError):
            literal(text)
        return
    assert literal(text) == want


def test_literal_reads_the_planners_facts_without_the_grammar(monkeypatch):
    import ddlc.lang.facts as facts

    facts.literal.cache_clear()

    def no_grammar(text):
        raise AssertionError(f"the grammar was asked for {text!r}")

    monkeypatch.setattr(facts, "parse_ground_literal", no_grammar)
    for t in ("cube", "sign(red)", "in_cell(4)", "~in_cell(4)", "visited(10)", "goal_cell(0)"):
        assert literal(t) == GLit(t.lstrip("~"), t.startswith("~"))
    facts.literal.cache_clear()
