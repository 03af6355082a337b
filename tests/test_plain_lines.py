"""Plain lines kept as records (``ast.PlainRule``/``PlainFact``/``PlainSup``, issue 25 item 5):
the parser keeps a rule, fact or superiority in the printer's layout as one record, the grounder
reads it directly, and every reader of ``Module.statements`` still sees the nodes Lark gives,
spans included."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st
from test_fastpath import deep

from ddlc.lang import ast
from ddlc.lang.lawset import analyse
from ddlc.lang.syntax import parse_module
from ddlc.lang.theory import SourceRef
from ddlc.lsp.features import document_symbols, hover_rule
from ddlc.lsp.index import analyse_buffers

TEXT = """>> a
>> ~z
r1: a => b
r2: b, a -> ~c
r3: b ~> c
r4: a => b  # a comment: the nodes
r5: a => b.
r6:a => b
r7: => ~d
r8: ~> e  # no body, a comment
r1 > r3
"""


def test_plain_lines_are_records_that_read_as_the_grammars_nodes() -> None:
    m, diags = parse_module(TEXT, "f.ddl")
    assert diags == []
    raw = ast.raw_statements(m)
    assert [type(s).__name__ for s in raw] == (["PlainFacts"] + ["PlainRule"] * 3 + ["Rule"] * 3
                                               + ["PlainRule", "Rule", "PlainSup"])
    assert tuple(raw[0]) == ("f.ddl", 1, ("a", "z"), b"\x00\x01")  # one record for the two lines
    slow, _ = parse_module(TEXT, "f.ddl", fast=False)
    assert deep(m.statements) == deep(slow.statements)  # spans included
    assert not any(s.__class__ in ast._PLAIN for s in ast.raw_statements(m))  # built once, kept
    assert m == slow and hash(m) == hash(slow)


FACTS = """>> a
>> ~b
>> domain
>> c
>> ~d  # a comment
>> e.
>> f
>> g\r
>> h
>> i"""


def test_a_run_of_fact_lines_is_one_record_up_to_a_line_the_grammar_reads() -> None:
    """A reserved word, a comment, a full stop, a CR and the last line without its newline end
    a run; what the run holds reads as the grammar's nodes, spans included."""
    m, diags = parse_module(FACTS, "f.ddl")
    slow, sd = parse_module(FACTS, "f.ddl", fast=False)
    assert diags == sd
    assert deep(m.statements) == deep(slow.statements)
    m, _ = parse_module(FACTS, "f.ddl")
    raw = ast.raw_statements(m)
    runs = [tuple(s) for s in raw if s.__class__ is ast.PlainFacts]
    # (after a reserved word the rest of its run goes line by line: ">> c" is a PlainFact)
    assert runs == [("f.ddl", 1, ("a", "b"), b"\x00\x01"), ("f.ddl", 7, ("f",), None),
                    ("f.ddl", 9, ("h",), None)]
    assert [tuple(s) for s in raw if s.__class__ is ast.PlainFact] == [
        ("f.ddl", 4, "c", False), ("f.ddl", 8, "g", False), ("f.ddl", 10, "i", False)]
    assert [s.literal.atom.pred for s in m.statements] == list("abcdefghi")[:2] + ["domain"] + list("cdefghi")


def test_a_fact_line_over_the_length_limit_ends_a_run_and_gets_its_error() -> None:
    from ddlc.lang.syntax import MAX_LINE

    text = f">> a\n>> ~{'b' * (MAX_LINE - 4)}\n>> {'c' * (MAX_LINE - 2)}\n>> d\n"
    fast, fd = parse_module(text, "l.ddl")
    slow, sd = parse_module(text, "l.ddl", fast=False)
    assert [(d.code, d.span.line) for d in fd] == [("E001", 3)] and fd == sd
    runs = [(s.line, len(s.preds)) for s in ast.raw_statements(fast) if s.__class__ is ast.PlainFacts]
    assert runs == [(1, 2)]  # the line of MAX_LINE characters is in the run, the longer one not
    assert [s.line for s in ast.raw_statements(fast) if s.__class__ is ast.PlainFact] == [4]
    assert deep(fast.statements) == deep(slow.statements)


def test_an_annotation_before_a_run_of_facts_is_an_error_and_the_run_reads_as_the_grammar() -> None:
    text = "@source x\n>> c\n>> ~d\n>> e\nr1: c => f\n@name y\n>> ~g\n>> h\n"
    fast, fd = parse_module(text, "a.ddl")
    slow, sd = parse_module(text, "a.ddl", fast=False)
    assert [(d.code, d.span.line) for d in fd] == [("E113", 1), ("E113", 6)] and fd == sd
    runs = [tuple(s) for s in ast.raw_statements(fast) if s.__class__ is ast.PlainFacts]
    assert runs == [("a.ddl", 3, ("d", "e"), b"\x01\x00"), ("a.ddl", 8, ("h",), None)]
    assert deep(fast.statements) == deep(slow.statements)


