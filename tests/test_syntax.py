"""Parser unit tests: every construct of section 1 of ddl-semantics.md."""

from __future__ import annotations

import pytest

from ddlc.errors import DdlcError
from ddlc.lang import ast
from ddlc.lang.syntax import parse_ground_literal, parse_module, parse_query, split_comment
from ddlc.lang.theory import GBody, GLit


def one(text: str):
    m, diags = parse_module(text, "t.ddl")
    assert [d for d in diags if d.is_error] == [], diags
    stmts = [s for s in m.statements if not isinstance(s, ast.Comment | ast.Blank)]
    assert len(stmts) == 1, stmts
    return stmts[0]


def test_fact_forms():
    f = one(">> sign(yellow)")
    assert isinstance(f, ast.Fact)
    assert f.literal.atom == ast.Atom("sign", (ast.Const("yellow"),))
    assert one(">> ~raining.").literal.negated
    assert one(">> ¬raining").literal.negated
    assert one(">> -raining").literal.negated


@pytest.mark.parametrize("arrow,kind", [("->", "strict"), ("→", "strict"), ("=>", "defeasible"),
                                        ("⇒", "defeasible"), ("~>", "defeater"), ("⇝", "defeater")])
def test_arrows(arrow, kind):
    r = one(f"r1: a, b {arrow} c")
    assert r.kind == kind and r.label == "r1" and len(r.body) == 2


def test_modes_and_chain():
    r = one("R10: cube => [O] ~in_cell(4) (x) exit_cell(4)")
    assert r.mode == "O" and [str(h) for h in r.head] == ["~in_cell(4)", "exit_cell(4)"]
    r = one("R10: cube ⇒ [O] ~in_cell(4) ⊗ exit_cell(4) ⊗ pay")
    assert len(r.head) == 3
    assert one("R4: sign(green) => [P] in_cell(4)").mode == "P"
    assert one("R: x => [F] y").mode == "F"


def test_chain_operator_is_not_a_predicate_argument():
    r = one("R1: a => p(x) (x) q(x)")
    assert [str(h) for h in r.head] == ["p(x)", "q(x)"]
    assert one("R1: a => p(x)").head[0].atom.args == (ast.Const("x"),)


def test_body_modal_literals():
    r = one("R9: ~[O] in_cell(4), [O]~in_cell(4), [P]a, ~[P]~b, [F]c, ¬[O]d => [O] ~moving")
    got = [(b.modal, b.modal_negated, str(b.literal)) for b in r.body]
    assert got == [("O", True, "in_cell(4)"), ("O", False, "~in_cell(4)"), ("P", False, "a"),
                   ("P", True, "~b"), ("F", False, "c"), ("O", True, "d")]


def test_terms_variables_constants_integers():
    r = one("R8: goal_cell(N), at(X, home, -3) => [O] in_cell(N)")
    args = r.body[1].literal.atom.args
    assert args == (ast.Var("X"), ast.Const("home"), ast.Const(-3))


def test_superiority_both_directions():
    a = one("R4 > R2")
    b = one("R2 < R4")
    assert (a.stronger, a.weaker) == (b.stronger, b.weaker) == ("R4", "R2")


def test_declarations():
    d = one("domain cell = 0..8")
    assert [c.value for c in d.members()] == list(range(9))
    d = one("domain colour = {white, yellow, 3}")
    assert [c.value for c in d.members()] == ["white", "yellow", 3]
    p = one("input sign(colour), cube, at(cell, cell)")
    assert p.is_input and [str(s) for s in p.signatures] == ["sign(colour)", "cube", "at(cell, cell)"]
    assert not one("pred exit_cell(cell)").is_input
    assert one('include "other.ddl"').path == "other.ddl"
    c = one("conflict sign(green), sign(red), sign(white)")
    assert len(c.literals) == 3


