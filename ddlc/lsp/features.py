"""The answers of the language server, computed from an :class:`~ddlc.lsp.index.Analysis`.

Everything is in the server's coordinates (1-based lines, 1-based columns in code points, the
lawset's :class:`~ddlc.lang.ast.Span` convention) and plain values; :mod:`ddlc.lsp.server`
converts to the client's positions and to protocol types.
"""

from __future__ import annotations

import difflib
import os
import re
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ddlc.lang import ast, printer
from ddlc.lang.diagnostics import Diagnostic
from ddlc.lang.syntax import parse_module
from ddlc.lsp.index import DOMAIN, INCLUDE, PRED, RULE, Analysis, Index, Occ, norm

#: Hovers list at most this many members of a domain, completions offer at most this many items.
MAX_MEMBERS = 12
MAX_ITEMS = 500

_DID_YOU_MEAN = re.compile(r"did you mean '([^']+)'\?")
_AT = re.compile(r"\bat (.+):(\d+):(\d+)\)?$")
_LABEL = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_PREDICATE = re.compile(r"[a-z][A-Za-z0-9_]*")
_RESERVED = {"domain", "pred", "input", "include", "conflict"}
_MODES = {"O": "obligation", "P": "permission", "F": "prohibition"}


@dataclass(frozen=True)
class Loc:
    """A place in a file, in server coordinates (``line`` 0 for the file as a whole)."""

    path: str
    line: int
    col: int
    end: int


def loc(o: Occ) -> Loc:
    return Loc(o.path, o.line, o.col, o.end)


def span_loc(s: ast.Span) -> Loc:
    return Loc(norm(s.path), s.line, s.col, s.end_col)


# -- diagnostics -----------------------------------------------------------------------------
def related(d: Diagnostic) -> list[tuple[Loc, str]]:
    """The places a diagnostic's notes point at (``... at path:line:col``)."""
    out = []
    for n in d.notes:
        m = _AT.search(n)
        if m is not None:
            line, col = int(m.group(2)), int(m.group(3))
            out.append((Loc(norm(m.group(1)), line, col, col + 1), n))
    return out


def suggestion(d: Diagnostic) -> str | None:
    """The name a did-you-mean hint proposes, if any."""
    m = _DID_YOU_MEAN.search(d.hint or "")
    return m.group(1) if m else None


def message(d: Diagnostic) -> str:
    """A diagnostic's text for an editor: the message, then what was expected, the help and notes."""
    out = [d.message]
    if d.expected:
        out.append("expected: " + ", ".join(d.expected))
    if d.hint:
        out.append(f"help: {d.hint}")
    out.extend(f"note: {n}" for n in d.notes if not _AT.search(n))
    return "\n".join(out)


def file_diagnostics(a: Analysis) -> list[tuple[Diagnostic, Loc, list[tuple[Loc, str]]]]:
    """The diagnostics to show on the root file of ``a``: its own, and for each ``include`` line
    one error summarising the errors found in what it includes (each a related location)."""
    root = a.root
    own: list[tuple[Diagnostic, Loc, list[tuple[Loc, str]]]] = []
    elsewhere: dict[str, list[Diagnostic]] = defaultdict(list)
    for d in a.law.diagnostics:
        where = span_loc(d.span) if d.span is not None else Loc(root, 0, 0, 0)
        if where.path == root:
            own.append((d, where, related(d)))
        elif d.is_error:
            elsewhere[where.path].append(d)
    if elsewhere:
        for inc in _root_includes(a.index, root):
            reached = _reachable(a.index, inc.name)
            errs = [d for p in reached for d in elsewhere.get(p, ())]
            if not errs:
                continue
            rel = [(span_loc(d.span), f"{d.code}: {d.message}") for d in errs[:20] if d.span is not None]
            first = errs[0]
            n = len(errs)
            summary = Diagnostic("error", first.code, f"the included lawset has {n} error"
                                 f"{'s' if n != 1 else ''}; the first: {first.message}")
            own.append((summary, loc(inc), rel))
    return own


def _root_includes(index: Index, root: str) -> list[Occ]:
    return [o for (p, _), occs in index.by_line.items() if p == root for o in occs if o.kind == INCLUDE]


def _reachable(index: Index, start: str) -> set[str]:
    seen = {start}
    work = [start]
    targets: dict[str, list[str]] = defaultdict(list)
    for o in (o for occs in index.by_line.values() for o in occs if o.kind == INCLUDE):
        targets[o.path].append(o.name)
    while work:
        for t in targets.get(work.pop(), ()):
            if t not in seen:
                seen.add(t)
                work.append(t)
    return seen


