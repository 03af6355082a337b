"""Parsing lawset text into the AST (``grammars/ddl.lark``, Lark LALR).

Each line is parsed on its own, so one run reports every syntax error of a file.  Comments
are split off before parsing and kept in the AST, so formatting loses nothing.  Nothing here
raises on bad input: every problem becomes a :class:`~ddlc.lang.diagnostics.Diagnostic`.
"""

from __future__ import annotations

import sys
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from ddlc.errors import DdlcError
from ddlc.lang import ast
from ddlc.lang.diagnostics import MAX_ERRORS, Diagnostic, error, too_many_errors
from ddlc.lang.plain import (
    KINDS,
    MAX_INT_DIGITS,
    PLAIN_FACT,
    PLAIN_RULE,
    RESERVED,
    WORDS,
    parse_line_fast,
    unquote,
)
from ddlc.lang.plain import _re as compiled
from ddlc.lang.theory import GBody, GLit
from ddlc.resources import data_path

if TYPE_CHECKING:
    from collections.abc import Callable

    from lark import Lark, Token
    from lark.exceptions import UnexpectedInput, UnexpectedToken

_READABLE = {
    "IDENT": "a name", "INT": "an integer", "STRING": 'a string "..."', "STRICT_ARROW": "'->'",
    "DEFEASIBLE_ARROW": "'=>'", "DEFEATER_ARROW": "'~>'", "OTIMES": "'(x)'",
    "MODAL": "'[O]', '[P]' or '[F]'", "NEG": "'~'", "SUP": "'>'", "INF": "'<'", "DOT": "'.'",
    "$END": "end of line",
}


@lru_cache(maxsize=1)
def parser() -> Lark:
    """The LALR parser for ``grammars/ddl.lark`` (made once, and Lark imported, only when a line
    needs it: the printer's lines and the fast path never do), from the user's cache when it
    is there (:mod:`ddlc.lang.parser_cache`)."""
    from ddlc.lang.parser_cache import load_or_build

    grammar = data_path("grammars", "ddl.lark").read_text(encoding="utf-8")
    grammar += "\nquery: body_elem\nground_literal: literal\n"
    return load_or_build(grammar, {"parser": "lalr", "start": ["line", "query", "ground_literal"],
                                   "propagate_positions": True, "maybe_placeholders": False})


@lru_cache(maxsize=1)
def _terminal_names() -> dict[str, str]:
    names = dict(_READABLE)
    for t in parser().terminals:
        if t.name not in names and t.pattern.type == "str":
            names[t.name] = repr(t.pattern.value)
    return names


def _readable(expected: set[str] | frozenset[str]) -> tuple[str, ...]:
    names = _terminal_names()
    return tuple(sorted({names.get(e, e.lower()) for e in expected if not e.startswith("__")}))


def split_comment(line: str) -> tuple[str, str | None]:
    """Split ``code  # comment`` into its code and comment (``#``/``%`` outside strings)."""
    in_str = False
    i = 0
    while i < len(line):
        ch = line[i]
        if in_str:
            if ch == "\\":
                i += 1
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "#%":
            return line[:i], line[i:].rstrip()
        i += 1
    return line, None


def quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


