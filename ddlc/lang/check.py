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
from collections.abc import Sequence
from typing import Protocol

from ddlc.lang import ast
from ddlc.lang.diagnostics import Diagnostic, did_you_mean, warning
from ddlc.lang.ground import Declarations
from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory


class Checked(Protocol):
    """What the checker reads of a lawset (``ddlc.lang.lawset.Lawset`` has it): the parsed
    modules, the ground theory and the declarations."""

    @property
    def modules(self) -> Sequence[ast.Module]: ...
    @property
    def theory(self) -> Theory: ...
    @property
    def declarations(self) -> Declarations: ...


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


def _entries(e: GRule | dict[str, str | None]):
    """The (label, mode) pairs of one entry of :class:`_Opposition`'s head index."""
    return ((e.label, e.mode),) if e.__class__ is GRule else e.items()  # type: ignore[union-attr]


class _Opposition:
    """Who opposes whom, indexed once by head literal.

    ``pos``/``neg`` map the atom of a head literal ``a``/``~a`` to the one rule heading it, or,
    when rules of several labels head it, to a dict label -> mode.  Nothing is built per rule
    beyond one dict entry per distinct head literal (a lawset of 10^6 rules is checked without
    a set or dict per rule).
    """

    def __init__(self, theory: Theory) -> None:
        self.theory = theory
        pos: dict[str, GRule | dict[str, str | None]] = {}
        neg: dict[str, GRule | dict[str, str | None]] = {}
        for r in theory.rules:
            for h in r.head:
                d = neg if h.neg else pos
                e = d.get(h.atom)
                if e is None:
                    d[h.atom] = r
                elif e.__class__ is GRule:
                    if e.label != r.label:  # type: ignore[union-attr]
                        d[h.atom] = {e.label: e.mode, r.label: r.mode}  # type: ignore[union-attr]
                else:
                    e[r.label] = r.mode  # type: ignore[index]
        self.pos, self.neg = pos, neg
        self.conflicts: dict[GLit, list[GLit]] = defaultdict(list)
        for a, b in theory.conflicts:
            self.conflicts[a].append(b)
            self.conflicts[b].append(a)
        self._heads: dict[str, set[GLit]] | None = None
        self._mode: dict[str, str | None] = {}
        #: set by :meth:`pairs` once it has enumerated every candidate
        self.complete = False

    def opponents(self, lit: GLit) -> list[GLit]:
        c = lit.complement()
        extra = self.conflicts.get(lit)
        return [c, *dict.fromkeys(x for x in extra if x != c)] if extra else [c]

    def _literal_pairs(self):
        """Each unordered pair of opposing head literals once, as two index entries."""
        pos, neg = self.pos, self.neg
        for atom, e in pos.items():
            f = neg.get(atom)
            if f is not None:
                yield e, f
        for a, b in self.theory.conflicts:
            e = (neg if a.neg else pos).get(a.atom)
            f = (neg if b.neg else pos).get(b.atom)
            if e is not None and f is not None:
                yield e, f

    def pairs(self, budget: int):
        """Unordered opposing label pairs ``(a, b)``, ``a < b`` (a pair may come more than once,
        through several literals), enumerating at most ``budget`` candidates; :attr:`complete`
        says afterwards whether the enumeration got through every candidate."""
        self.complete = False
        seen = 0
        for e, f in self._literal_pairs():
            for rl, rm in _entries(e):
                for sl, sm in _entries(f):
                    seen += 1
                    if seen > budget:
                        return
                    if rl != sl and _modes_attack(rm, sm):
                        yield (rl, sl) if rl < sl else (sl, rl)
        self.complete = True

    def oppose_among(self, labels: set[str]) -> None:
        """Index the heads of the rules labelled ``labels`` for :meth:`oppose` (one pass)."""
        heads: dict[str, set[GLit]] = defaultdict(set)
        for r in self.theory.rules:
            if r.label in labels:
                self._mode[r.label] = r.mode
                heads[r.label].update(r.head)
        self._heads = heads

    def oppose(self, a: str, b: str) -> bool:
        """Whether rules labelled a and b have opposing heads (both among those given to
        :meth:`oppose_among`; work: the smaller head set)."""
        assert self._heads is not None, "call oppose_among first"
        if a == b or a not in self._mode or b not in self._mode:
            return False
        if not _modes_attack(self._mode[a], self._mode[b]):
            return False
        ha, hb = self._heads[a], self._heads[b]
        if len(ha) > len(hb):
            ha, hb = hb, ha
        return any(o in hb for h in ha for o in self.opponents(h))


