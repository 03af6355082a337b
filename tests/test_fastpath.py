"""The fast path of the parser gives the same AST as the Lark grammar, spans included.

``plain.parse_line_fast`` builds the AST of rule (⊗ chains included), fact, superiority,
``@annotation``, ``domain``, ``pred``, ``input``, ``conflict`` and ``include`` lines with regular
expressions; on any line it accepts, the Lark grammar (``parse_line``) must give the same nodes
and the same spans and no diagnostic.  Lines are generated from the grammar's tokens, with
random white space, then mutated (tokens dropped, doubled, swapped, replaced); every .ddl file
of the repository parses to the same module, and every line of a shipped lawset takes the fast
path.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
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
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2]))):
        head += draw(st.sampled_from([" (x) ", "\t(x)", " (x)", "(x) ", "⊗", " ⊗ ", " ( x) "]))
        head += draw(literal())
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


dot = st.sampled_from(["", ".", " .", " . ", "  "])
word = st.sampled_from(["domain", "pred", "input", "conflict", "include", "domains", "Domain", "@"])
string = st.sampled_from(['"a"', '""', '"The cube, on the grid."', '"x \\"y\\" z"', '"back\\\\"', '"%# in"',
                          '"a', '"p(x) => q"'])
bare = st.sampled_from(["cells", "W201", "stay_on_grid", "two words here ", "x.", "a\"b", "domain", "pred",
                        ".", "..", "(x)", "{", "9z", "a\tb", "~neg", "-1", "é"])


@st.composite
def annotation_line(draw):
    value = draw(st.sampled_from(["", " ", "\t"])) if draw(st.integers(0, 3)) == 0 else (
        draw(st.sampled_from([" ", "  ", "\t", ""])) + draw(st.one_of(string, bare)))
    return draw(ws) + "@" + draw(st.sampled_from(["", " "])) + draw(ident) + value + draw(dot)


@st.composite
def domain_line(draw):
    if draw(st.booleans()):
        spec = draw(integer) + draw(ws) + ".." + draw(ws) + draw(integer)
    else:
        terms = draw(st.lists(term, min_size=1, max_size=4))
        spec = "{" + draw(ws) + (draw(ws) + "," + draw(ws)).join(terms) + draw(ws) + "}"
    return (draw(ws) + draw(st.sampled_from(["domain ", "domain\t", "domain  "])) + draw(ident) + draw(ws)
            + "=" + draw(ws) + spec + draw(dot))


@st.composite
def signature(draw):
    name = draw(ident)
    if draw(st.booleans()):
        return name
    doms = (draw(ws) + "," + draw(ws)).join(draw(st.lists(ident, min_size=1, max_size=3)))
    return name + draw(st.sampled_from(["(", " (", "( ", "\t("])) + doms + draw(ws) + ")"


@st.composite
def decl_line(draw):
    k = draw(st.integers(0, 2))
    if k == 0:
        sigs = (draw(ws) + "," + draw(ws)).join(draw(st.lists(signature(), min_size=1, max_size=3)))
        kw = draw(st.sampled_from(["pred", "input"])) + draw(st.sampled_from([" ", "\t", "  "]))
        return draw(ws) + kw + sigs + draw(dot)
    if k == 1:
        lits = (draw(ws) + "," + draw(ws)).join(draw(st.lists(literal(), min_size=2, max_size=4)))
        return draw(ws) + "conflict" + draw(st.sampled_from([" ", "\t", "  "])) + lits + draw(dot)
    return draw(ws) + "include" + draw(st.sampled_from([" ", "\t", ""])) + draw(string) + draw(dot)


@st.composite
def keyword_line(draw):
    """A declaration's first word before any other line's text (a keyword where a name stands)."""
    rest = draw(st.one_of(rule_line(), decl_line(), domain_line()))
    return draw(word) + draw(st.sampled_from([" ", ""])) + rest


@st.composite
def chain_line(draw):
    """A compensation chain most of whose parts the fast path takes (``rule_line`` mixes in
    arrows and operators the grammar refuses)."""
    name = st.sampled_from(["a", "in_cell", "exit_cell", "b2", "pred", "x"])
    lit = st.tuples(st.sampled_from(["", "~", "- ", "¬"]), name,
                    st.sampled_from(["", "(4)", "(X)", "(a, -1)", "(x)", " (x)"])).map("".join)
    ops = st.sampled_from([" (x) ", "\t(x)\t", " (x)", "⊗", " ⊗ ", "  (x)  "])
    head = draw(lit) + "".join(draw(ops) + draw(lit) for _ in range(draw(st.integers(1, 3))))
    return (draw(ws) + draw(st.sampled_from(["R10", "z", "O"])) + ": " + draw(lit) + draw(ws)
            + draw(st.sampled_from(["=>", "->", "~>", "⇒"])) + draw(ws)
            + draw(st.sampled_from(["", "[O] ", "[P]", "[F]\t"])) + head + draw(dot))


line = st.one_of(rule_line(), chain_line(), other_line(), annotation_line(), domain_line(), decl_line(),
                 keyword_line())


CHARS = list('(),:.~-[]<>{}=@"\\⊗ \t\u00a0\ufeff\f0aZ_')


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
            text = text[:i] + draw(st.sampled_from(CHARS)) + text[i:]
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


@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(line)
def test_fast_path_agrees_with_lark_on_generated_lines(code):
    agree(code)


@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_fast_path_agrees_with_lark_on_mutated_lines(code):
    agree(code)


def test_fast_path_takes_the_common_lines():
    taken = ["r1: a, ~b(X, 1), [O]c, ~[P]d(-3) => [O] e(X).", ">> ~ p(a)", "r1>r2", " a < b .",
             "r2: -> x", "r: ~ [O] q => p", "t: => ¬ q(Y, 12)", "r9: a, b1, in_cell => c",
             "r9: a,b, c => c", "r9: a, ~b, c(1) => c", "  x >  y",
             "r: a => b (x) c", "R10: cube => [O] ~in_cell(4) (x) exit_cell(4)", "r: a => b⊗~c(1) ⊗ d.",
             "domain d = 0..3", "domain colour = {white, yellow, 3}", " domain\tc = { a } .",
             "pred p(d)", "input cube, sign(colour), in_cell( cell ) .", "pred P(d, e), q",
             "conflict sign(green), ~ sign(red)", "conflict a,b,c(X)", 'include "other.ddl"',
             "@source x", '@source "The centre cell (cell 4) is off-limits."', "@allow W201", "@ name  a b  ",
             '@k "a \\"q\\" b" .', "@flag"]
    assert all(agree(c) for c in taken)
    left = ["r: pred => a", "r: p (a) => b", "r: a => b(" + "1" * 19 + ")", "r: A => b", "r: a =>",
            "r: a\u00a0=> b", "r: a => b(x) c", "domain d = {X}", "domain d = 0..9999999999999999999",
            "domain pred = 0..1", "pred input", "conflict a", "@name domain", "@name .", '@x "y" z',
            "domaind = 0..3", 'include x']
    assert not any(parse_line_fast(c, "f", 1) for c in left)


FILE_LINES = ["", "# c", '@source "s"', "r: a => b  % x", "@name n  # c", '@source "s # t" % c',
              "domain d = 0..3 # c", "r: a => b (x) c  # c", "@allow W201"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(mutated(), st.sampled_from(FILE_LINES)), max_size=12))
def test_whole_files_parse_the_same_with_and_without_the_fast_path(lines):
    text = "\n".join(lines) + "\n"
    fast_m, fast_d = parse_module(text, "f.ddl")
    slow_m, slow_d = parse_module(text, "f.ddl", fast=False)
    assert deep(fast_m) == deep(slow_m)
    assert fast_d == slow_d


ROOT = Path(__file__).resolve().parents[1]
DDL_FILES = sorted(p.relative_to(ROOT).as_posix() for p in ROOT.glob("**/*.ddl")
                   if ".venv" not in p.parts and "node_modules" not in p.parts)
SHIPPED = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "lawsets").glob("*.ddl"))


@pytest.mark.parametrize("rel", DDL_FILES)
def test_every_ddl_file_parses_the_same_with_and_without_the_fast_path(rel):
    text = (ROOT / rel).read_text(encoding="utf-8")
    fast_m, fast_d = parse_module(text, rel)
    slow_m, slow_d = parse_module(text, rel, fast=False)
    assert deep(fast_m) == deep(slow_m)
    assert fast_d == slow_d


@pytest.mark.parametrize("rel", SHIPPED)
def test_every_line_of_a_shipped_lawset_takes_the_fast_path(rel):
    """What lets ``ddlc reason lawsets/...`` run without Lark (tests/test_lazy_grammar.py)."""
    from ddlc.lang.syntax import split_comment

    for lineno, raw in enumerate((ROOT / rel).read_text(encoding="utf-8").splitlines(), start=1):
        code, _ = split_comment(raw)
        if code.strip():
            assert agree(code), f"{rel}:{lineno}: {code!r} goes to Lark"


def test_the_shipped_lawsets_and_the_examples_are_found():
    assert len(SHIPPED) >= 4 and "lawsets/paper.ddl" in SHIPPED
    assert {"tests/golden/includes.ddl", "tests/golden/typos.ddl"} <= set(DDL_FILES)


def test_bad_declaration_lines_keep_the_grammars_errors():
    """A line the fast path refuses is Lark's to read: the same E001 (file, line, column, what
    was expected) with the fast path as without it."""
    bad = ["domain d = 0..", "pred p(", "input a,", "@", "conflict a", "include x", "R10: a => b (x)",
           "domain d = {X}", "@x \"y\" z", "domain d = 0..99999999999999999999"]
    text = "\n".join(bad) + "\n"
    fast_m, fast_d = parse_module(text, "bad.ddl")
    slow_m, slow_d = parse_module(text, "bad.ddl", fast=False)
    assert fast_d == slow_d and deep(fast_m) == deep(slow_m)
    assert [d.span.line for d in fast_d] == list(range(1, len(bad) + 1))
    assert all(d.span.path == "bad.ddl" for d in fast_d)
    assert all(d.expected for d in fast_d if d.message.startswith("unexpected")), fast_d