@lru_cache(maxsize=1)
def _to_ast() -> Any:
    """The Lark tree -> AST transformer class (defined on first use: it subclasses Lark's)."""
    from lark import Token, Transformer, v_args

    class _ToAst(Transformer):
        """Lark tree → AST nodes, with spans on the right file and line."""

        def __init__(self, path: str, lineno: int, diags: list[Diagnostic]) -> None:
            super().__init__()
            self.path = path
            self.lineno = lineno
            self.diags = diags

        def _span(self, meta_or_tok: object) -> ast.Span:
            col = getattr(meta_or_tok, "column", None)
            end = getattr(meta_or_tok, "end_column", None)
            if col is None:
                return ast.Span(self.path, self.lineno, 1, 2)
            return ast.Span(self.path, self.lineno, col, end or col + 1)

        # terms and literals
        @v_args(meta=True)
        def name_term(self, meta, children):
            (tok,) = children
            s = str(tok)
            return ast.Var(s) if s[0].isupper() or s[0] == "_" else ast.Const(s)

        def _int(self, tok: Token) -> int:
            value = parse_int(str(tok))
            if value is None:
                self.diags.append(int_error(str(tok), self._span(tok)))
                return 0
            return value

        def int_term(self, children):
            return ast.Const(self._int(children[0]))

        @v_args(meta=True)
        def atom(self, meta, children):
            name, *args = children
            if not (name[0].islower()):
                self.diags.append(
                    error("E112", f"predicate '{name}' must start with a lower-case letter",
                          self._span(name))
                )
            return ast.Atom(str(name), tuple(args), self._span(meta))

        @v_args(meta=True)
        def literal(self, meta, children):
            neg = len(children) == 2
            return ast.Literal(children[-1], neg, self._span(meta))

        @v_args(meta=True)
        def plain_elem(self, meta, children):
            return ast.BodyElem(children[0], None, False, self._span(meta))

        @v_args(meta=True)
        def modal_elem(self, meta, children):
            modal, lit = children
            return ast.BodyElem(lit, _modal_letter(modal), False, self._span(meta))

        @v_args(meta=True)
        def neg_modal_elem(self, meta, children):
            _neg, modal, lit = children
            return ast.BodyElem(lit, _modal_letter(modal), True, self._span(meta))

        # statements
        @v_args(meta=True)
        def fact(self, meta, children):
            return ast.Fact(children[0], None, self._span(meta))

        def body(self, children):
            return tuple(children)

        def label(self, children):
            return children[0]

        def strict(self, _):
            return "strict"

        def defeasible(self, _):
            return "defeasible"

        def defeater(self, _):
            return "defeater"

        def head(self, children):
            mode = None
            lits = []
            for c in children:
                if isinstance(c, Token) and c.type == "MODAL":
                    mode = _modal_letter(c)
                elif isinstance(c, ast.Literal):
                    lits.append(c)
            return mode, tuple(lits)

        @v_args(meta=True)
        def rule(self, meta, children):
            label, body, kind, (mode, head) = children
            return ast.Rule(
                str(label), kind, body, mode, head, (), None, self._span(meta), self._span(label)
            )

        @v_args(meta=True)
        def stronger(self, meta, children):
            a, _op, b = children
            return ast.Superiority(str(a), str(b), None, self._span(meta), self._span(a), self._span(b))

        @v_args(meta=True)
        def weaker(self, meta, children):
            a, _op, b = children
            return ast.Superiority(str(b), str(a), None, self._span(meta), self._span(b), self._span(a))

        @v_args(meta=True)
        def conflict(self, meta, children):
            return ast.Conflict(tuple(children), None, self._span(meta))

        def range_domain(self, children):
            return ("range", self._int(children[0]), self._int(children[1]))

        def enum_domain(self, children):
            return ("enum", tuple(children))

        @v_args(meta=True)
        def domain_decl(self, meta, children):
            name, spec = children
            if spec[0] == "range":
                return ast.Domain(str(name), None, spec[1], spec[2], None, self._span(meta))
            values = []
            for t in spec[1]:
                if isinstance(t, ast.Var):
                    self.diags.append(error("E112", f"domain value '{t.name}' must be an integer or a "
                                            "lower-case constant", self._span(meta)))
                    continue
                values.append(t)
            return ast.Domain(str(name), tuple(values), None, None, None, self._span(meta))

        @v_args(meta=True)
        def signature(self, meta, children):
            name, *doms = children
            return ast.Signature(str(name), tuple(str(d) for d in doms), self._span(meta))

        @v_args(meta=True)
        def pred_decl(self, meta, children):
            return ast.PredDecl(tuple(children), False, None, self._span(meta))

        @v_args(meta=True)
        def input_decl(self, meta, children):
            return ast.PredDecl(tuple(children), True, None, self._span(meta))

        @v_args(meta=True)
        def include(self, meta, children):
            return ast.Include(unquote(str(children[0])), None, self._span(meta))

        def quoted_value(self, children):
            return (unquote(str(children[0])), True)

        def bare_value(self, children):
            return (str(children[0]).strip(), False)

        @v_args(meta=True)
        def annotation(self, meta, children):
            key = str(children[0])
            value, quoted = children[1] if len(children) > 1 else (None, False)
            return ast.Annotation(key, value, quoted, self._span(meta))

        def line(self, children):
            return children[0] if children and not isinstance(children[0], Token) else None

        def query(self, children):
            return children[0]

        def ground_literal(self, children):
            return children[0]

    return _ToAst