# -- hover -----------------------------------------------------------------------------------
def _sup_relation(a: Analysis) -> dict[str, tuple[list[str], list[str]]]:
    """label -> (the rules it is superior to, the rules superior to it)."""
    def make() -> dict[str, tuple[list[str], list[str]]]:
        rel: dict[str, tuple[list[str], list[str]]] = defaultdict(lambda: ([], []))
        for m in a.law.modules:
            for s in m.statements:
                if s.__class__ is ast.Superiority:
                    rel[s.stronger][0].append(s.weaker)
                    rel[s.weaker][1].append(s.stronger)
        return rel
    return a.cached("sup", make)  # type: ignore[return-value]


def opponents(a: Analysis, label: str) -> list[str]:
    """Labels of the rules whose conclusions oppose a conclusion of rule ``label`` (the check's
    own opposition index, :class:`ddlc.lang.check._Opposition`, built once per analysis)."""
    from ddlc.lang.check import _entries, _modes_attack, _Opposition

    theory = a.law.theory
    opp = a.cached("opposition", lambda: _Opposition(theory))
    ground = a.cached("ground_by_label", lambda: _group(theory.rules))
    out: set[str] = set()
    for r in ground.get(label, ()):  # type: ignore[union-attr]
        for h in r.head:
            for o in opp.opponents(h):  # type: ignore[attr-defined]
                e = (opp.neg if o.neg else opp.pos).get(o.atom)  # type: ignore[attr-defined]
                if e is None:
                    continue
                for other, mode in _entries(e):
                    if other != label and _modes_attack(r.mode, mode):
                        out.add(other)
    return sorted(out)


def _group(rules: Iterable) -> dict[str, list]:
    out: dict[str, list] = defaultdict(list)
    for r in rules:
        out[r.label].append(r)
    return out


def _members(a: Analysis, domain: str) -> str:
    decls = a.law.declarations
    if domain not in decls.domains:
        return f"`{domain}` (undeclared)"
    d = decls.domains[domain]
    if d.values is None:
        return f"`{domain}` = {d.lo}..{d.hi}"
    vals = [str(v) for v in d.values]
    shown = ", ".join(vals[:MAX_MEMBERS]) + (f", … ({len(vals)} values)" if len(vals) > MAX_MEMBERS else "")
    return f"`{domain}` = {{{shown}}}"


def _where(path: str, line: int, root: str) -> str:
    shown = os.path.relpath(path, os.path.dirname(root)) if path != root else os.path.basename(path)
    return f"{shown}:{line}"


def hover_rule(a: Analysis, label: str) -> str | None:
    r = a.index.rules.get(label)
    if r is None:
        return None
    mode = f", {_MODES[r.mode]}" if r.mode else ""
    out = [f"**rule {label}** ({r.kind}{mode})",
           "```ddl\n" + printer.rule(r) + "\n```"]
    name, source = r.annotation("name"), r.annotation("source")
    if name:
        out.append(f"`@name` {name}")
    if source:
        out.append(f"`@source` {source}")
    for ann in r.annotations:
        if ann.key not in ("name", "source"):
            out.append(f"`@{ann.key}` {ann.value or ''}".rstrip())
    above, below = _sup_relation(a).get(label, ([], []))
    if above:
        out.append("superior to: " + ", ".join(above))
    if below:
        out.append("inferior to: " + ", ".join(below))
    opp = opponents(a, label)
    if opp:
        out.append("opposing conclusions with: " + ", ".join(opp[:50]) + (" …" if len(opp) > 50 else ""))
    out.append("defined at " + _where(a.index.rule_path[label], r.span.line, a.root))
    return "\n\n".join(out)


def hover_predicate(a: Analysis, pred: str, literal: str | None) -> str:
    decls = a.law.declarations
    out = [f"**predicate {pred}**"]
    if literal and literal != pred:
        out[0] += f" — `{literal}`"
    keys = decls.by_name.get(pred, [])
    for key in keys:
        sig = decls.signatures[key]
        kind = "input" if key in decls.inputs else "pred"
        line = f"`{kind} {sig}`"
        if sig.domains:
            line += " — " + "; ".join(_members(a, d) for d in sig.domains)
        line += f" (declared at {_where(norm(sig.span.path), sig.span.line, a.root)})"
        out.append(line)
    if not keys:
        out.append("not declared (no `pred` or `input` line): its atoms are concluded by rules or facts only")
    uses = [o for o in a.index.occurrences(PRED, pred) if not o.is_def]
    out.append(f"{len(uses)} use{'s' if len(uses) != 1 else ''} in this lawset")
    return "\n\n".join(out)


def hover(a: Analysis, path: str, line: int, col: int) -> tuple[str, Loc] | None:
    """Markdown for what is at the position, and the range it covers."""
    o = a.index.at(path, line, col)
    if o is None:
        return None
    where = Loc(o.path, o.line, o.ext_col, o.ext_end)
    if o.kind == RULE:
        text = hover_rule(a, o.name)
        return (text, where) if text else None
    if o.kind == PRED:
        src = a.index.text(o.path, o.line)[o.ext_col - 1: o.ext_end - 1]
        return hover_predicate(a, o.name, src), where
    if o.kind == DOMAIN:
        return f"**domain** {_members(a, o.name)}", where
    if o.kind == INCLUDE:
        return f"includes `{o.name}`", where
    return None


