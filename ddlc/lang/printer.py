"""Canonical text of the AST: what ``ddlc fmt`` writes.  ``parse(print(m)) == m`` holds."""

from __future__ import annotations

from ddlc.lang import ast
from ddlc.lang.syntax import quote
from ddlc.lang.theory import Theory

_ARROWS = {"strict": "->", "defeasible": "=>", "defeater": "~>"}


def literal(lit: ast.Literal) -> str:
    return str(lit)


def body_elem(b: ast.BodyElem) -> str:
    return str(b)


def rule(r: ast.Rule) -> str:
    body = ", ".join(body_elem(b) for b in r.body)
    mode = f"[{r.mode}] " if r.mode else ""
    head = " (x) ".join(literal(h) for h in r.head)
    lhs = f"{r.label}: {body} " if body else f"{r.label}: "
    return f"{lhs}{_ARROWS[r.kind]} {mode}{head}"


def annotation(a: ast.Annotation) -> str:
    if a.value is None:
        return f"@{a.key}"
    return f"@{a.key} {quote(a.value) if a.quoted else a.value}"


def statement(s: ast.Statement) -> list[str]:
    """The line(s) of one statement (a rule's annotations come first)."""
    lines: list[str] = []
    if isinstance(s, ast.Comment):
        return [s.text]
    if isinstance(s, ast.Blank):
        return [""]
    if isinstance(s, ast.Rule):
        lines.extend(annotation(a) for a in s.annotations)
        text = rule(s)
    elif isinstance(s, ast.Fact):
        text = f">> {literal(s.literal)}"
    elif isinstance(s, ast.Superiority):
        text = f"{s.stronger} > {s.weaker}"
    elif isinstance(s, ast.Conflict):
        text = "conflict " + ", ".join(literal(x) for x in s.literals)
    elif isinstance(s, ast.Domain):
        if s.values is None:
            text = f"domain {s.name} = {s.lo}..{s.hi}"
        else:
            text = f"domain {s.name} = {{{', '.join(str(v) for v in s.values)}}}"
    elif isinstance(s, ast.PredDecl):
        kw = "input" if s.is_input else "pred"
        text = f"{kw} " + ", ".join(str(sig) for sig in s.signatures)
    elif isinstance(s, ast.Include):
        text = f"include {quote(s.path)}"
    else:  # pragma: no cover - exhaustive over Statement
        raise TypeError(f"cannot print {type(s).__name__}")
    comment = getattr(s, "comment", None)
    lines.append(f"{text}  {comment}" if comment else text)
    return lines


def module(m: ast.Module) -> str:
    """The canonical text of a whole file (ends with a newline)."""
    out: list[str] = []
    for s in m.statements:
        out.extend(statement(s))
    return "\n".join(out) + "\n" if out else ""


def theory(t: Theory) -> str:
    """A ground :class:`~ddlc.lang.theory.Theory` as lawset text (rule ids become labels, so they
    must be valid labels, as the generated benchmark families' ``r1``, ``s0_1`` are)."""
    out = [f">> {f}" for f in t.facts]
    for r in t.rules:
        body = ", ".join(str(b) for b in r.body)
        mode = f"[{r.mode}] " if r.mode else ""
        head = " (x) ".join(str(h) for h in r.head)
        out.append(f"{r.id}: {body + ' ' if body else ''}{r.kind.arrow} {mode}{head}")
    out.extend(f"{a} > {b}" for a, b in t.superiority)
    out.extend(f"conflict {a}, {b}" for a, b in t.conflicts)
    return "\n".join(out) + "\n"