def test_annotations_attach_to_next_rule_and_comments_are_kept():
    m, diags = parse_module('@name no_centre\n@source "Art. 4 # not a comment"\n'
                            '# between\nR2: cube => [O] ~in_cell(4)  % trailing\n', "t.ddl")
    assert not diags
    rule = m.rules()[0]
    assert [(a.key, a.value, a.quoted) for a in rule.annotations] == [
        ("name", "no_centre", False), ("source", "Art. 4 # not a comment", True)]
    assert rule.comment == "% trailing"
    assert isinstance(m.statements[0], ast.Comment) and m.statements[0].text == "# between"


def test_split_comment_respects_strings():
    assert split_comment('@source "a # b" # c') == ('@source "a # b" ', "# c")
    assert split_comment("R1: a => b") == ("R1: a => b", None)


def test_every_syntax_error_of_a_file_with_position_and_expected():
    text = "R1: a => b\nR2 a => b\nR3: a => => b\n>> p(X\nR4: a => b\n"
    m, diags = parse_module(text, "bad.ddl")
    errs = [(d.code, d.span.line) for d in diags]
    assert errs == [("E001", 2), ("E001", 3), ("E001", 4)]
    assert diags[0].span.col == 4 and "':'" in diags[0].expected
    assert "a name" in diags[1].expected
    assert [r.label for r in m.rules()] == ["R1", "R4"]  # the good lines still parse


def test_uppercase_predicate_is_an_error():
    _, diags = parse_module("R1: Cube => b\n", "t.ddl")
    assert [d.code for d in diags] == ["E112"]


def test_ground_literal_and_query_api():
    assert parse_ground_literal("sign(red)") == GLit("sign(red)")
    assert parse_ground_literal(">> ~at(1, 2).") == GLit("at(1,2)", True)
    assert parse_query("[F]in_cell(4)") == GBody(GLit("in_cell(4)", True), "O", False)
    assert parse_query("~[P] x") == GBody(GLit("x"), "P", True)
    with pytest.raises(DdlcError, match="not ground"):
        parse_ground_literal("in_cell(N)")
    with pytest.raises(DdlcError, match="expected"):
        parse_ground_literal("in_cell(4")


def test_node_repr_is_the_one_dataclass_generates() -> None:
    """Every node class's repr (written once in ast._Node) is what ``dataclass`` generates for
    the same fields: a twin class made by ``dataclasses.make_dataclass`` with ``repr=True`` is
    the reference, for every node of a lawset that has each kind of statement."""
    import dataclasses

    text = ('domain d = 1..3\ndomain c = {red, green}\npred p(d)\ninput q(d)\ninclude "x.ddl"\n'
            "conflict a, b\n>> a\n@name n\nR5b: q(Y), ~[O]p(Y) => [O] ~in(Y)  # why\nr2 > R5b\n\n"
            "% a comment\n")
    m, _ = parse_module(text, "f.ddl", fast=False)
    twins: dict[type, type] = {}

    def reference(node: object) -> str:
        cls = type(node)
        if cls not in twins:
            twins[cls] = dataclasses.make_dataclass(
                cls.__qualname__, [(f.name, object, dataclasses.field(repr=f.repr))
                                   for f in dataclasses.fields(cls)], repr=True)
        shown = {f.name: getattr(node, f.name) for f in dataclasses.fields(cls)}
        # nested nodes print through their own (tested) repr, as in the generated one
        return repr(twins[cls](**shown))

    seen: set[str] = set()
    stack: list[object] = [m, *m.statements]
    while stack:
        node = stack.pop()
        if dataclasses.is_dataclass(node):
            assert repr(node) == reference(node)
            seen.add(type(node).__name__)
            stack.extend(getattr(node, f.name) for f in dataclasses.fields(node))
        elif isinstance(node, tuple):
            stack.extend(node)
    assert {"Module", "Domain", "PredDecl", "Signature", "Include", "Conflict", "Fact", "Rule",
            "Annotation", "BodyElem", "Literal", "Atom", "Var", "Const", "Superiority",
            "Comment", "Blank"} <= seen