def parse_int(text: str) -> int | None:
    """The value of an integer token, or None when it has more than :data:`MAX_INT_DIGITS` digits."""
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        return None
    return int(text)


def int_error(text: str, span: ast.Span) -> Diagnostic:
    shown = text if len(text) <= 24 else text[:20] + "…"
    digits = len(text.lstrip("-"))
    return error("E001", f"integer {shown} has {digits} digits; integers have at most {MAX_INT_DIGITS}",
                 span)


def _modal_letter(tok: Token) -> str:
    """The letter of a MODAL token (the grammar admits only spaces and tabs around it)."""
    return str(tok).strip("[] \t")


def _accepts(e: UnexpectedToken) -> set[str]:
    try:
        return set(e.interactive_parser.accepts())
    except Exception:  # noqa: BLE001 - the precise set is a nicety; fall back to lark's
        return set()


#: a modal operator with white space other than spaces and tabs inside its brackets
_BAD_MODAL = r"\[\s*[OPF]\s*\]"


def _bad_modal(code: str, path: str, lineno: int) -> Diagnostic | None:
    """The E001 of a modal operator such as ``[\\vF]``: only spaces and tabs may stand inside
    ``[O]``, ``[P]``, ``[F]`` (the grammar's MODAL), so every reader sees one letter."""
    for m in compiled(_BAD_MODAL).finditer(code):
        bad = next((c for c in m.group() if c.isspace() and c not in " \t"), None)
        if bad is not None:
            col = m.start() + 1
            return error("E001", f"white space U+{ord(bad):04X} inside the modal operator "
                         f"{m.group()!a}; only spaces and tabs may stand inside [O], [P] and [F]",
                         ast.Span(path, lineno, col, m.end() + 1),
                         expected=("'[O]', '[P]' or '[F]'",))
    return None


def _syntax_error(e: UnexpectedInput, path: str, lineno: int, code: str) -> Diagnostic:
    from lark.exceptions import UnexpectedCharacters, UnexpectedToken

    bad = _bad_modal(code, path, lineno)
    if bad is not None:
        return bad
    col = getattr(e, "column", 1) or 1
    if isinstance(e, UnexpectedCharacters):
        ch = code[col - 1] if 0 < col <= len(code) else ""
        shown = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}" if ch else "end of line"
        msg = f"unexpected character {shown}"
        expected = _readable(e.allowed or set())
        end = col + 1
    elif isinstance(e, UnexpectedToken):
        tok = e.token
        if tok.type == "$END":
            msg = "unexpected end of line"
            col = len(code.rstrip()) + 1
        else:
            shown = str(tok) if len(str(tok)) <= 40 else str(tok)[:40] + "…"
            msg = f"unexpected '{shown}'"
            col = tok.column or col
        # accepts() copies the parser state per terminal: precise, but only cheap on short lines.
        precise = _accepts(e) if len(code) <= 10_000 else set()
        expected = _readable(precise or e.expected or set())
        end = col + max(1, len(str(tok)) if tok.type != "$END" else 1)
    else:  # UnexpectedEOF
        msg = "unexpected end of line"
        col = len(code.rstrip()) + 1
        expected = _readable(getattr(e, "expected", set()) or set())
        end = col + 1
    return error("E001", msg, ast.Span(path, lineno, col, end), expected=expected)


def parse_line(code: str, path: str, lineno: int) -> tuple[object | None, list[Diagnostic]]:
    """Parse one line of code (comment already removed) into a statement or annotation."""
    from lark import Token
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedToken

    diags: list[Diagnostic] = []
    try:
        tree = parser().parse(code, start="line")
    except (UnexpectedCharacters, UnexpectedToken, UnexpectedEOF) as e:
        return None, [_syntax_error(e, path, lineno, code)]
    except RecursionError:  # pragma: no cover - defensive: the grammar is flat
        return None, [error("E001", "statement too deeply nested", ast.Span(path, lineno, 1, 2))]
    node = _to_ast()(path, lineno, diags).transform(tree)
    if isinstance(node, Token):  # a line holding only "."
        node = None
    if any(d.code == "E001" for d in diags):  # e.g. an integer out of range: drop the statement
        node = None
    return node, diags


_Rule, PlainRule, PlainFact, PlainSup = ast.Rule, ast.PlainRule, ast.PlainFact, ast.PlainSup

