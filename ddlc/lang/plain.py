"""The parser's fast path: lawset lines read without the Lark grammar.

Every line kind of the shipped lawsets (rules, ⊗ chains included, facts, superiorities,
``@annotations``, ``domain``, ``pred``, ``input``, ``conflict`` and ``include`` lines) is matched by
a compiled regular expression that builds the AST directly (no token stream, no parse tree), with
the same nodes and the same spans as the Lark grammar (``grammars/ddl.lark``,
:mod:`ddlc.lang.syntax`).  Anything a pattern does not recognise in full (unusual white space, a
reserved word where a name stands, an integer of too many digits, a syntax error) gives None and
goes to the Lark parser, which stays the grammar of record and the source of every error message.
tests/test_fastpath.py checks with hypothesis that both give the same AST, spans included.
"""

from __future__ import annotations

import functools
import re
import sys

from ddlc.lang import ast

#: Integers have at most this many digits (a clean E001 beyond, never Python's 4300-digit error).
MAX_INT_DIGITS = 18

_ESCAPE = r'\\(["\\])'


def unquote(s: str) -> str:
    """The text of a STRING token (``"a \\"b\\""`` -> ``a "b"``)."""
    return _re(_ESCAPE).sub(r"\1", s[1:-1])


_WS = r"[ \t]*"
_ID = r"[A-Za-z_][A-Za-z0-9_]*"
_PRED = r"[a-z][A-Za-z0-9_]*"
_TERM = rf"(?:[A-Za-z_][A-Za-z0-9_]*|-?[0-9]{{1,{MAX_INT_DIGITS}}})"
_ARGS = rf"\({_WS}{_TERM}(?:{_WS},{_WS}{_TERM})*{_WS}\)"
_NEG = r"[~¬-]"
_MOD = r"\[[OPF]\]"
_LIT = rf"(?:{_NEG}{_WS})?{_PRED}(?:{_ARGS})?"
_ELEM = rf"(?:(?:{_NEG}{_WS})?{_MOD}{_WS})?{_LIT}"
_END = rf"{_WS}\.?{_WS}"
# a literal with its parts captured: (literal (negation) (predicate) (arguments))
_CLIT = rf"((?:({_NEG}){_WS})?({_PRED})({_ARGS})?)"
#: the chain operator: "(x)" only after white space (the grammar's OTIMES), or "⊗"
_OTIMES = rf"(?:[ \t]+\(x\)|{_WS}⊗){_WS}"
_RULE = (rf"{_WS}({_ID}){_WS}:{_WS}((?:{_ELEM}(?:{_WS},{_WS}{_ELEM})*)?){_WS}(->|=>|~>|→|⇒|⇝){_WS}"
         rf"(?:({_MOD}){_WS})?{_CLIT}")
_FAST_RULE = rf"{_RULE}{_END}"
#: a rule whose head is a compensation chain (group 9: the chain after the first literal)
_CHAIN_RULE = rf"{_RULE}((?:{_OTIMES}{_LIT})+){_END}"
_CHAIN = rf"{_OTIMES}{_CLIT}"
#: a pattern compiled on first use (every pattern of this module but the PLAIN_ ones below): a
#: lawset of the printer's lines (the benchmark families) needs none of them, and compiling
#: them all costs about 3 ms in every process
_re = functools.cache(re.compile)
_FAST_FACT = rf"{_WS}>>{_WS}{_CLIT}{_END}"
_FAST_SUP = rf"{_WS}({_ID}){_WS}([<>]){_WS}({_ID}){_END}"
_FAST_ELEM = rf"(?:({_NEG}){_WS})?(?:({_MOD}){_WS})?(?:({_NEG}){_WS})?({_PRED})(?:\(([^)]*)\))?"
#: a body of plain predicates without arguments, in the printer's layout ("a, b, c")
_SIMPLE_BODY = rf"{_PRED}(?:, {_PRED})*"
_FAST_TERM = r"[A-Za-z_][A-Za-z0-9_]*|-?[0-9]+"
#: a reserved word standing as a word (the pattern; ``_re(RESERVED)`` compiles it)
RESERVED = r"\b(?:domain|pred|input|include|conflict)\b"
KINDS = {"->": "strict", "→": "strict", "=>": "defeasible", "⇒": "defeasible",
          "~>": "defeater", "⇝": "defeater"}