def opposing_pairs(theory: Theory) -> set[tuple[str, str]]:
    """Unordered label pairs of rules whose heads oppose (complement or declared conflict)."""
    return set(_Opposition(theory).pairs(budget=10**18))


#: W201 examines at most MAX_PAIRS + 4 per ground rule candidate pairs (then says it stopped).
MAX_PAIRS = 10_000
#: W201 lists at most this many pairs of rules (then says that there are more).
MAX_W201 = 1_000
#: At most this many warnings get a did-you-mean hint (each costs a comparison with many names).
MAX_HINTS = 100


def _can_hold(b: GBody, derivable: dict[str | None, tuple[set[str], set[str]]],
              inputs: set[str]) -> bool:
    """Whether body element ``b`` can hold; ``derivable[mode][neg]`` holds the atoms of the
    literals some fact or non-defeater rule of that mode concludes."""
    if b.modal is not None and b.negated:
        return True  # a weak permission / non-obligation can always hold
    lit = b.lit
    if b.modal is None:
        return lit.atom in derivable[None][lit.neg] or lit.atom in inputs
    if b.modal == "O":
        return lit.atom in derivable["O"][lit.neg]
    return lit.atom in derivable["P"][lit.neg] or lit.atom in derivable["O"][lit.neg]


class _RuleNodes:
    """Label -> the AST rule of that label, over the modules' statements as stored: a plain
    line's record (``ast.PlainRule``) becomes its node only when looked up, so a warning about
    a few rules of a 10^6-rule lawset does not build a node per rule."""

    def __init__(self, modules: list[ast.Module]) -> None:
        Rule, Plain = ast.Rule, ast.PlainRule  # noqa: N806
        self._raw = {s[2] if s.__class__ is Plain else s.label: s  # type: ignore[index, union-attr]
                     for m in modules for s in ast.raw_statements(m)
                     if s.__class__ is Plain or isinstance(s, Rule)}

    def __contains__(self, label: object) -> bool:
        return label in self._raw

    def get(self, label: str) -> ast.Rule | None:
        s = self._raw.get(label)
        return s.full() if s.__class__ is ast.PlainRule else s  # type: ignore[union-attr, return-value]

    def located(self, label: str) -> ast.Rule | ast.PlainRule:
        """The rule or its record, for its ``label``, ``span`` and ``label_span`` (the same
        spans as its node's: a warning needs no node)."""
        return self._raw[label]  # type: ignore[return-value]

    def allowed(self, label: str) -> set[str]:
        """The codes the rule's ``@allow`` silences: none for a record (its node has no
        annotations), so no node is built for it."""
        s = self._raw.get(label)
        if s is None or s.__class__ is ast.PlainRule:
            return set()
        return allowed_codes(s)  # type: ignore[arg-type]

    def __getitem__(self, label: str) -> ast.Rule:
        r = self.get(label)
        if r is None:
            raise KeyError(label)
        return r