#: Longer lines are refused with E001 (Lark's LALR tree building is not linear on huge lines).
MAX_LINE = 16_384


#: a run of fact lines in the printer's layout (``>> p`` or ``>> ~p``, each ended by a newline),
#: compiled on first use (a lawset without such lines never needs it)
_FACT_RUN = r"(?m)^(?:>> ~?[a-z][A-Za-z0-9_]*\n)+"


def _fact_block(run: str, intern: Callable[[str], str]
                ) -> tuple[tuple[str, ...], bytes | None, int] | None:
    """The predicates of a match of ``_FACT_RUN``, ``~`` per line (None: no ``~``) and the
    characters they take, up to the first line whose predicate is a reserved word or that is
    longer than MAX_LINE (that line is left to the line-by-line path); None if the first one is."""
    words = run[3:-1].split("\n>> ")
    if len(run) > MAX_LINE and max(map(len, words)) > MAX_LINE - 3:
        cut = next(i for i, w in enumerate(words) if len(w) > MAX_LINE - 3)
        if cut == 0:
            return None
        run = run[:sum(4 + len(w) for w in words[:cut])]
        words = words[:cut]
    negs = None
    if "~" in run:
        negs = bytes([w[0] == "~" for w in words])
        words = [w[1:] if w[0] == "~" else w for w in words]
    preds = tuple(map(intern, words))
    chars = len(run)
    if not WORDS.isdisjoint(preds):
        cut = next(i for i, p in enumerate(preds) if p in WORDS)
        if cut == 0:
            return None
        chars = sum(4 + len(w) for w in words[:cut]) + (sum(negs[:cut]) if negs is not None else 0)
        preds = preds[:cut]
        negs = None if negs is None or 1 not in negs[:cut] else negs[:cut]
    return preds, negs, chars


def _unattached(a: ast.Annotation) -> Diagnostic:
    return error("E113", f"annotation '@{a.key}' is not followed by a rule", a.span,
                 hint="annotations attach to the rule on the next line")


def _split(text: str) -> list[str]:
    """The lines of ``text`` (no last empty line after a final newline)."""
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def _items(text: str, intern: Callable[[str], str]
           ) -> list[list[str] | tuple[tuple[str, ...], bytes | None]]:
    """The lines of ``text`` in segments: lists of lines, and between them each run of fact
    lines in the printer's layout (``_FACT_RUN``) as its predicates and negations
    (:func:`_fact_block`; the lines after a cut stay lines)."""
    if ">> " not in text:
        return [_split(text)]
    out: list[list[str] | tuple[tuple[str, ...], bytes | None]] = []
    pos = 0
    for m in compiled(_FACT_RUN).finditer(text):
        start, end = m.span()
        out.append(text[pos:start].split("\n")[:-1])  # the whole lines before the run
        block = _fact_block(m.group(), intern)
        if block is not None:
            out.append(block[:2])
            start += block[2]
        out.append(text[start:end].split("\n")[:-1])  # after a cut, the run's lines one by one
        pos = end
    out.append(_split(text[pos:]))
    return out