# -- navigation ------------------------------------------------------------------------------
def definition(a: Analysis, path: str, line: int, col: int) -> list[Loc]:
    o = a.index.at(path, line, col)
    if o is None:
        return []
    if o.kind == INCLUDE:
        return [Loc(o.name, 0, 0, 0)]
    if o.kind == PRED:
        decls = a.law.declarations
        arity_key = None
        src = a.index.text(o.path, o.line)[o.ext_col - 1: o.ext_end - 1]
        if src and "(" in src:
            arity_key = f"{o.name}/{src.count(',') + 1}"
        elif src:
            arity_key = f"{o.name}/0"
        sig = decls.signatures.get(arity_key or "")
        if sig is not None:
            return [Loc(norm(sig.span.path), sig.span.line, sig.span.col, sig.span.col + len(sig.pred))]
        if not a.index.definitions(PRED, o.name):  # undeclared: the rules and facts that conclude it
            return [loc(h) for h in a.index.occurrences(PRED, o.name) if h.head]
    return [loc(d) for d in a.index.definitions(o.kind, o.name)]


def symbol_at(analyses: Sequence[Analysis], path: str, line: int, col: int) -> Occ | None:
    for a in analyses:
        o = a.index.at(path, line, col)
        if o is not None:
            return o
    return None


def references(analyses: Sequence[Analysis], kind: str, name: str, declarations: bool = True) -> list[Loc]:
    """Every occurrence of a rule label or predicate in the given analyses (each place once)."""
    seen: dict[Loc, None] = {}
    for a in analyses:
        for o in a.index.occurrences(kind, name):
            if declarations or not o.is_def:
                seen.setdefault(loc(o), None)
    return sorted(seen, key=lambda x: (x.path, x.line, x.col))


def rename_error(kind: str, new: str) -> str | None:
    """Why ``new`` cannot name a rule (``kind`` RULE) or a predicate, or None."""
    pattern = _LABEL if kind == RULE else _PREDICATE
    if not pattern.fullmatch(new):
        what = "a rule label is a name ([A-Za-z_][A-Za-z0-9_]*)" if kind == RULE else (
            "a predicate starts with a lower-case letter ([a-z][A-Za-z0-9_]*)")
        return f"cannot rename to {new!r}: {what}"
    if new in _RESERVED:
        return f"cannot rename to {new!r}: it is a reserved word"
    return None


# -- symbols ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Symbol:
    name: str
    kind: str  # "rule" | "pred" | "input" | "domain"
    detail: str
    where: Loc


def document_symbols(a: Analysis, path: str) -> list[Symbol]:
    out: list[Symbol] = []
    for s in a.index.statements.get(path, ()):
        if s.__class__ is ast.Rule:
            where = Loc(path, s.span.line, s.span.col, s.span.end_col)
            out.append(Symbol(s.label, RULE, printer.rule(s), where))
        elif s.__class__ is ast.PredDecl:
            for sig in s.signatures:
                out.append(Symbol(str(sig), "input" if s.is_input else PRED, sig.key,
                                  Loc(path, sig.span.line, sig.span.col, sig.span.end_col)))
        elif s.__class__ is ast.Domain:
            out.append(Symbol(s.name, DOMAIN, printer.statement(s)[0],
                              Loc(path, s.span.line, s.span.col, s.span.end_col)))
    return out


def workspace_symbols(analyses: Iterable[Analysis], query: str, limit: int = MAX_ITEMS) -> list[Symbol]:
    q = query.lower()
    seen: dict[tuple[str, Loc], Symbol] = {}
    for a in analyses:
        for path in a.index.statements:
            for sym in document_symbols(a, path):
                if q in sym.name.lower():
                    seen.setdefault((sym.name, sym.where), sym)
                    if len(seen) >= limit:
                        return list(seen.values())
    return list(seen.values())


# -- formatting ------------------------------------------------------------------------------
def formatted(text: str, path: str) -> str | None:
    """The canonical text of a buffer (``ddlc fmt``), or None when it has syntax errors."""
    module, diags = parse_module(text, path)
    if any(d.code == "E001" for d in diags):
        return None
    return printer.module(module)