_Span, _intern = ast.Span, sys.intern
_Atom, _Literal, _BodyElem, _Const, _Var = ast.Atom, ast.Literal, ast.BodyElem, ast.Const, ast.Var
_Rule = ast.Rule


def _fast_args(argtext: str) -> tuple[ast.Term, ...]:
    terms: list[ast.Term] = []
    for t in _re(_FAST_TERM).finditer(argtext):
        v = t.group()
        c = v[0]
        if c.isdigit() or c == "-":
            terms.append(_Const(int(v)))
        elif c.isupper() or c == "_":
            terms.append(_Var(v))
        else:
            terms.append(_Const(v))
    return tuple(terms)


def _fast_elem(m: re.Match, path: str, lineno: int) -> ast.BodyElem:
    """A body element from a match of ``_FAST_ELEM``."""
    neg1, modal, neg2, pred, argtext = m.groups()
    end = m.end() + 1
    aspan = _Span(path, lineno, m.start(4) + 1, end)
    # a predicate recurs on many lines: one string for all of them
    atom = _Atom(_intern(pred), () if argtext is None else _fast_args(argtext), aspan)
    if modal is None:  # neg1 is the literal's own negation
        if neg1 is None:
            return _BodyElem(_Literal(atom, False, aspan), None, False, aspan)
        span = _Span(path, lineno, m.start() + 1, end)
        return _BodyElem(_Literal(atom, True, span), None, False, span)
    if neg2 is None:
        lit = _Literal(atom, False, aspan)
    else:
        lit = _Literal(atom, True, _Span(path, lineno, m.start(3) + 1, end))
    return _BodyElem(lit, modal[1], neg1 is not None, _Span(path, lineno, m.start() + 1, end))


def _fast_lit(m: re.Match, g: int, path: str, lineno: int) -> ast.Literal:
    """The literal (a head, a fact) captured by ``_CLIT`` as groups ``g`` .. ``g + 3``."""
    neg, pred, argtext = m.group(g + 1, g + 2, g + 3)
    end = m.end(g) + 1
    aspan = _Span(path, lineno, m.start(g + 2) + 1, end)
    atom = _Atom(_intern(pred), () if argtext is None else _fast_args(argtext), aspan)
    if neg is None:
        return _Literal(atom, False, aspan)
    return _Literal(atom, True, _Span(path, lineno, m.start(g) + 1, end))