def parse_module(text: str, path: str = "<string>", fast: bool = True, max_errors: int | None = MAX_ERRORS,
                 errors_before: int = 0) -> tuple[ast.Module, list[Diagnostic]]:
    """Parse a whole file's text.  Returns the module and every diagnostic found.

    ``fast=False`` parses every line with the Lark grammar (the fast path is an optimisation
    that gives the same result).  Reading stops at the error that would exceed ``max_errors``
    (counting ``errors_before``, those of files read before): the diagnostics then end with
    :func:`~ddlc.lang.diagnostics.too_many_errors` and the module holds the lines before it.
    ``None``: no limit.
    """
    statements: list[ast.Statement] = []
    diags: list[Diagnostic] = []
    errors = errors_before
    stopped = False
    pending: list[ast.Annotation] = []
    compact = False  # whether some statement is kept as a record (ast.PlainRule, PlainFact, PlainSup)
    Rule, Annotation, Blank, Comment = ast.Rule, ast.Annotation, ast.Blank, ast.Comment  # noqa: N806
    plain_rule, plain_fact = PLAIN_RULE.fullmatch, PLAIN_FACT.fullmatch
    reserved, kinds = WORDS, KINDS
    # one string per name in the records (a dict of the module's own instead frees the 10^6
    # tree's table of 2.4 M names after the parse, 58 MiB, but costs 0.2% more instructions on
    # teams at 10^4: it grows from empty where sys.intern's table is grown already)
    intern = sys.intern
    append = statements.append
    # a run of lines ">> [~]p" in the printer's layout is read by one match and kept as one
    # record (its lines never split apart); the other lines one by one
    segments = _items(text, intern) if fast else [_split(text)]
    base = 1  # the number of the segment's first line
    for seg in segments:
        if seg.__class__ is tuple:  # a run of fact lines: (predicates, negations)
            preds, negs = seg  # type: ignore[misc]
            if pending:  # after an annotation: that is an error, and the first fact a node
                diags.extend(_unattached(a) for a in pending)
                errors += len(pending)
                pending = []
                append(ast.PlainFact((path, base, preds[0], bool(negs and negs[0]))).full())
                preds, negs, base = preds[1:], negs[1:] if negs and 1 in negs[1:] else None, base + 1
            if preds:
                append(ast.PlainFacts((path, base, preds, negs)))
                compact = True
                base += len(preds)
            continue
        for lineno, raw in enumerate(seg, start=base):  # type: ignore[arg-type]
            if fast and not pending and len(raw) <= MAX_LINE:  # the printer's own lines, as records
                if " > " in raw:  # "a > b" (a plain rule or fact has no " > ")
                    # (two names: for ASCII text isidentifier() is [A-Za-z_][A-Za-z0-9_]*, the
                    # grammar's IDENT, and cheaper than a match)
                    a, _, b = raw.partition(" > ")
                    if (raw.isascii() and a.isidentifier() and b.isidentifier()
                            and a not in reserved and b not in reserved):
                        append(PlainSup((path, lineno, a, b)))
                        compact = True
                        continue
                elif raw[:3] == ">> ":
                    m = plain_fact(raw)
                    if m is not None and m.group(2) not in reserved:
                        pred = m.group(2)
                        append(PlainFact((path, lineno, intern(pred), m.group(1) is not None)))
                        compact = True
                        continue
                else:
                    m = plain_rule(raw)
                    if m is not None:
                        label, body, arrow, neg, head = m.groups()
                        if label in reserved or head in reserved:
                            pass  # (a reserved word: the line is read below)
                        elif body is None:  # "r1: => h"
                            append(PlainRule((path, lineno, label, kinds[arrow], neg is not None,
                                              intern(head))))
                            compact = True
                            continue
                        elif ", " not in body:  # "r1: b => h" (no list of words to build)
                            if body not in reserved:
                                append(PlainRule((path, lineno, label, kinds[arrow], neg is not None,
                                                  intern(body), intern(head))))
                                compact = True
                                continue
                        else:
                            words = body.split(", ")
                            if reserved.isdisjoint(words):
                                append(PlainRule((path, lineno, label, kinds[arrow], neg is not None,
                                                  *map(intern, words), intern(head))))
                                compact = True
                                continue
            raw = raw.rstrip("\r")
            if len(raw) > MAX_LINE:
                if max_errors is not None and errors >= max_errors:
                    diags.append(too_many_errors(max_errors, ast.Span(path, lineno, 1, 2)))
                    stopped = True
                    break
                errors += 1
                diags.append(error("E001", f"line is {len(raw)} characters long; the limit is {MAX_LINE}",
                                   ast.Span(path, lineno, MAX_LINE + 1, MAX_LINE + 2),
                                   hint="one statement per line; split long bodies into helper rules"))
                continue
            if "#" in raw or "%" in raw or '"' in raw:
                code, comment = split_comment(raw)
            else:
                code, comment = raw, None
            if not code or code.isspace():
                if comment is not None:
                    statements.append(Comment(comment, ast.Span(path, lineno, 1, len(raw) + 1)))
                elif not statements or statements[-1].__class__ is not Blank:
                    statements.append(Blank(ast.Span(path, lineno, 1, 1)))
                continue
            node = None
            if fast:
                m = PLAIN_RULE.fullmatch(code)
                if m is not None and not compiled(RESERVED).search(code):
                    label, body, arrow, neg, head = m.groups()
                    node = PlainRule((path, lineno, label, KINDS[arrow], neg is not None,
                                      *[intern(p) for p in (body.split(", ") if body else ())],
                                      intern(head)))
                    compact = True
                elif code[:3] == ">> ":
                    m = PLAIN_FACT.fullmatch(code)
                    if m is not None and not compiled(RESERVED).search(code):
                        pred = m.group(2)
                        node = PlainFact((path, lineno, intern(pred), m.group(1) is not None))
                        compact = True
                if node is None:
                    node = parse_line_fast(code, path, lineno)
                elif comment is not None or pending:
                    node = node.full()
            if node is None:
                node, ds = parse_line(code, path, lineno)
                if ds:  # the error path: bounded, so a flood of junk lines costs at most max_errors
                    if max_errors is not None and errors + len(ds) > max_errors:
                        diags.extend(ds[: max(0, max_errors - errors)])
                        diags.append(too_many_errors(max_errors, ast.Span(path, lineno, 1, 2)))
                        stopped = True
                        break
                    errors += len(ds)
                    diags.extend(ds)
                if node is None:
                    continue
            if comment is None and not pending and node.__class__ is not Annotation:
                statements.append(node)  # the common line: a statement of its own
                continue
            if node.__class__ is Annotation:
                pending.append(node)
                if comment is not None:
                    statements.append(Comment(comment, node.span))
                continue
            if node.__class__ is Rule:
                node = _replace(node, annotations=tuple(pending), comment=comment)
                pending = []
            else:
                diags.extend(_unattached(a) for a in pending)
                errors += len(pending)
                pending = []
                if comment is not None:
                    node = _replace(node, comment=comment)
            statements.append(node)
        if stopped:
            break
        base += len(seg)
    if not stopped:  # (cut short: a rule may have followed)
        diags.extend(_unattached(a) for a in pending)
    while statements and isinstance(statements[-1], ast.Blank):
        statements.pop()
    while statements and isinstance(statements[0], ast.Blank):
        statements.pop(0)
    return ast.Module(path, ast.Compact(statements) if compact else tuple(statements)), diags


