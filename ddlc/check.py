"""Warnings about a well-formed lawset (the errors come from parsing and grounding).

- W201 opposing rules with no superiority between them;
- W202 a rule that can never fire (a body element nothing can establish);
- W203 a declaration nothing uses;
- W204 a superiority between rules that never oppose each other.

A rule annotated ``@allow W201`` (codes separated by spaces or commas) silences that warning
for itself; ``ddlc check --allow W201`` silences it everywhere.
"""

from __future__ import annotations

from collections import defaultdict
from typing import TYPE_CHECKING

from ddlc import ast
from ddlc.diagnostics import Diagnostic, did_you_mean, warning
from ddlc.theory import GBody, GLit, GRule, Kind, Theory

if TYPE_CHECKING:
    from ddlc.lawset import Lawset


def allowed_codes(rule: ast.Rule) -> set[str]:
    out: set[str] = set()
    for a in rule.annotations:
        if a.key == "allow" and a.value:
            out.update(c.strip() for c in a.value.replace(",", " ").split())
    return out


def _heads(r: GRule) -> list[tuple[GLit, int]]:
    return [(h, i) for i, h in enumerate(r.head)]


def _attacks(r: GRule, s: GRule) -> bool:
    """Whether rules r and s have opposing heads in the same layer (either may attack the other)."""
    if r.mode is None and s.mode is None:
        return True
    modes = {r.mode, s.mode}
    return "O" in modes and modes <= {"O", "P"}


def opposing_pairs(theory: Theory) -> set[tuple[str, str]]:
    """Unordered label pairs of rules whose heads oppose (complement or declared conflict)."""
    by_head: dict[GLit, list[GRule]] = defaultdict(list)
    for r in theory.rules:
        for h, _ in _heads(r):
            by_head[h].append(r)
    pairs: set[tuple[str, str]] = set()
    for lit, rs in by_head.items():
        for opp in theory.opponents(lit):
            for s in by_head.get(opp, ()):
                for r in rs:
                    if r.label != s.label and _attacks(r, s):
                        pairs.add((min(r.label, s.label), max(r.label, s.label)))
    return pairs


def _can_hold(b: GBody, derivable: set[tuple[str | None, GLit]], inputs: set[str]) -> bool:
    if b.modal is not None and b.negated:
        return True  # a weak permission / non-obligation can always hold
    if b.modal is None:
        return b.lit.atom in inputs or (None, b.lit) in derivable
    if b.modal == "O":
        return ("O", b.lit) in derivable
    return ("P", b.lit) in derivable or ("O", b.lit) in derivable


def check_lawset(law: Lawset, allow: set[str] | None = None) -> list[Diagnostic]:
    """The warnings of a lawset whose structure grounded (errors are reported elsewhere)."""
    allow = set(allow or ())
    rules: dict[str, ast.Rule] = {r.label: r for m in law.modules for r in m.rules()}
    theory = law.theory
    out: list[Diagnostic] = []

    def silenced(code: str, *labels: str) -> bool:
        return code in allow or any(code in allowed_codes(rules[x]) for x in labels if x in rules)

    # W201 / W204
    opposing = opposing_pairs(theory)
    sup_labels: set[tuple[str, str]] = set()
    label_of = {r.id: r.label for r in theory.rules}
    for a, b in theory.superiority:
        la, lb = label_of[a], label_of[b]
        sup_labels.add((min(la, lb), max(la, lb)))
    for a, b in sorted(opposing):
        if (a, b) in sup_labels or silenced("W201", a, b):
            continue
        later = max(rules[a], rules[b], key=lambda r: (r.span.path, r.span.line))
        other = rules[b] if later is rules[a] else rules[a]
        out.append(warning(
            "W201", f"rules {a} and {b} have opposing conclusions and no superiority between them",
            later.label_span,
            hint=f"add '{a} > {b}' or '{b} > {a}', or '@allow W201' on one of them if the "
            "ambiguity is intended",
            notes=(f"{other.label} is at {other.span}",)))
    for m in law.modules:
        for s in m.statements:
            if isinstance(s, ast.Superiority) and s.stronger in rules and s.weaker in rules:
                pair = (min(s.stronger, s.weaker), max(s.stronger, s.weaker))
                if pair not in opposing and not silenced("W204", s.stronger, s.weaker):
                    out.append(warning("W204", f"{s.stronger} and {s.weaker} never oppose each other; "
                                       "this superiority has no effect", s.span))

    # W202: rules that can never fire
    derivable: set[tuple[str | None, GLit]] = {(None, f) for f in theory.facts}
    for r in theory.rules:
        for h in r.head:
            if r.kind is Kind.DEFEATER:
                continue
            derivable.add((r.mode, h))
    inputs = set(theory.inputs)
    fires: dict[str, bool] = defaultdict(bool)
    blocker: dict[str, GBody] = {}
    for r in theory.rules:
        dead = next((b for b in r.body if not _can_hold(b, derivable, inputs)), None)
        if dead is None:
            fires[r.label] = True
        else:
            fires[r.label] |= False
            blocker.setdefault(r.label, dead)
    for label, ok in fires.items():
        if not ok and not silenced("W202", label):
            b = blocker[label]
            known = {a.split("(")[0] for a in theory.inputs}
            known |= {lit.atom.split("(")[0] for _, lit in derivable}
            pred = b.lit.atom.split("(")[0]
            out.append(warning(
                "W202", f"rule {label} can never fire: nothing establishes '{b}'",
                rules[label].span if label in rules else None,
                hint=did_you_mean(pred, known - {pred})
                or "declare it as an input, add a fact, or add a rule that concludes it"))

    # W203: unused declarations
    used_preds: set[str] = set()
    for m in law.modules:
        for s in m.statements:
            lits: list[ast.Literal] = []
            if isinstance(s, ast.Rule):
                lits = [b.literal for b in s.body] + list(s.head)
            elif isinstance(s, ast.Fact):
                lits = [s.literal]
            elif isinstance(s, ast.Conflict):
                lits = list(s.literals)
            used_preds.update(lit.atom.signature for lit in lits)
    used_domains = {d for sig in law.declarations.signatures.values() for d in sig.domains}
    for name, dom in law.declarations.domains.items():
        if name not in used_domains and "W203" not in allow:
            out.append(warning("W203", f"domain '{name}' is declared but no predicate uses it", dom.span))
    for key, sig in law.declarations.signatures.items():
        if key not in used_preds and key not in law.declarations.inputs and "W203" not in allow:
            out.append(warning("W203", f"predicate '{key}' is declared but never used", sig.span))
    return out