def parse_line_fast(code: str, path: str, lineno: int) -> object | None:
    """The statement of a plain rule, fact or superiority line, or None (then ask Lark)."""
    m = _re(_FAST_RULE).fullmatch(code)
    chained = m is None and ("(x)" in code or "⊗" in code)
    if chained:
        m = _re(_CHAIN_RULE).fullmatch(code)
    reserved = _re(RESERVED).search
    if m is not None:  # (a rule starts with a label: never a fact or a superiority)
        if reserved(code):
            return None
        b0, b1 = m.span(2)
        if b1 == b0:
            body: tuple[ast.BodyElem, ...] = ()
        elif _re(_SIMPLE_BODY).fullmatch(code, b0, b1):  # "a, b, c": split, no match per element
            elems = []
            col = b0 + 1
            for pred in code[b0:b1].split(", "):
                end = col + len(pred)
                span = _Span(path, lineno, col, end)
                elems.append(_BodyElem(_Literal(_Atom(_intern(pred), (), span), False, span), None,
                                       False, span))
                col = end + 2
            body = tuple(elems)
        else:
            body = tuple([_fast_elem(e, path, lineno) for e in _re(_FAST_ELEM).finditer(code, b0, b1)])
        head = _fast_lit(m, 5, path, lineno)
        if not chained:
            heads: tuple[ast.Literal, ...] = (head,)
        else:  # a compensation chain: "h (x) c1 ⊗ c2"
            chain = _re(_CHAIN).finditer(code, *m.span(9))
            heads = (head, *[_fast_lit(c, 1, path, lineno) for c in chain])
        label, arrow, mode = m.group(1, 3, 4)
        # label_span None: derived from the span and the label when read (ast._derived_span)
        return _Rule(label, KINDS[arrow], body, mode[1] if mode else None, heads, (), None,
                     _Span(path, lineno, m.start(1) + 1, heads[-1].span.end_col), None)
    if ">>" in code and code.lstrip(" \t")[:2] == ">>":
        m = _re(_FAST_FACT).fullmatch(code)
        if m is None or reserved(code):
            return None
        lit = _fast_lit(m, 1, path, lineno)
        return ast.Fact(lit, None, _Span(path, lineno, code.index(">>") + 1, lit.span.end_col))
    m = _re(_FAST_SUP).fullmatch(code)
    if m is not None:
        if reserved(code):
            return None
        a = _Span(path, lineno, m.start(1) + 1, m.end(1) + 1)
        b = _Span(path, lineno, m.start(3) + 1, m.end(3) + 1)
        # span None: derived from the two names' spans when read (ast._derived_span)
        if m.group(2) == ">":
            return ast.Superiority(m.group(1), m.group(3), None, None, a, b)
        return ast.Superiority(m.group(3), m.group(1), None, None, b, a)
    m = _re(_DECL).match(code)
    if m is None:
        return None
    word = m.group(1)
    if word is None:  # "@"
        return _annotation(code, m.end(), path, lineno)
    return _DECLS[word](code, m.end(), path, lineno)


# -- declarations and annotations: one line each, read at load time (never in a hot loop) ----------
_STRING = r'"(?:[^"\\\n]|\\.)*"'
_INT = rf"-?[0-9]{{1,{MAX_INT_DIGITS}}}"
# (these patterns are compiled on first use: _re)
#: the first word of a declaration line (always followed by white space on the fast path), or "@"
_DECL = r"[ \t]*(?:(domain|pred|input|conflict|include)(?=[ \t])|@)"
_ANNOTATION = rf"{_WS}({_ID})(?:[ \t]+(?:({_STRING}){_END}|([A-Za-z0-9_][^\n]*)))?{_WS}"
_DOMAIN = (rf"[ \t]+({_ID}){_WS}={_WS}(?:({_INT}){_WS}\.\.{_WS}({_INT})"
           rf"|\{{{_WS}((?:[a-z][A-Za-z0-9_]*|{_INT})(?:{_WS},{_WS}(?:[a-z][A-Za-z0-9_]*|{_INT}))*){_WS}\}})"
           rf"{_END}")
_SIG = rf"{_ID}(?:{_WS}\({_WS}{_ID}(?:{_WS},{_WS}{_ID})*{_WS}\))?"
_SIGS = rf"[ \t]+({_SIG}(?:{_WS},{_WS}{_SIG})*){_END}"
_ONE_SIG = rf"({_ID})(?:{_WS}\(([^)]*)\))?"
_CONFLICT = rf"[ \t]+({_LIT}(?:{_WS},{_WS}{_LIT})+){_END}"
_INCLUDE = rf"[ \t]+({_STRING}){_END}"