def test_a_run_of_facts_grounds_to_its_literals_once_each(tmp_path: Path) -> None:
    p = tmp_path / "f.ddl"
    p.write_text(">> a\n>> ~b\n>> a\nr1: a => c\n>> ~b\n>> d\n>> a\n", encoding="utf-8")
    law = analyse(p)
    assert law.ok, law.render_diagnostics()
    assert [str(f) for f in law.theory.facts] == ["a", "~b", "d"]
    assert law.theory.facts[0] is law.theory.rules[0].body[0].lit  # one GLit a literal


def test_a_superiority_record_reads_as_its_node() -> None:
    """What the grounder and the checker read of an ``a > b`` record (names, spans) is what
    the grammar's node holds."""
    text = "r10 > r2\nlonger_name > x\n"
    m, _ = parse_module(text, "s.ddl")
    slow, _ = parse_module(text, "s.ddl", fast=False)
    records = ast.raw_statements(m)
    assert [type(s).__name__ for s in records] == ["PlainSup", "PlainSup"]
    for rec, node in zip(records, slow.statements, strict=True):
        for attr in ("stronger", "weaker", "comment", "span", "stronger_span", "weaker_span"):
            assert getattr(rec, attr) == getattr(node, attr), attr


name = st.sampled_from(["a", "b1", "p_q", "in_cell", "aPred", "x", "pred", "domain_x", "includes"])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["r1", "R2", "_x", "O", "rule9"]),
                          st.lists(name, min_size=0, max_size=4),
                          st.sampled_from(["->", "=>", "~>"]), st.booleans(), name), max_size=8),
       st.lists(st.tuples(st.booleans(), name), max_size=4),
       st.lists(st.tuples(st.sampled_from(["r1", "R2", "_x", "pred", "conflict"]), name), max_size=3))
def test_generated_plain_lines_parse_as_without_the_fast_path(rules, facts, sups) -> None:
    lines = [f">> {'~' if n else ''}{p}" for n, p in facts]
    lines += [f"{a} > {b}" for a, b in sups]
    lines += [f"{lab}: {', '.join(body) + ' ' if body else ''}{arrow} {'~' if neg else ''}{head}"
              for lab, body, arrow, neg, head in rules]
    text = "\n".join(lines) + "\n"
    fast, fd = parse_module(text, "g.ddl")
    slow, sd = parse_module(text, "g.ddl", fast=False)
    assert deep(fast.statements) == deep(slow.statements)
    assert fd == sd


def test_ground_rules_keep_the_record_not_the_nodes(tmp_path: Path) -> None:
    p = tmp_path / "l.ddl"
    p.write_text(TEXT, encoding="utf-8")
    law = analyse(p)
    assert law.ok, law.render_diagnostics()
    r2 = next(r for r in law.theory.rules if r.id == "r2")
    assert r2._source.__class__ is ast.PlainRule  # no ast.Rule held per plain rule
    assert r2.source == SourceRef(str(p), 4, 1, "r2: b, a -> ~c")
    assert [str(b) for b in r2.body] == ["b", "a"] and str(r2.head[0]) == "~c"
    assert r2.kind.value == "strict"
    r4 = next(r for r in law.theory.rules if r.id == "r4")
    assert r4.source == SourceRef(str(p), 6, 1, "r4: a => b")
    assert {str(f) for f in law.theory.facts} == {"a", "~z"}
    r7 = next(r for r in law.theory.rules if r.id == "r7")
    assert r7._source.__class__ is ast.PlainRule and r7.body == () and str(r7.head[0]) == "~d"
    assert r7.source == SourceRef(str(p), 9, 1, "r7: => ~d")


def test_a_label_used_twice_on_plain_lines_is_reported_at_its_line(tmp_path: Path) -> None:
    p = tmp_path / "d.ddl"
    p.write_text(">> a\nr1: a => b\nr1: b => c\n", encoding="utf-8")
    (d,) = [d for d in analyse(p).diagnostics if d.code == "E101"]
    assert (d.span.path, d.span.line, d.span.col, d.span.end_col) == (str(p), 3, 1, 3)
    assert d.notes == (f"first used at {p}:2:1",)


def test_explain_shows_the_text_of_plain_rules(tmp_path: Path) -> None:
    p = tmp_path / "e.ddl"
    p.write_text(TEXT, encoding="utf-8")
    out = subprocess.run([sys.executable, "-m", "ddlc", "explain", str(p), "~c"], capture_output=True,
                         text=True, check=True).stdout
    assert "rule: r2: b, a -> ~c" in out and "rule: r3: b ~> c" in out


def test_the_lsp_shows_plain_rules_with_their_text_and_place(tmp_path: Path) -> None:
    p = tmp_path / "s.ddl"
    p.write_text(TEXT, encoding="utf-8")
    a = analyse_buffers(p, {})
    symbols = {s.name: s for s in document_symbols(a, str(p))}
    assert symbols["r2"].detail == "r2: b, a -> ~c"
    w = symbols["r2"].where
    assert (w.line, w.col, w.end) == (4, 1, 15)
    hover = hover_rule(a, "r3")
    assert hover is not None and "r3: b ~> c" in hover and "s.ddl:5" in hover


