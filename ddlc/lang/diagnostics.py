"""Compiler-style diagnostics: ``path:line:col: error[E103]: message`` with an excerpt and caret.

Every stage (syntax, includes, checks, grounding) reports through :class:`Diagnostic`; the CLI
renders them as text or JSON.  Codes are stable: ``E0xx`` reading and syntax, ``E1xx`` errors of
the lawset, ``W2xx`` warnings (each can be switched off with ``--allow CODE`` or an ``@allow CODE``
annotation on the rule).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from ddlc.lang.ast import Span
from ddlc.lang.values import Value, assign, value

#: Every code with a one-line summary (shown by ``ddlc check --explain-codes``).
CODES: dict[str, str] = {
    "E001": "syntax error",
    "E002": "file cannot be read (missing, not UTF-8 text, or too large)",
    "E003": "included file not found",
    "E004": "include cycle",
    "E101": "duplicate rule label",
    "E102": "superiority names an unknown rule",
    "E103": "cycle in the superiority relation",
    "E104": "unsafe variable: occurs in the head but in no body literal",
    "E105": "ungroundable variable: no declared domain for it",
    "E106": "ill-formed compensation chain",
    "E107": "fact is not ground",
    "E108": "unknown domain in a declaration",
    "E109": "arity differs from the predicate's declaration",
    "E110": "constant outside the declared domain of its argument",
    "E111": "unsupported rule form",
    "E112": "ill-formed name (predicates and constants are lower-case, variables Capitalised)",
    "E113": "annotation not followed by a rule",
    "E114": "duplicate declaration",
    "E115": "variable used with two different domains",
    "E116": "invalid domain",
    "E117": "grounding limit exceeded (too many ground instances, or a domain too large)",
    "W201": "opposing rules with no superiority between them",
    "W202": "rule can never fire",
    "W203": "unused declaration",
    "W204": "superiority between rules that never oppose each other",
}


@value(frozen=True)
class Diagnostic(Value):
    """One error or warning: its code, message and span, what was expected, a hint, notes."""

    severity: str  # "error" | "warning"
    code: str
    message: str
    span: Span | None = None
    expected: tuple[str, ...] = ()
    hint: str | None = None
    notes: tuple[str, ...] = ()

    def __init__(self, severity: str, code: str, message: str, span: Span | None = None,
                 expected: tuple[str, ...] = (), hint: str | None = None,
                 notes: tuple[str, ...] = ()) -> None:
        assign(self, severity=severity, code=code, message=message, span=span, expected=expected,
               hint=hint, notes=notes)

    @property
    def is_error(self) -> bool:
        return self.severity == "error"

    def to_json(self) -> dict[str, Any]:
        return {
            "severity": self.severity,
            "code": self.code,
            "message": self.message,
            "path": self.span.path if self.span else None,
            "line": self.span.line if self.span else None,
            "column": self.span.col if self.span else None,
            "end_column": self.span.end_col if self.span else None,
            "expected": list(self.expected),
            "hint": self.hint,
            "notes": list(self.notes),
        }


def error(code: str, message: str, span: Span | None = None, **kw: Any) -> Diagnostic:
    return Diagnostic("error", code, message, span, **kw)


def warning(code: str, message: str, span: Span | None = None, **kw: Any) -> Diagnostic:
    return Diagnostic("warning", code, message, span, **kw)


#: did-you-mean compares a name with at most this many candidates (those closest in length).
MAX_CANDIDATES = 200
#: Names longer than this get no did-you-mean hint (the comparison is quadratic in length).
MAX_NAME = 64


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A "did you mean" hint for a misspelt name, or None.

    Bounded work: one pass over the candidates keeps the :data:`MAX_CANDIDATES` closest in
    length (ties by name), and only those are compared.
    """
    if len(name) > MAX_NAME:
        return None
    n = len(name)
    window = max(2, n // 2)
    near = [c for c in candidates if abs(len(c) - n) <= window and c != name]
    if len(near) > MAX_CANDIDATES:
        import heapq  # (a hint for a misspelt name: the error path only)

        near = heapq.nsmallest(MAX_CANDIDATES, near, key=lambda c: (abs(len(c) - n), c))
    import difflib  # here: only a misspelt name needs it

    close = difflib.get_close_matches(name, near, n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


MAX_EXCERPT = 200


def render(d: Diagnostic, sources: Mapping[str, Sequence[str]] | None = None) -> str:
    """Human text: the header line, the source line with a caret, expected/hint/notes."""
    where = f"{d.span.path}:{d.span.line}:{d.span.col}: " if d.span and d.span.line else (
        f"{d.span.path}: " if d.span else ""
    )
    out = [f"{where}{d.severity}[{d.code}]: {d.message}"]
    lines = (sources or {}).get(d.span.path) if d.span else None
    if d.span and lines and 1 <= d.span.line <= len(lines):
        text = lines[d.span.line - 1].rstrip("\n")
        col = max(d.span.col, 1)
        start = 0
        if len(text) > MAX_EXCERPT:  # a 10 MB line gets a window around the column
            start = max(0, col - 1 - MAX_EXCERPT // 2)
            text = text[start : start + MAX_EXCERPT]
        text = "".join(ch if ch.isprintable() or ch == "\t" else "\ufffd" for ch in text)
        width = max(1, min(d.span.end_col - d.span.col, len(text) - (col - 1 - start)))
        gutter = f"{d.span.line:>4} | "
        out.append(gutter + text)
        out.append(" " * (len(gutter) + col - 1 - start) + "^" * width)
    if d.expected:
        out.append("  = expected: " + ", ".join(d.expected))
    if d.hint:
        out.append(f"  = help: {d.hint}")
    for n in d.notes:
        out.append(f"  = note: {n}")
    return "\n".join(out)


#: Renderings of many diagnostics show this many, then a count of the rest.
MAX_SHOWN = 100
#: Reading a lawset stops after this many errors (``ddlc check --max-errors``): a file of junk
#: lines costs the parser's error recovery per line, so it is refused in bounded time.
MAX_ERRORS = 100
_STOP = "too many errors (limit "


def too_many_errors(limit: int, span: Span | None) -> Diagnostic:
    """The one diagnostic that ends a reading cut short after ``limit`` errors."""
    return error("E001", f"{_STOP}{limit}), stopping: the rest of the lawset was not read", span,
                 hint="is this a lawset (.ddl) file? `ddlc check --max-errors N` raises the limit")


def is_stop(d: Diagnostic) -> bool:
    """Whether ``d`` is the :func:`too_many_errors` diagnostic."""
    return d.code == "E001" and d.message.startswith(_STOP)


def render_all(diags: Iterable[Diagnostic], sources: Mapping[str, Sequence[str]] | None = None,
               limit: int = MAX_SHOWN) -> str:
    """The first ``limit`` diagnostics rendered, then one line counting the others (a
    :func:`too_many_errors` diagnostic is always rendered)."""
    out: list[str] = []
    rest = 0
    for d in diags:
        if len(out) < limit or is_stop(d):
            out.append(render(d, sources))
        else:
            rest += 1
    if rest:
        out.append(f"... and {rest} more diagnostic{'s' if rest != 1 else ''} not shown")
    return "\n".join(out)


def summary(diags: Iterable[Diagnostic]) -> str:
    ds = list(diags)
    e = sum(d.is_error for d in ds)
    w = len(ds) - e
    return f"{e} error{'s' if e != 1 else ''}, {w} warning{'s' if w != 1 else ''}"
