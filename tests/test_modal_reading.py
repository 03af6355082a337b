"""One reading of every modal operator (issue 26, "wrong answers" item 1).

Inside ``[O]``, ``[P]`` and ``[F]`` only spaces and tabs may stand.  Every modal the grammar
accepts is read the same by the fast path, the Lark grammar, both engines and ``ddlc check``
(the same AST, the same conclusions, the same warnings as the canonical spelling); any other
white space there (``\\v``, ``\\f``, ``\\r``, NBSP, U+2028, U+3000, NEL) is E001 with a message
naming the character, in a body, a head and a query, and nothing raises a KeyError.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from engines import engine_params
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fastpath import deep

from ddlc.errors import DdlcError
from ddlc.lang.lawset import analyse
from ddlc.lang.syntax import parse_module, parse_query
from ddlc.reason import Reasoner

REFUSED = ["\v", "\f", "\r", "\xa0", "\u2028", "\u3000", "\x85"]

ws = st.text(alphabet=" \t", max_size=3)


@st.composite
def spelt(draw, letter: str) -> str:
    """``[letter]`` with random spaces and tabs inside the brackets."""
    return "[" + draw(ws) + letter + draw(ws) + "]"


def _lawset(m1: str, m2: str, m3: str, m4: str) -> str:
    # a head modal (m1, m4), a modal and a negated modal body element (m2, m3)
    return (">> a\n>> e\n"
            f"r1: a => {m1} b\n"
            f"r2: {m2} b => {m4} c\n"
            f"r3: e, ~{m3} d => {m1} ~f\n"
            "r4: a => [P] d\n")


def _analyse(text: str):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "law.ddl"
        p.write_text(text, encoding="utf-8")
        return analyse(p)


def _summary(law) -> list[tuple]:
    return [(d.code, d.span.line if d.span else 0, d.message) for d in law.diagnostics]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(letters=st.tuples(*[st.sampled_from("OPF")] * 4), data=st.data())
def test_every_accepted_modal_reads_as_its_letter(letters: tuple[str, ...], data) -> None:
    canonical = _lawset(*(f"[{x}]" for x in letters))
    spaced = _lawset(*(data.draw(spelt(x)) for x in letters))
    fast, d1 = parse_module(spaced)
    lark, d2 = parse_module(spaced, fast=False)
    assert d1 == d2 == []
    assert deep(fast) == deep(lark)  # spans included
    want = _analyse(canonical)
    got = _analyse(spaced)
    assert want.ok and got.ok
    assert got.theory == want.theory
    # ddlc check: the same warnings, for the same rules
    assert [(c, ln) for c, ln, _ in _summary(got)] == [(c, ln) for c, ln, _ in _summary(want)]
    for engine in ("native", "clingo"):
        a = Reasoner(got, engine=engine).reason([]).proved
        b = Reasoner(want, engine=engine).reason([]).proved
        assert dict(a.items()) == dict(b.items())
    for x in letters:
        assert parse_query(data.draw(spelt(x)) + " b") == parse_query(f"[{x}]b")


@pytest.mark.parametrize("engine", engine_params())
@pytest.mark.parametrize("ch", REFUSED, ids=lambda c: f"U+{ord(c):04X}")
@pytest.mark.parametrize("where", ["body", "head", "negated"])
def test_other_white_space_in_a_modal_is_e001(ch: str, where: str, engine: str) -> None:
    bad = f"[{ch}F]"
    text = {"body": f">> a\nr1: {bad} b => c\n",
            "head": f">> a\nr1: a => {bad} b\n",
            "negated": f">> a\nr1: a, ~{bad} b => c\n"}[where]
    for fast in (True, False):
        _, diags = parse_module(text, fast=fast)
        assert [d.code for d in diags] == ["E001"]
        assert f"U+{ord(ch):04X}" in diags[0].message and "only spaces and tabs" in diags[0].message
        assert diags[0].span.line == 2
    law = _analyse(text)  # grounding and ddlc check run on the rest: no KeyError
    assert not law.ok and [d.code for d in law.diagnostics if d.is_error] == ["E001"]
    assert all(r.mode in (None, "O", "P") for r in law.theory.rules)
    assert Reasoner(law.theory, engine=engine).reason([]).tags("a") == {"+D", "+d"}
    with pytest.raises(DdlcError, match="only spaces and tabs"):
        parse_query(f"~{bad} b")