def _replace(node, **kw):
    return __import__("dataclasses").replace(node, **kw)


# -- literals given on the command line, in fact files and by the API ---------------------------
def _one(text: str, start: str):
    shown = text if len(text) <= 80 else text[:60] + "…"
    if len(text) > MAX_LINE:
        raise DdlcError(f"cannot read literal {shown!r}: it is {len(text)} characters long; the "
                        f"limit is {MAX_LINE}")
    code, _ = split_comment(text)
    code = code.strip()
    if code.startswith(">>"):
        code = code[2:].strip()
    if code.endswith("."):
        code = code[:-1]
    from lark.exceptions import UnexpectedInput

    try:
        tree = parser().parse(code, start=start)
    except UnexpectedInput as e:
        d = _syntax_error(e, "<input>", 1, code)
        raise DdlcError(f"cannot read literal {shown!r}: {d.message}"
                        + (f" (expected {', '.join(d.expected)})" if d.expected else "")) from None
    diags: list[Diagnostic] = []
    node = _to_ast()("<input>", 1, diags).transform(tree)
    if diags:
        raise DdlcError(f"cannot read literal {shown!r}: {diags[0].message}")
    return node


def ground_atom_text(atom: ast.Atom) -> str:
    """Canonical ground text of an atom without variables: ``in_cell(4)``."""
    if not atom.args:
        return atom.pred
    return f"{atom.pred}({','.join(str(a) for a in atom.args)})"


def _ground(lit: ast.Literal, text: str) -> GLit:
    if lit.atom.variables():
        raise DdlcError(f"literal {text!r} is not ground (variables: {', '.join(lit.atom.variables())})")
    return GLit(ground_atom_text(lit.atom), lit.negated)


def parse_ground_literal(text: str) -> GLit:
    """``"sign(red)"`` → ``GLit("sign(red)")``; raises DdlcError with what was expected."""
    return _ground(_one(text, "ground_literal"), text)


def parse_query(text: str) -> GBody:
    """A query literal ``[O]~in_cell(4)``, ``[F]x``, ``~[P]y`` or ``cube`` as a ground body element
    (``[F]q`` becomes ``[O]~q``)."""
    elem: ast.BodyElem = _one(text, "query")
    lit = _ground(elem.literal, text)
    modal = elem.modal
    if modal == "F":
        modal, lit = "O", lit.complement()
    return GBody(lit, modal, elem.modal_negated)
