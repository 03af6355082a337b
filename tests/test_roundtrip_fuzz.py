"""Properties of the language front end: parse(print(ast)) == ast, and no input crashes it."""

from __future__ import annotations

import string
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ddlc.lang import ast, printer
from ddlc.lang.lawset import analyse
from ddlc.lang.syntax import parse_module

RESERVED = {"domain", "pred", "input", "include", "conflict", "x"}
lower = st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True).filter(lambda s: s not in RESERVED)
upper = st.from_regex(r"[A-Z][A-Za-z0-9_]{0,4}", fullmatch=True)
label = st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,5}", fullmatch=True).filter(lambda s: s not in RESERVED)
term = st.one_of(lower.map(ast.Const), st.integers(-50, 50).map(ast.Const), upper.map(ast.Var))
atom = st.builds(ast.Atom, lower, st.lists(term, max_size=3).map(tuple))
literal = st.builds(ast.Literal, atom, st.booleans())
body_elem = st.one_of(
    st.builds(ast.BodyElem, literal),
    st.builds(ast.BodyElem, literal, st.sampled_from(["O", "P", "F"]), st.booleans()),
)
text = st.text(alphabet=string.ascii_letters + string.digits + " .,:;!?()[]#%'\\\"-", max_size=30)
annotation = st.one_of(
    st.builds(ast.Annotation, lower, st.none(), st.just(False)),
    st.builds(ast.Annotation, lower, lower, st.just(False)),
    st.builds(ast.Annotation, lower, text, st.just(True)),
)
comment = st.one_of(st.none(), st.from_regex(r"[#%][ a-z0-9]{0,10}", fullmatch=True).map(str.rstrip))


@st.composite
def rules(draw):
    kind = draw(st.sampled_from(["strict", "defeasible", "defeater"]))
    mode = draw(st.sampled_from([None, "O", "P", "F"]))
    n_head = draw(st.integers(1, 3)) if mode == "O" else 1
    return ast.Rule(draw(label), kind, tuple(draw(st.lists(body_elem, max_size=3))), mode,
                    tuple(draw(st.lists(literal, min_size=n_head, max_size=n_head))),
                    tuple(draw(st.lists(annotation, max_size=2))), draw(comment))


statement = st.one_of(
    rules(),
    st.builds(ast.Fact, literal, comment),
    st.builds(ast.Superiority, label, label, comment),
    st.builds(ast.Conflict, st.lists(literal, min_size=2, max_size=3).map(tuple), comment),
    st.builds(lambda n, lo, k, c: ast.Domain(n, None, lo, lo + k, c), lower, st.integers(-5, 5),
              st.integers(0, 9), comment),
    st.builds(lambda n, vs, c: ast.Domain(n, tuple(ast.Const(v) for v in dict.fromkeys(vs)), None, None, c),
              lower, st.lists(st.one_of(lower, st.integers(0, 9)), min_size=1, max_size=4), comment),
    st.builds(ast.PredDecl, st.lists(st.builds(ast.Signature, lower, st.lists(lower, max_size=2).map(tuple)),
                                     min_size=1, max_size=3).map(tuple), st.booleans(), comment),
    st.builds(ast.Include, st.from_regex(r"[a-z/]{1,8}\.ddl", fullmatch=True), comment),
    st.from_regex(r"[#%][ a-z0-9]{0,10}", fullmatch=True).map(lambda t: ast.Comment(t.rstrip())),
)


def _normalise(stmts: list[ast.Statement]) -> tuple[ast.Statement, ...]:
    """Blank lines collapse and are trimmed at the ends, as the parser does."""
    out: list[ast.Statement] = []
    for s in stmts:
        if isinstance(s, ast.Blank) and (not out or isinstance(out[-1], ast.Blank)):
            continue
        out.append(s)
    while out and isinstance(out[-1], ast.Blank):
        out.pop()
    return tuple(out)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(statement, st.just(ast.Blank())), max_size=12))
def test_print_then_parse_is_identity(stmts):
    m = ast.Module("gen.ddl", _normalise(stmts))
    text = printer.module(m)
    back, diags = parse_module(text, "gen.ddl")
    assert [d for d in diags if d.code == "E001"] == [], (text, diags)
    assert back == m, text
    assert printer.module(back) == text  # the canonical form is a fixed point


def test_shipped_lawsets_are_canonical():
    root = Path(__file__).resolve().parent.parent / "lawsets"
    for p in sorted(root.glob("*.ddl")):
        text = p.read_text()
        m, _ = parse_module(text, str(p))
        assert printer.module(m) == text, p


@settings(max_examples=150, deadline=None)
@given(st.text(max_size=300))
def test_arbitrary_text_never_crashes(tmp_path_factory, junk):
    p = tmp_path_factory.mktemp("fuzz") / "junk.ddl"
    p.write_bytes(junk.encode("utf-8", "surrogatepass"))
    law = analyse(p)  # must not raise
    for d in law.diagnostics:
        assert d.code and d.message


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=300))
def test_binary_junk_never_crashes(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("bin") / "junk.ddl"
    p.write_bytes(data)
    analyse(p)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.sampled_from(["R1:", "a", "~", "[O]", "=>", "->", "~>", "(x)", ",", ">>", "(", ")",
                                 "R1 > R2", "@source", '"s"', "domain d = 0..2", "p(X)", "\n", "."]),
                max_size=30))
def test_token_soup_never_crashes(tmp_path_factory, toks):
    p = tmp_path_factory.mktemp("soup") / "soup.ddl"
    p.write_text(" ".join(toks))
    analyse(p)


def test_ten_megabyte_line(tmp_path):
    p = tmp_path / "big.ddl"
    p.write_text("R1: " + "a, " * 3_500_000 + "=> b => c\n")
    law = analyse(p)
    assert [d.code for d in law.diagnostics if d.is_error] == ["E001"]
    assert law.diagnostics[0].span.line == 1 and "limit" in law.diagnostics[0].message
    # the rest of the file is still read
    p.write_text("R1: " + "a, " * 3_500_000 + "=> b\nR2: c => d\n")
    law = analyse(p)
    assert [r.label for r in law.theory.rules] == ["R2"]


def test_include_cycle_is_an_error_not_a_hang(tmp_path):
    (tmp_path / "a.ddl").write_text('include "b.ddl"\nR1: x => y\n')
    (tmp_path / "b.ddl").write_text('include "a.ddl"\nR2: y => z\n')
    law = analyse(tmp_path / "a.ddl")
    assert [d.code for d in law.diagnostics if d.is_error] == ["E004"]
    assert {r.label for r in law.theory.rules} == {"R1", "R2"}
