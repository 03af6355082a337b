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


def _modes_attack(a: str | None, b: str | None) -> bool:
    """Whether heads of rules with modes a and b oppose in the same layer."""
    if a is None and b is None:
        return True
    modes = {a, b}
    return "O" in modes and modes <= {"O", "P"}


def _attacks(r: GRule, s: GRule) -> bool:
    """Whether rules r and s have opposing heads in the same layer (either may attack the other)."""
    return _modes_attack(r.mode, s.mode)


class _Opposition:
    """Who opposes whom, indexed once: head literal -> labels, label -> heads, literal -> opponents."""

    def __init__(self, theory: Theory) -> None:
        self.by_head: dict[GLit, dict[str, str | None]] = defaultdict(dict)
        self.heads: dict[str, set[GLit]] = defaultdict(set)
        self.mode: dict[str, str | None] = {}
        for r in theory.rules:
            self.mode[r.label] = r.mode
            for h in r.head:
                self.by_head[h][r.label] = r.mode
                self.heads[r.label].add(h)
        self.conflicts: dict[GLit, list[GLit]] = defaultdict(list)
        for a, b in theory.conflicts:
            self.conflicts[a].append(b)
            self.conflicts[b].append(a)

    def opponents(self, lit: GLit) -> list[GLit]:
        c = lit.complement()
        extra = self.conflicts.get(lit)
        return [c, *dict.fromkeys(x for x in extra if x != c)] if extra else [c]

    def oppose(self, a: str, b: str) -> bool:
        """Whether rules labelled a and b have opposing heads (work: the smaller head set)."""
        if a == b or a not in self.mode or b not in self.mode:
            return False
        if not _modes_attack(self.mode[a], self.mode[b]):
            return False
        ha, hb = self.heads[a], self.heads[b]
        if len(ha) > len(hb):
            ha, hb = hb, ha
        return any(o in hb for h in ha for o in self.opponents(h))

    def pairs(self, budget: int) -> tuple[set[tuple[str, str]], bool]:
        """Unordered opposing label pairs, enumerating at most ``budget`` candidates;
        the flag says whether the enumeration was complete."""
        out: set[tuple[str, str]] = set()
        seen = 0
        for lit, rs in self.by_head.items():
            for opp in self.opponents(lit):
                ss = self.by_head.get(opp)
                if not ss:
                    continue
                for sl, sm in ss.items():
                    for rl, rm in rs.items():
                        seen += 1
                        if seen > budget:
                            return out, False
                        if rl != sl and _modes_attack(rm, sm):
                            out.add((rl, sl) if rl < sl else (sl, rl))
        return out, True


def opposing_pairs(theory: Theory) -> set[tuple[str, str]]:
    """Unordered label pairs of rules whose heads oppose (complement or declared conflict)."""
    return _Opposition(theory).pairs(budget=10**18)[0]


#: W201 examines at most MAX_PAIRS + 4 per ground rule candidate pairs (then says it stopped).
MAX_PAIRS = 10_000
#: At most this many warnings get a did-you-mean hint (each costs a comparison with many names).
MAX_HINTS = 100


def _can_hold(b: GBody, derivable: set[tuple[str | None, GLit]], inputs: set[str]) -> bool:
    if b.modal is not None and b.negated:
        return True  # a weak permission / non-obligation can always hold
    if b.modal is None:
        return b.lit.atom in inputs or (None, b.lit) in derivable
    if b.modal == "O":
        return ("O", b.lit) in derivable
    return ("P", b.lit) in derivable or ("O", b.lit) in derivable


def check_lawset(law: Lawset, allow: set[str] | None = None) -> list[Diagnostic]:
    """The warnings of a lawset whose structure grounded (errors are reported elsewhere).

    Linear in the lawset (opposing rules are found through an index by head literal), except
    W201, whose output may be quadratic: it examines a bounded number of candidate pairs.
    """
    allow = set(allow or ())
    rules: dict[str, ast.Rule] = {r.label: r for m in law.modules for r in m.rules()}
    theory = law.theory
    out: list[Diagnostic] = []
    allowed: dict[str, set[str]] = {}
    hints = [MAX_HINTS]

    def silenced(code: str, *labels: str) -> bool:
        if code in allow:
            return True
        for x in labels:
            if x in rules:
                got = allowed.get(x)
                if got is None:
                    got = allowed[x] = allowed_codes(rules[x])
                if code in got:
                    return True
        return False

    def hint(name: str, candidates) -> str | None:
        if hints[0] <= 0:
            return None
        hints[0] -= 1
        return did_you_mean(name, candidates)

    # W201 / W204
    index = _Opposition(theory)
    budget = MAX_PAIRS + 4 * len(theory.rules)
    opposing, complete = index.pairs(budget)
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
    if not complete and "W201" not in allow:
        out.append(warning(
            "W201", f"more opposing rules than checked: the search for rules with opposing "
            f"conclusions and no superiority stopped after {budget:,} candidate pairs",
            None, hint="the warnings above are a sample; give such rules superiorities"))
    for m in law.modules:
        for s in m.statements:
            if isinstance(s, ast.Superiority) and s.stronger in rules and s.weaker in rules:
                pair = (min(s.stronger, s.weaker), max(s.stronger, s.weaker))
                if pair in opposing or (not complete and index.oppose(s.stronger, s.weaker)):
                    continue
                if not silenced("W204", s.stronger, s.weaker):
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
    known: set[str] | None = None
    for label, ok in fires.items():
        if not ok and not silenced("W202", label):
            b = blocker[label]
            if known is None:
                known = {a.split("(")[0] for a in theory.inputs}
                known |= {lit.atom.split("(")[0] for _, lit in derivable}
            pred = b.lit.atom.split("(")[0]
            out.append(warning(
                "W202", f"rule {label} can never fire: nothing establishes '{b}'",
                rules[label].span if label in rules else None,
                hint=hint(pred, (k for k in known if k != pred))
                or "declare it as an input, add a fact, or add a rule that concludes it"))
    # W203: unused declarations
    used_preds: set[str] = set()
    declared = {sig.pred for sig in law.declarations.signatures.values()}
    for m in law.modules if declared and "W203" not in allow else ():
        for s in m.statements:
            lits: list[ast.Literal] = []
            if isinstance(s, ast.Rule):
                lits = [b.literal for b in s.body] + list(s.head)
            elif isinstance(s, ast.Fact):
                lits = [s.literal]
            elif isinstance(s, ast.Conflict):
                lits = list(s.literals)
            used_preds.update(lit.atom.signature for lit in lits if lit.atom.pred in declared)
    used_domains = {d for sig in law.declarations.signatures.values() for d in sig.domains}
    for name, dom in law.declarations.domains.items():
        if name not in used_domains and "W203" not in allow:
            out.append(warning("W203", f"domain '{name}' is declared but no predicate uses it", dom.span))
    for key, sig in law.declarations.signatures.items():
        if key not in used_preds and key not in law.declarations.inputs and "W203" not in allow:
            out.append(warning("W203", f"predicate '{key}' is declared but never used", sig.span))
    return out