def _annotation(code: str, at: int, path: str, lineno: int) -> ast.Annotation | None:
    """``@key``, ``@key "quoted value"`` or ``@key bare value`` (the rest of the line)."""
    m = _re(_ANNOTATION).fullmatch(code, at)
    if m is None or m.group(1) in WORDS:
        return None
    key, quoted, bare = m.group(1, 2, 3)
    start = at  # the 1-based column of "@" (the character just before index ``at``)
    if quoted is not None:
        return ast.Annotation(key, unquote(quoted), True, _Span(path, lineno, start, m.end(2) + 1))
    if bare is not None:
        if bare in WORDS:  # a keyword on its own: the grammar's lexer may read it as one
            return None
        return ast.Annotation(key, bare.strip(), False, _Span(path, lineno, start, len(code) + 1))
    return ast.Annotation(key, None, False, _Span(path, lineno, start, m.end(1) + 1))


def _domain(code: str, kw: int, path: str, lineno: int) -> ast.Domain | None:
    """``domain name = lo..hi`` or ``domain name = {a, b, 1}``."""
    m = _re(_DOMAIN).fullmatch(code, kw)
    if m is None or _re(RESERVED).search(code, kw):
        return None
    if m.group(4) is None:
        return ast.Domain(m.group(1), None, int(m.group(2)), int(m.group(3)), None,
                          _Span(path, lineno, kw - 5, m.end(3) + 1))
    values = tuple(_Const(int(v)) if v[0] in "-0123456789" else _Const(v)
                   for v in _re(_FAST_TERM).findall(code, *m.span(4)))
    end = code.index("}", m.end(4)) + 2  # (the span ends after the closing brace)
    return ast.Domain(m.group(1), values, None, None, None, _Span(path, lineno, kw - 5, end))


def _signatures(code: str, kw: int, path: str, lineno: int) -> ast.PredDecl | None:
    """``pred p(d1, d2), q`` or ``input sign(colour), cube``."""
    m = _re(_SIGS).fullmatch(code, kw)
    if m is None or _re(RESERVED).search(code, kw):
        return None
    sigs = tuple(ast.Signature(s.group(1), () if s.group(2) is None else tuple(_re(_ID).findall(s.group(2))),
                               _Span(path, lineno, s.start() + 1, s.end() + 1))
                 for s in _re(_ONE_SIG).finditer(code, *m.span(1)))
    is_input = code[kw - 5:kw] == "input"
    start = kw - (5 if is_input else 4) + 1
    return ast.PredDecl(sigs, is_input, None, _Span(path, lineno, start, m.end(1) + 1))


def _conflict(code: str, kw: int, path: str, lineno: int) -> ast.Conflict | None:
    """``conflict l1, l2, ...`` (two literals or more)."""
    m = _re(_CONFLICT).fullmatch(code, kw)
    if m is None or _re(RESERVED).search(code, kw):
        return None
    lits = tuple(_fast_lit(c, 1, path, lineno) for c in _re(_CLIT).finditer(code, *m.span(1)))
    return ast.Conflict(lits, None, _Span(path, lineno, kw - 7, m.end(1) + 1))


def _include(code: str, kw: int, path: str, lineno: int) -> ast.Include | None:
    """``include "other.ddl"``."""
    m = _re(_INCLUDE).fullmatch(code, kw)
    if m is None:
        return None
    return ast.Include(unquote(m.group(1)), None, _Span(path, lineno, kw - 6, m.end(1) + 1))


_DECLS = {"domain": _domain, "pred": _signatures, "input": _signatures, "conflict": _conflict,
          "include": _include}


#: a line in the printer's own layout (kept as a record by parse_module: ast.PlainRule/Fact; a
#: superiority "a > b", ast.PlainSup, is read there without a pattern)
PLAIN_RULE = re.compile(rf"({_ID}): (?:({_PRED}(?:, {_PRED})*) )?(->|=>|~>) (~)?({_PRED})")
PLAIN_FACT = re.compile(rf">> (~)?({_PRED})")
#: the words of RESERVED (a plain line's words are its label and predicates)
WORDS = frozenset({"domain", "pred", "input", "include", "conflict"})