def check_lawset(law: Checked, allow: set[str] | None = None) -> list[Diagnostic]:
    """The warnings of a lawset whose structure grounded (errors are reported elsewhere).

    Linear in the lawset (opposing rules are found through an index by head literal), except
    W201, whose output may be quadratic: it examines a bounded number of candidate pairs and
    lists a bounded number of them.
    """
    allow = set(allow or ())
    theory = law.theory
    out: list[Diagnostic] = []
    allowed: dict[str, set[str]] = {}
    hints = [MAX_HINTS]
    by_label: list[_RuleNodes] = []

    def rules() -> _RuleNodes:
        """The AST rule of each label (indexed when a warning first needs it)."""
        if not by_label:
            by_label.append(_RuleNodes(law.modules))
        return by_label[0]

    def silenced(code: str, *labels: str) -> bool:
        if code in allow:
            return True
        for x in labels:
            got = allowed.get(x)
            if got is None:
                got = allowed[x] = rules().allowed(x)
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
    if "W201" not in allow:
        budget = MAX_PAIRS + 4 * len(theory.rules)
        sup_labels: set[tuple[str, str]] = set()
        if theory.superiority:
            ids = {x for pair in theory.superiority for x in pair}
            label_of = {r.id: r.label for r in theory.rules if r.id in ids}
            for a, b in theory.superiority:
                la, lb = label_of[a], label_of[b]
                sup_labels.add((la, lb) if la < lb else (lb, la))
        listed: set[tuple[str, str]] = set()
        more = False
        for pair in index.pairs(budget):
            if pair in listed or pair in sup_labels or silenced("W201", *pair):
                continue
            if len(listed) >= MAX_W201:
                more = True
                break
            listed.add(pair)
        for a, b in sorted(listed):
            ra, rb = rules().located(a), rules().located(b)
            later = max(ra, rb, key=lambda r: (r.span.path, r.span.line))
            other = rb if later is ra else ra
            out.append(warning(
                "W201", f"rules {a} and {b} have opposing conclusions and no superiority between them",
                later.label_span,
                hint=f"add '{a} > {b}' or '{b} > {a}', or '@allow W201' on one of them if the "
                "ambiguity is intended",
                notes=(f"{other.label} is at {other.span}",)))
        if more:
            out.append(warning(
                "W201", f"more opposing rules than listed: the search for rules with opposing "
                f"conclusions and no superiority stopped after {MAX_W201:,} of them",
                None, hint="the warnings above are a sample; give such rules superiorities"))
        elif not index.complete:
            out.append(warning(
                "W201", f"more opposing rules than checked: the search for rules with opposing "
                f"conclusions and no superiority stopped after {budget:,} candidate pairs",
                None, hint="the warnings above are a sample; give such rules superiorities"))
    sup_classes = (ast.Superiority, ast.PlainSup)
    sups = [s for m in law.modules for s in ast.raw_statements(m) if s.__class__ in sup_classes]
    if sups and "W204" not in allow:
        known_labels = rules()
        index.oppose_among({x for s in sups for x in (s.stronger, s.weaker)})
        for s in sups:
            if s.stronger in known_labels and s.weaker in known_labels:
                if index.oppose(s.stronger, s.weaker):
                    continue
                if not silenced("W204", s.stronger, s.weaker):
                    out.append(warning("W204", f"{s.stronger} and {s.weaker} never oppose each other; "
                                       "this superiority has no effect", s.span))

    # W202: rules that can never fire
    derivable: dict[str | None, tuple[set[str], set[str]]] = {
        None: (set(), set()), "O": (set(), set()), "P": (set(), set())}
    for f in theory.facts:
        derivable[None][f.neg].add(f.atom)
    DEFEATER = Kind.DEFEATER  # noqa: N806
    for r in theory.rules:
        if r.kind is not DEFEATER:
            sets = derivable[r.mode]
            for h in r.head:
                sets[h.neg].add(h.atom)
    inputs = set(theory.inputs)
    plain = derivable[None]
    fires: set[str] = set()
    blocker: dict[str, GBody] = {}
    for r in theory.rules:
        for b in r.body:
            if b.modal is None:  # the common element, inline
                lit = b.lit
                if lit.atom in plain[lit.neg] or lit.atom in inputs:
                    continue
            elif _can_hold(b, derivable, inputs):
                continue
            if r.label not in blocker:
                blocker[r.label] = b
            break
        else:
            fires.add(r.label)
    known: set[str] | None = None
    for label, b in blocker.items():
        if label not in fires and not silenced("W202", label):
            if known is None:
                known = {a.split("(")[0] for a in theory.inputs}
                known |= {a.split("(")[0] for pair in derivable.values() for atoms in pair
                          for a in atoms}
            pred = b.lit.atom.split("(")[0]
            r = rules().get(label)
            out.append(warning(
                "W202", f"rule {label} can never fire: nothing establishes '{b}'",
                r.span if r is not None else None,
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
