"""The fast path of the parser gives the same AST as the Lark grammar, spans included.

``syntax.parse_line_fast`` builds the AST of plain rule, fact and superiority lines with regular
expressions; on any line it accepts, the Lark grammar (``parse_line``) must give the same nodes
and the same spans and no diagnostic.  Lines are generated from the grammar's tokens, with
random white space, then mutated (tokens dropped, doubled, swapped, replaced).
"""

from __future__ import annotations

import dataclasses

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ddlc.lang.plain import parse_line_fast
from ddlc.lang.syntax import parse_line, parse_module


def deep(o):
    """A node as nested tuples, spans included (the AST's equality leaves spans out)."""
    if dataclasses.is_dataclass(o):
        return (type(o).__name__,) + tuple(deep(getattr(o, f.name)) for f in dataclasses.fields(o))
    if isinstance(o, tuple):
        return tuple(deep(x) for x in o)
    return o


ws = st.sampled_from(["", " ", "  ", "\t", " \t "])
ident = st.sampled_from(["a", "b1", "p_q", "X", "Y2", "_z", "R1", "r10", "in_cell", "O", "P", "x",
                         "pred", "domain", "input", "includes", "conflicts", "domain_x", "aPred"])
integer = st.one_of(st.integers(-999, 999).map(str), st.sampled_from(["9" * 18, "-" + "9" * 18,
                                                                      "9" * 19, "007", "-0"]))
term = st.one_of(ident, integer)
neg = st.sampled_from(["~", "¬", "-"])
modal = st.sampled_from(["[O]", "[P]", "[F]", "[ O ]", "[o]"])
arrow = st.sampled_from(["->", "=>", "~>", "→", "⇒", "⇝", "=", ">"])


@st.composite
def atom(draw):
    name = draw(ident)
    if draw(st.booleans()):
        return name
    args = draw(st.lists(term, min_size=1, max_size=3))
    sep = draw(ws) + "," + draw(ws)
    return name + draw(st.sampled_from(["(", " (", "( "])) + sep.join(args) + draw(ws) + ")"


@st.composite
def literal(draw):
    return (draw(neg) + draw(ws) if draw(st.booleans()) else "") + draw(atom())


@st.composite
def elem(draw):
    k = draw(st.integers(0, 2))
    if k == 0:
        return draw(literal())
    pre = draw(neg) + draw(ws) if k == 2 else ""
    return pre + draw(modal) + draw(ws) + draw(literal())


@st.composite
def rule_line(draw):
    body = (draw(ws) + "," + draw(ws)).join(draw(st.lists(elem(), max_size=3)))
    head = draw(literal())
    if draw(st.integers(0, 5)) == 0:
        head += " (x) " + draw(literal())
    mode = draw(modal) + draw(ws) if draw(st.booleans()) else ""
    return (draw(ws) + draw(ident) + draw(ws) + ":" + draw(ws) + body + draw(ws) + draw(arrow)
            + draw(ws) + mode + head + draw(st.sampled_from(["", ".", " . ", " "])))


@st.composite
def other_line(draw):
    k = draw(st.integers(0, 2))
    if k == 0:
        return draw(ws) + ">>" + draw(ws) + draw(literal()) + draw(st.sampled_from(["", ".", " ."]))
    if k == 1:
        return (draw(ws) + draw(ident) + draw(ws) + draw(st.sampled_from([">", "<", ">>"])) + draw(ws)
                + draw(ident) + draw(st.sampled_from(["", ".", " . "])))
    return "conflict " + draw(literal()) + ", " + draw(literal())


line = st.one_of(rule_line(), other_line())


@st.composite
def mutated(draw):
    text = draw(line)
    for _ in range(draw(st.integers(0, 3))):
        if not text:
            break
        i = draw(st.integers(0, len(text) - 1))
        j = draw(st.integers(i, min(len(text), i + 4)))
        op = draw(st.integers(0, 3))
        if op == 0:
            text = text[:i] + text[j:]
        elif op == 1:
            text = text[:i] + text[i:j] * 2 + text[j:]
        elif op == 2:
            text = text[:i] + draw(st.sampled_from(list("(),:.~-[]<> \t\u00a0\ufeff0aZ_"))) + text[i:]
        else:
            text = text[:i] + text[j:] + text[i:j]
    return text


def agree(code: str) -> bool:
    fast = parse_line_fast(code, "f.ddl", 7)
    if fast is None:
        return False
    node, diags = parse_line(code, "f.ddl", 7)
    assert diags == [], (code, diags)
    assert deep(fast) == deep(node), code
    return True


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(line)
def test_fast_path_agrees_with_lark_on_generated_lines(code):
    agree(code)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_fast_path_agrees_with_lark_on_mutated_lines(code):
    agree(code)


def test_fast_path_takes_the_common_lines():
    taken = ["r1: a, ~b(X, 1), [O]c, ~[P]d(-3) => [O] e(X).", ">> ~ p(a)", "r1>r2", " a < b .",
             "r2: -> x", "r: ~ [O] q => p", "t: => ¬ q(Y, 12)", "r9: a, b1, in_cell => c",
             "r9: a,b, c => c", "r9: a, ~b, c(1) => c", "  x >  y"]
    assert all(agree(c) for c in taken)
    left = ["r: a => b (x) c", "domain d = 0..3", "pred p(d)", "r: pred => a", "r: p (a) => b",
            "r: a => b(" + "1" * 19 + ")", "r: A => b", "r: a =>", "@source x", "r: a\u00a0=> b"]
    assert not any(parse_line_fast(c, "f", 1) for c in left)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(mutated(), st.sampled_from(["", "# c", "@source \"s\"", "r: a => b  % x"])),
                max_size=12))
def test_whole_files_parse_the_same_with_and_without_the_fast_path(lines):
    text = "\n".join(lines) + "\n"
    fast_m, fast_d = parse_module(text, "f.ddl")
    slow_m, slow_d = parse_module(text, "f.ddl", fast=False)
    assert deep(fast_m) == deep(slow_m)
    assert fast_d == slow_d