# -- code actions ----------------------------------------------------------------------------
def misspelt(text: str, col: int, end: int, msg: str, new: str) -> tuple[int, int] | None:
    """Where, in ``text[col-1:end-1]`` of one line, the name a did-you-mean hint replaces is:
    the identifier quoted in the message that is most like the suggestion."""
    quoted = re.findall(r"'([^']*)'", msg)
    names = {m for q in quoted for m in _LABEL.findall(q)} - {new}
    best: tuple[float, int, int] | None = None
    for m in _LABEL.finditer(text, max(col - 1, 0), max(end - 1, 0)):
        if m.group() in names:
            score = difflib.SequenceMatcher(None, m.group(), new).ratio()
            if best is None or score > best[0]:
                best = (score, m.start() + 1, m.end() + 1)
    return (best[1], best[2]) if best else None


def allow_edit(index: Index, rule: ast.Rule, code: str) -> tuple[Loc, str]:
    """The edit that silences ``code`` on ``rule``: extend its ``@allow`` line, or add one."""
    path = index.rule_path[rule.label]
    for ann in rule.annotations:
        if ann.key == "allow":
            text = f"@allow {ann.value} {code}" if ann.value else f"@allow {code}"
            line = index.text(path, ann.span.line)
            return Loc(path, ann.span.line, 1, len(line) + 1), text
    line = index.text(path, rule.span.line)
    indent = line[: len(line) - len(line.lstrip(" \t"))]
    return Loc(path, rule.span.line, 1, 1), f"{indent}@allow {code}\n"


def allow_target(index: Index, path: str, line: int, col: int) -> ast.Rule | None:
    """The rule an ``@allow`` for a warning at this place belongs on: the rule on that line, or
    the stronger rule of a superiority there."""
    r = index.rule_at_line(path, line)
    if r is not None:
        return r
    o = index.at(path, line, col)
    if o is not None and o.kind == RULE:
        return index.rules.get(o.name)
    return None


# -- completion ------------------------------------------------------------------------------
_SUP_PREFIX = re.compile(r"^\s*[A-Za-z_][A-Za-z0-9_]*\s*[<>]\s*[A-Za-z0-9_]*$")
_ARG_CONTEXT = re.compile(r"([a-z][A-Za-z0-9_]*)\(([^()]*)$")


@dataclass(frozen=True)
class Item:
    label: str
    kind: str  # "rule" | "pred" | "const" | "keyword"
    detail: str


def completions(a: Analysis, before: str) -> list[Item]:
    """What may be written at a cursor with ``before`` to its left on its line."""
    if _SUP_PREFIX.match(before):
        return [Item(label, RULE, printer.rule(r)) for label, r in sorted(a.index.rules.items())][:MAX_ITEMS]
    m = _ARG_CONTEXT.search(before)
    if m is not None:
        pred, args = m.group(1), m.group(2)
        position = args.count(",")
        decls = a.law.declarations
        out: list[Item] = []
        for key in decls.by_name.get(pred, []):
            sig = decls.signatures[key]
            if position < len(sig.domains) and sig.domains[position] in decls.domains:
                dom = sig.domains[position]
                out.extend(Item(str(v), "const", f"{dom} ({key})") for v in decls.members(dom)[:MAX_ITEMS])
        return list({i.label: i for i in out}.values())
    decls = a.law.declarations
    items = {}
    for key, sig in decls.signatures.items():
        kind = "input" if key in decls.inputs else "pred"
        items.setdefault(sig.pred, Item(sig.pred, PRED, f"{kind} {sig}"))
    for p in a.index.predicates():
        items.setdefault(p, Item(p, PRED, "concluded by rules"))
    out = sorted(items.values(), key=lambda i: i.label)[:MAX_ITEMS]
    if not before.strip():
        out += [Item(k, "keyword", "statement") for k in sorted(_RESERVED)]
    return out


# -- reasoning -------------------------------------------------------------------------------
def reason(a: Analysis, facts: Sequence[str], engine: str = "native", every: bool = False) -> dict:
    """The conclusions of the analysed lawset for ``facts`` (``ddlc reason --format json``'s
    object: with ``every`` all tags, else only the proved ones, +D and +d, as ``ddlc reason``
    prints); raises :class:`~ddlc.errors.DdlcError` when the lawset has errors or a fact is bad."""
    from ddlc.errors import DdlcError
    from ddlc.lang.diagnostics import render_all
    from ddlc.reason import Reasoner, parse_fact

    errors = [d for d in a.law.diagnostics if d.is_error]
    if errors:
        raise DdlcError(f"the lawset has {len(errors)} error(s):\n{render_all(errors[:5], a.law.sources)}")
    parsed = [parse_fact(f) for f in facts]
    reasoner = a.cached(f"reasoner:{engine}", lambda: Reasoner(a.law, engine=engine))
    out = reasoner.reason(parsed).to_json()  # type: ignore[attr-defined]
    if not every:
        out["conclusions"] = [c for c in out["conclusions"] if c["tag"].startswith("+")]
    known = set(a.law.theory.atoms())
    out["unknown_facts"] = [str(f) for f in parsed if f.atom not in known]
    return out