def test_plain_lines_after_annotations_with_crlf_or_reserved_words_read_as_the_grammar() -> None:
    text = '@source "s1"\nr1: a => b\r\nr2: a => b\r\n>> a\r\nr3: pred => b\n>> input\n@name x\n>> c\n'
    fast, fd = parse_module(text, "c.ddl")
    slow, sd = parse_module(text, "c.ddl", fast=False)
    assert deep(fast.statements) == deep(slow.statements) and fd == sd
    assert fast.statements[0].annotation("source") == "s1"
    assert [d.code for d in fd] == ["E113"]  # the @name before a fact


def test_warnings_on_plain_rules_build_only_the_nodes_they_name(tmp_path: Path) -> None:
    """W201/W204 read the rules they report as nodes; the other records stay records."""
    p = tmp_path / "w.ddl"
    p.write_text(">> a\nr1: a => p\nr2: a => ~p\nr3: a => q\nr4: a => ~q\nr3 > r4\nr5: a => s\n"
                 "r6: a => s\nr5 > r6\n", encoding="utf-8")
    law = analyse(p)
    got = [(d.code, d.span.line, d.span.col, d.span.end_col) for d in law.diagnostics]
    assert got == [("W201", 3, 1, 3), ("W204", 9, 1, 8)], law.render_diagnostics()
    assert "rules r1 and r2 have opposing conclusions" in law.diagnostics[0].message
    raw = ast.raw_statements(law.modules[0])
    assert raw.__class__ is ast.Compact  # Module.statements was never read
    assert sum(s.__class__ is ast.PlainRule for s in raw) == 6


def test_w201_on_records_names_the_same_places_as_on_the_grammars_nodes(tmp_path: Path) -> None:
    """W201 locates its rules by the records' spans: the same label span and note as the nodes'."""
    p = tmp_path / "w.ddl"
    p.write_text(">> a\nr1: a => p\nr2: a, a => ~p\n", encoding="utf-8")
    law = analyse(p)
    (d,) = law.diagnostics
    slow, _ = parse_module(p.read_text(encoding="utf-8"), law.diagnostics[0].span.path, fast=False)
    nodes = {s.label: s for s in slow.statements if isinstance(s, ast.Rule)}
    assert d.code == "W201" and d.span == nodes["r2"].label_span
    assert d.notes == (f"r1 is at {nodes['r1'].span}",)


def test_plain_rules_of_each_body_length_are_records_and_reserved_words_read_by_the_grammar() -> None:
    """The three shapes of a plain rule line (no body, one body literal, several), each once
    plain (a record) and once with a reserved word as its label, a body word or its head."""
    lines = ["r1: => b", "r2: a => ~b", "r3: a, c => b", "pred: => b", "r4: => input", "r5: domain => b",
             "r6: a => include", "r7: a, conflict => b", "r8: a, c => pred", "input: a, c => b"]
    text = "\n".join(lines) + "\n"
    fast, fd = parse_module(text, "s.ddl")
    raw = ast.raw_statements(fast)  # (before .statements builds the nodes)
    assert [s.__class__ is ast.PlainRule for s in raw] == [True] * 3 + [False] * (len(raw) - 3)
    slow, sd = parse_module(text, "s.ddl", fast=False)
    assert deep(fast.statements) == deep(slow.statements) and fd == sd
    assert [tuple(s) for s in raw[:3]] == [("s.ddl", 1, "r1", "defeasible", False, "b"),
                                           ("s.ddl", 2, "r2", "defeasible", True, "a", "b"),
                                           ("s.ddl", 3, "r3", "defeasible", False, "a", "c", "b")]


def test_superiority_lines_are_records_exactly_when_they_are_two_plain_names() -> None:
    """``a > b`` is read without a pattern (``str.isidentifier`` on ASCII text): records for two
    names of the grammar, the grammar for anything else (non-ASCII, digits first, a third name,
    odd spaces, a CR, a reserved word), with the same statements and diagnostics as Lark."""
    names = ["r1", "r2", "_x", "R_3b"]
    rules = [f"{n}: => h{i}" for i, n in enumerate(names)]
    sups = ["r1 > r2", "_x > R_3b", "r2 > _x", "rä > r1", "1r > r2", "r1 > r2 > _x", "r1 >  r2",
            "r1 > r2\r", "r1 > pred", "input > r2", "r1 > r2 ", " r1 > r2"]
    text = "\n".join(rules + sups) + "\n"
    fast, fd = parse_module(text, "s.ddl")
    raw = ast.raw_statements(fast)  # (before .statements builds the nodes)
    got = [s[1] for s in raw if s.__class__ is ast.PlainSup]
    assert got == [5, 6, 7]
    slow, sd = parse_module(text, "s.ddl", fast=False)
    assert deep(fast.statements) == deep(slow.statements) and fd == sd
