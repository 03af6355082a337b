"""Grounding: rule schemas over declared finite domains → a ground :class:`~ddlc.lang.theory.Theory`.

A variable takes its domain from the declared signature (``pred``/``input``) of a predicate
whose argument position it occupies.  Structural errors of the lawset (duplicate labels,
unknown or cyclic superiority, unsafe or ungroundable variables, ill-formed chains, …) are
reported here as diagnostics; the rules they affect are left out of the theory.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import field
from operator import attrgetter, itemgetter

from ddlc.lang import ast
from ddlc.lang.diagnostics import Diagnostic, did_you_mean, error
from ddlc.lang.theory import GBody, GLit, GRule, Kind, SourceRef, Theory, new_plain_body, plain_rule
from ddlc.lang.values import Value, assign, value


class PendingSource:
    """A ground rule's source before anyone asked for it: the AST rule, printed (canonical
    text, :mod:`ddlc.lang.printer`) on the first ``GRule.source``.  Grounding 10^6 rules makes
    no text; the theory layer never imports the printer."""

    __slots__ = ("rule",)

    def __init__(self, rule: ast.Rule) -> None:
        self.rule = rule

    def resolve(self) -> SourceRef:
        from ddlc.lang.printer import rule as rule_text

        span = self.rule.span
        return SourceRef(span.path, span.line, span.col, rule_text(self.rule))

    def __reduce__(self) -> tuple:
        return PendingSource, (self.rule,)


@value(frozen=True)
class Limits(Value):
    """How far grounding may expand a lawset before it refuses (E117) instead of running long.

    ``per_rule`` bounds the ground instances of one rule, conflict or input schema;
    ``total`` bounds everything grounding expands from variables (instances of rules with
    variables, conflict pairs, input atoms, superiority pairs between instances); rules and
    facts written without variables count nothing: they are as big as the text.  ``domain``
    bounds the values of one declared domain.
    """

    per_rule: int = 100_000
    total: int = 500_000
    domain: int = 100_000

    def __init__(self, per_rule: int = 100_000, total: int = 500_000, domain: int = 100_000) -> None:
        assign(self, per_rule=per_rule, total=total, domain=domain)


#: The limits :func:`ddlc.lang.lawset.analyse` uses unless told otherwise.
DEFAULT_LIMITS = Limits()
#: Kept for callers of the old constant: the default per-rule limit.
MAX_INSTANCES = DEFAULT_LIMITS.per_rule
#: At most this many errors of one lawset get a did-you-mean hint.
MAX_HINTS = 100


@value(hashable=False)
class Declarations(Value):
    """Domains and predicate signatures collected from every module of a lawset."""

    domains: dict[str, ast.Domain] = field(default_factory=dict)
    signatures: dict[str, ast.Signature] = field(default_factory=dict)  # "pred/arity" -> sig
    inputs: dict[str, ast.Signature] = field(default_factory=dict)
    by_name: dict[str, list[str]] = field(default_factory=lambda: defaultdict(list))
    _members: dict[str, tuple[ast.Const, ...]] = field(default_factory=dict, repr=False)
    _member_sets: dict[str, frozenset[ast.Const]] = field(default_factory=dict, repr=False)

    def __init__(self, domains: dict[str, ast.Domain] | None = None,
                 signatures: dict[str, ast.Signature] | None = None,
                 inputs: dict[str, ast.Signature] | None = None,
                 by_name: dict[str, list[str]] | None = None,
                 _members: dict[str, tuple[ast.Const, ...]] | None = None,
                 _member_sets: dict[str, frozenset[ast.Const]] | None = None) -> None:
        self.domains = {} if domains is None else domains
        self.signatures = {} if signatures is None else signatures
        self.inputs = {} if inputs is None else inputs
        self.by_name = defaultdict(list) if by_name is None else by_name
        self._members = {} if _members is None else _members
        self._member_sets = {} if _member_sets is None else _member_sets

    def members(self, domain: str) -> tuple[ast.Const, ...]:
        got = self._members.get(domain)
        if got is None:
            got = self._members[domain] = self.domains[domain].members()
        return got

    def size(self, domain: str) -> int:
        d = self.domains[domain]
        if d.values is not None:
            return len(d.values)
        assert d.lo is not None and d.hi is not None
        return d.hi - d.lo + 1

    def contains(self, domain: str, value: ast.Const) -> bool:
        got = self._member_sets.get(domain)
        if got is None:
            got = self._member_sets[domain] = frozenset(self.members(domain))
        return value in got


def collect_declarations(statements: Iterable[ast.Statement], diags: list[Diagnostic],
                         limits: Limits = DEFAULT_LIMITS) -> Declarations:
    decls = Declarations()
    Domain, PredDecl = ast.Domain, ast.PredDecl  # noqa: N806
    domains: list[ast.Domain] = []
    preds: list[ast.PredDecl] = []
    for s in statements:  # one pass over a lawset's statements, most of them rules
        cls = s.__class__
        if cls is Domain:
            domains.append(s)  # type: ignore[arg-type]
        elif cls is PredDecl:
            preds.append(s)  # type: ignore[arg-type]
    for s in domains:
        if s.name in decls.domains:
            diags.append(error("E114", f"domain '{s.name}' is declared twice", s.span,
                               notes=(f"first declared at {decls.domains[s.name].span}",)))
            continue
        if s.values is None and s.lo is not None and s.hi is not None and s.lo > s.hi:
            diags.append(error("E116", f"domain '{s.name}' is empty: {s.lo} > {s.hi}", s.span))
            continue
        if s.values is not None and len(set(s.values)) != len(s.values):
            diags.append(error("E116", f"domain '{s.name}' lists a value twice", s.span))
            continue
        n = len(s.values) if s.values is not None else (s.hi or 0) - (s.lo or 0) + 1
        if n > limits.domain:
            diags.append(error("E117", f"domain '{s.name}' has {n:,} values; the limit is "
                               f"{limits.domain:,}", s.span))
            continue
        decls.domains[s.name] = s
    hints = MAX_HINTS
    for s in preds:
        for sig in s.signatures:
            bad = [d for d in sig.domains if d not in decls.domains]
            for d in bad:
                hints -= 1
                diags.append(error("E108", f"unknown domain '{d}' in the signature of '{sig.pred}'",
                                   sig.span, hint=did_you_mean(d, decls.domains) if hints >= 0 else None))
            if bad:
                continue
            old = decls.signatures.get(sig.key)
            if old is not None and old.domains != sig.domains:
                diags.append(error("E114", f"predicate '{sig.key}' is declared twice with different "
                                   "domains", sig.span, notes=(f"first declared at {old.span}",)))
                continue
            decls.signatures[sig.key] = sig
            decls.by_name[sig.pred].append(sig.key)
            if s.is_input:
                decls.inputs[sig.key] = sig
    return decls


_KIND = {k.value: k for k in Kind}
_NAMES = attrgetter("stronger", "weaker")
_FIRST, _SECOND = itemgetter(0), itemgetter(1)


def _ground_text(atom: ast.Atom) -> str | None:
    """The text of an atom without variables (``in_cell(4)``), or None if it has one."""
    args = atom.args
    if not args:
        return atom.pred
    for a in args:
        if a.__class__ is ast.Var:
            return None
    return _atom_text(atom.pred, [a.value for a in args])


def _atom_text(pred: str, args: Iterable[object]) -> str:
    a = list(args)
    return pred if not a else f"{pred}({','.join(str(x) for x in a)})"


class Grounder:
    """Grounds the statements of a lawset (all modules, includes resolved) into a Theory."""

    def __init__(self, statements: list[ast.Statement], limits: Limits = DEFAULT_LIMITS) -> None:
        self.statements = statements
        self.limits = limits
        self.diags: list[Diagnostic] = []
        self.decls = collect_declarations(statements, self.diags, limits)
        self.expanded = 0  # instances made from variables so far (bounded by limits.total)
        self._hints = MAX_HINTS
        # One GLit per ground literal, shared by every rule and fact that mentions it (they are
        # values): a large lawset keeps one object, not one per use.  Each is kept as the plain
        # body element over it (a GBody holds its GLit), keyed by the atom's text, [0] positive,
        # [1] negated; dropped once the theory is built.
        self._plain: tuple[dict[str, GBody], dict[str, GBody]] = ({}, {})

    def _gbody(self, text: str, neg: bool) -> GBody:
        """The plain body element ``text`` / ``~text`` (and through it the literal)."""
        cache = self._plain[neg]
        g = cache.get(text)
        return new_plain_body(cache, text, neg) if g is None else g

    def _glit(self, text: str, neg: bool) -> GLit:
        return self._gbody(text, neg).lit

    def _hint(self, name: str, candidates: Iterable[str]) -> str | None:
        """did-you-mean for the first MAX_HINTS errors only (each compares with many names)."""
        if self._hints <= 0:
            return None
        self._hints -= 1
        return did_you_mean(name, candidates)

    def _within_limits(self, doms: dict[str, str], what: str, span: ast.Span, per: int = 1) -> bool:
        """Whether grounding ``what`` over ``doms`` stays within the limits (else an E117)."""
        if not doms:
            return True
        size = per
        for d in doms.values():
            size *= self.decls.size(d)
        shown = ", ".join(f"{v} over '{d}' ({self.decls.size(d):,} values)" for v, d in doms.items())
        if size > self.limits.per_rule:
            self.diags.append(error(
                "E117", f"{what} would have {size:,} ground instances ({shown}); the limit is "
                f"{self.limits.per_rule:,} per statement", span,
                hint="narrow the domains, or raise the limit (Limits(per_rule=...))"))
            return False
        if self.expanded + size > self.limits.total:
            self.diags.append(error(
                "E117", f"{what} would bring the lawset to {self.expanded + size:,} ground instances "
                f"({shown}); the limit is {self.limits.total:,} in total", span,
                hint="narrow the domains, or raise the limit (Limits(total=...))"))
            return False
        self.expanded += size
        return True

    # -- variables --------------------------------------------------------------------------
    def _check_atom(self, atom: ast.Atom) -> None:
        """Arity and constant-domain checks of one atom against its declaration."""
        if atom.signature in self.decls.signatures:
            sig = self.decls.signatures[atom.signature]
            for arg, dom in zip(atom.args, sig.domains, strict=True):
                if isinstance(arg, ast.Const) and not self.decls.contains(dom, arg):
                    self.diags.append(error(
                        "E110", f"'{arg}' is not in domain '{dom}' of {atom.pred}'s argument",
                        atom.span, hint=self._hint(str(arg), (str(m) for m in self.decls.members(dom)))))
        elif atom.pred in self.decls.by_name:
            arities = ", ".join(self.decls.by_name[atom.pred])
            self.diags.append(error("E109", f"'{atom.pred}' has {len(atom.args)} argument(s) here but "
                                    f"is declared as {arities}", atom.span))

    def _var_domains(self, atoms: list[ast.Atom], span: ast.Span, what: str) -> dict[str, str] | None:
        doms: dict[str, str] = {}
        ok = True
        for atom in atoms:
            sig = self.decls.signatures.get(atom.signature)
            for i, arg in enumerate(atom.args):
                if not isinstance(arg, ast.Var):
                    continue
                if sig is None:
                    continue
                d = sig.domains[i]
                if doms.setdefault(arg.name, d) != d:
                    self.diags.append(error(
                        "E115", f"variable {arg.name} ranges over '{doms[arg.name]}' and '{d}'",
                        atom.span))
                    ok = False
        for atom in atoms:
            for v in atom.variables():
                if v not in doms:
                    self.diags.append(error(
                        "E105", f"cannot ground variable {v} in {what}: '{atom.pred}/{len(atom.args)}' "
                        "has no declared argument domains", atom.span,
                        hint=self._hint(atom.pred, self.decls.by_name)
                        or f"declare it, e.g. 'pred {atom.pred}({', '.join('dom' for _ in atom.args)})'"))
                    ok = False
                    doms[v] = "?"
        return doms if ok else None

    def _assignments(self, doms: dict[str, str]) -> Iterable[dict[str, ast.Const]]:
        names = sorted(doms)
        pools = [self.decls.members(doms[n]) for n in names]
        for combo in itertools.product(*pools):
            yield dict(zip(names, combo, strict=True))

    def _lit(self, lit: ast.Literal, env: dict[str, ast.Const]) -> GLit:
        args = [env[a.name].value if isinstance(a, ast.Var) else a.value for a in lit.atom.args]
        return self._glit(_atom_text(lit.atom.pred, args), lit.negated)

    # -- rules -------------------------------------------------------------------------------
    def _rule_form_ok(self, r: ast.Rule) -> bool:
        ok = True
        if len(r.head) > 1:
            if r.kind != "defeasible" or r.mode not in ("O",):
                self.diags.append(error(
                    "E106", f"compensation chain in rule {r.label} needs a defeasible [O] rule "
                    f"(this one is {r.kind}{' [' + r.mode + ']' if r.mode else ''})", r.span))
                ok = False
            if len(set(r.head)) != len(r.head):
                self.diags.append(error("E106", f"chain of rule {r.label} repeats an element", r.span))
                ok = False
        if r.kind == "strict" and r.mode is not None:
            self.diags.append(error("E111", f"strict rule {r.label} has mode [{r.mode}]; deontic "
                                    "rules must be defeasible (=>) or defeaters (~>)", r.span))
            ok = False
        if r.kind == "defeater" and r.mode == "P":
            self.diags.append(error("E111", f"defeater {r.label} has mode [P]; permissions already "
                                    "only block: write a defeasible [P] rule", r.span))
            ok = False
        return ok

    def _ground_plain(self, r: ast.Rule) -> GRule | None:
        """The one ground rule of a rule without variables in an ordinary form, built directly
        (the general path below gives the same rule); None when the general path is needed."""
        head = r.head
        mode = r.mode
        kind = r.kind
        if len(head) != 1 or (mode is not None and kind != "defeasible"
                              and (kind == "strict" or mode == "P")):
            return None
        plain = self._plain
        body = []
        for b in r.body:
            lit = b.literal
            text = _ground_text(lit.atom)
            if text is None:
                return None
            modal = b.modal
            if modal is None:
                g = plain[lit.negated].get(text)
                body.append(g if g is not None else self._gbody(text, lit.negated))
            elif modal == "F":
                body.append(GBody(self._glit(text, not lit.negated), "O", b.modal_negated))
            else:
                body.append(GBody(self._glit(text, lit.negated), modal, b.modal_negated))
        h = head[0]
        text = _ground_text(h.atom)
        if text is None:
            return None
        if self.decls.by_name:
            for b in r.body:
                self._check_atom(b.literal.atom)
            self._check_atom(h.atom)
        neg = h.negated
        if mode == "F":
            mode, neg = "O", not neg
        annotations = tuple((a.key, a.value or "") for a in r.annotations) if r.annotations else ()
        # the source text is printed from the AST rule when first asked (GRule.source)
        g = plain[neg].get(text)
        return GRule(r.label, r.label, _KIND[kind], mode, tuple(body),
                     ((g if g is not None else self._gbody(text, neg)).lit,), PendingSource(r), annotations)

    def ground_rule(self, r: ast.Rule) -> list[GRule]:
        plain = self._ground_plain(r)
        if plain is not None:
            return [plain]
        return self._ground_general(r)

    def _ground_general(self, r: ast.Rule) -> list[GRule]:
        for b in r.body:
            self._check_atom(b.literal.atom)
        for h in r.head:
            self._check_atom(h.atom)
        form_ok = self._rule_form_ok(r)
        body_vars = {v for b in r.body for v in b.literal.atom.variables()}
        unsafe = [v for h in r.head for v in h.atom.variables() if v not in body_vars]
        for v in dict.fromkeys(unsafe):
            self.diags.append(error("E104", f"variable {v} occurs in the head of {r.label} but in no "
                                    "body literal", r.span,
                                    hint=f"add a body literal that binds {v}"))
        atoms = [b.literal.atom for b in r.body] + [h.atom for h in r.head]
        doms = self._var_domains(atoms, r.span, f"rule {r.label}")
        if doms is None or unsafe or not form_ok:
            return []
        if not self._within_limits(doms, f"rule {r.label}", r.span):
            return []
        mode = "O" if r.mode == "F" else r.mode
        src = PendingSource(r)  # GRule.source turns it into a SourceRef when first asked
        annotations = tuple((a.key, a.value or "") for a in r.annotations)
        kind = Kind(r.kind)
        out = []
        for env in self._assignments(doms):
            body = []
            for b in r.body:
                lit = self._lit(b.literal, env)
                modal = b.modal
                if modal == "F":
                    modal, lit = "O", self._glit(lit.atom, not lit.neg)
                body.append(GBody(lit, modal, b.modal_negated) if modal
                            else self._gbody(lit.atom, lit.neg))
            head = tuple(self._lit(h, env) for h in r.head)
            if r.mode == "F":
                head = tuple(self._glit(h.atom, not h.neg) for h in head)
            rid = r.label if not env else r.label + "[" + ",".join(
                f"{k}={v}" for k, v in env.items()) + "]"
            out.append(GRule(rid, r.label, kind, mode, tuple(body), head, src, annotations))
        return out

    # -- the whole lawset --------------------------------------------------------------------
    def theory(self) -> Theory:
        rules: list[GRule] = []
        labels: dict[str, ast.Rule] = {}
        facts: list[GLit] = []
        fresh = 0  # facts whose literal their own line made (never a repeat of an earlier fact)
        conflicts: list[tuple[GLit, GLit]] = []
        sups: list[ast.Superiority | ast.PlainSup] = []
        Rule, Fact, PlainRule, PlainFact = ast.Rule, ast.Fact, ast.PlainRule, ast.PlainFact  # noqa: N806
        PlainSup, PlainFacts = ast.PlainSup, ast.PlainFacts  # noqa: N806
        checking = bool(self.decls.by_name)  # no declarations: nothing for _check_atom to check
        plain = self._plain
        pos = plain[False]
        new = new_plain_body
        DEFEASIBLE = Kind.DEFEASIBLE  # noqa: N806
        one_each = True  # every rule so far has one ground instance, its id its label
        setlabel = labels.setdefault
        for s in self.statements:
            cls = s.__class__
            if cls is PlainRule and not checking:  # a record of the parser: no nodes to read
                label = s[2]
                first = setlabel(label, s)  # (one lookup in a table of 10^6 labels, not two)
                if first is not s:
                    self.diags.append(error("E101", f"rule label '{label}' is used twice",
                                            s.label_span, notes=(f"first used at {first.span}",)))
                    continue
                n = len(s)
                if n == 6:  # no body
                    body: tuple[GBody, ...] = ()
                elif n == 7:  # one body literal (no comprehension to call)
                    body = (pos.get(s[5]) or new(pos, s[5], False),)
                else:
                    body = tuple([pos.get(p) or new(pos, p, False) for p in s[5:-1]])
                head, neg, kind = s[-1], s[4], s[3]
                g = plain[neg].get(head) or new(plain[neg], head, neg)
                rules.append(plain_rule(label, DEFEASIBLE if kind == "defeasible" else _KIND[kind],
                                        body, g.lit, s))  # GRule.source: the record's resolve()
                continue
            if cls is PlainSup:  # the record reads as its node: names and spans
                sups.append(s)
                continue
            if cls is PlainFacts:  # a run of fact lines
                if checking:
                    for f in s.records():
                        self._check_atom(f.full().literal.atom)
                preds, negs = s[2], s[3]
                made = len(pos) + len(plain[1])
                if negs is None:
                    get = pos.get
                    facts.extend([(get(p) or new(pos, p, False)).lit for p in preds])
                else:
                    facts.extend([(plain[n].get(p) or new(plain[n], p, n == 1)).lit
                                  for p, n in zip(preds, negs, strict=True)])
                fresh += len(pos) + len(plain[1]) - made
                continue
            if cls is PlainFact:
                if checking:
                    self._check_atom(s.full().literal.atom)
                neg, pred = s[3], s[2]
                facts.append((plain[neg].get(pred) or self._gbody(pred, neg)).lit)
                continue
            if cls is PlainRule:  # with declarations: the atoms are checked on the nodes
                s = s.full()
                cls = Rule
            if cls is Rule:
                if s.label in labels:
                    self.diags.append(error("E101", f"rule label '{s.label}' is used twice",
                                            s.label_span,
                                            notes=(f"first used at {labels[s.label].span}",)))
                    continue
                labels[s.label] = s
                g = self._ground_plain(s)
                if g is not None:
                    rules.append(g)
                else:
                    one_each = False
                    rules.extend(self._ground_general(s))
            elif cls is Fact:
                atom = s.literal.atom
                if not atom.args:  # the common fact: no arguments, nothing to check
                    if checking:
                        self._check_atom(atom)
                    facts.append(self._glit(atom.pred, s.literal.negated))
                    continue
                self._check_atom(s.literal.atom)
                if s.literal.atom.variables():
                    self.diags.append(error("E107", f"fact '{s.literal}' has variables "
                                            f"({', '.join(s.literal.atom.variables())})", s.span,
                                            hint="facts must be ground; use a rule with an empty "
                                            "body over a declared domain"))
                    continue
                facts.append(self._lit(s.literal, {}))
            elif isinstance(s, ast.Conflict):
                conflicts.extend(self._ground_conflict(s))
            elif isinstance(s, ast.Superiority):
                sups.append(s)
        superiority = self._superiority(sups, labels, rules, one_each)
        inputs = []
        for sig in self.decls.inputs.values():
            doms = {f"#{i + 1}": d for i, d in enumerate(sig.domains)}
            if not self._within_limits(doms, f"input {sig}", sig.span):
                continue
            pools = [self.decls.members(d) for d in sig.domains]
            for combo in itertools.product(*pools):
                inputs.append(_atom_text(sig.pred, (c.value for c in combo)))
        self._plain = ({}, {})  # the theory holds what it needs
        return Theory(
            facts=tuple(facts) if fresh == len(facts)  # each fact a new literal: none repeats
            else tuple(dict(zip(map(id, facts), facts, strict=True)).values()),  # one GLit a literal
            rules=tuple(rules),
            superiority=superiority,
            conflicts=tuple(dict.fromkeys(conflicts)),
            inputs=tuple(dict.fromkeys(inputs)),
        )

    def _ground_conflict(self, s: ast.Conflict) -> list[tuple[GLit, GLit]]:
        for lit in s.literals:
            self._check_atom(lit.atom)
        doms = self._var_domains([lit.atom for lit in s.literals], s.span, "a conflict")
        if doms is None:
            return []
        n = len(s.literals)
        if not self._within_limits(doms, "conflict", s.span, n * (n - 1) // 2):
            return []
        out = []
        for env in self._assignments(doms):
            lits = [self._lit(lit, env) for lit in s.literals]
            for a, b in itertools.combinations(lits, 2):
                if a != b and a != b.complement():
                    out.append((a, b) if a <= b else (b, a))
        return out

    def _superiority(self, sups: list[ast.Superiority | ast.PlainSup], labels: dict[str, ast.Rule],
                     rules: list[GRule], one_each: bool) -> tuple[tuple[str, str], ...]:
        """The ground superiority pairs; E102 for a name no rule has, E103 for each cycle.
        ``one_each``: every rule is its own only ground instance (its id is its label)."""
        names = list(map(_NAMES, sups))  # (stronger, weaker) of each (in C: no frame per statement)
        known = sups
        if not labels.keys() >= set(itertools.chain.from_iterable(names)):  # some name unknown
            known = [s for s in sups if s.stronger in labels and s.weaker in labels]
            names = list(map(_NAMES, known))
            for s in sups:
                for name, span in ((s.stronger, s.stronger_span), (s.weaker, s.weaker_span)):
                    if name not in labels:
                        self.diags.append(error("E102", f"superiority names unknown rule '{name}'", span,
                                                hint=self._hint(name, labels)))
        # a cycle passes through a rule that is both stronger and weaker than some rule
        cyclic: set[int] = set()
        if not set(map(_FIRST, names)).isdisjoint(map(_SECOND, names)):
            graph: dict[str, list[tuple[str, ast.Superiority]]] = defaultdict(list)
            for s in known:
                graph[s.stronger].append((s.weaker, s))
            cyclic = self._cycles(graph)
            known = [s for s in known if id(s) not in cyclic]
            names = list(map(_NAMES, known))
        if one_each:  # a label is its rule's id: a statement is one pair
            return tuple(dict.fromkeys(names))
        ids: dict[str, list[str]] = defaultdict(list)
        named = {x for s in known for x in (s.stronger, s.weaker)}
        for r in rules:
            if r.label in named:
                ids[r.label].append(r.id)
        pairs = []
        for s in known:
            ia, ib = ids[s.stronger], ids[s.weaker]
            if len(ia) == 1 == len(ib):  # rules without variables: one instance each
                pairs.append((ia[0], ib[0]))
                continue
            na, nb = len(ia), len(ib)
            if na * nb > 1:
                if na * nb > self.limits.per_rule or self.expanded + na * nb > self.limits.total:
                    self.diags.append(error(
                        "E117", f"superiority {s.stronger} > {s.weaker} would relate {na:,} x "
                        f"{nb:,} ground instances; the limit is {self.limits.per_rule:,} per "
                        f"statement and {self.limits.total:,} in total", s.span))
                    continue
                self.expanded += na * nb
            pairs.extend((a, b) for a in ia for b in ib)
        return tuple(dict.fromkeys(pairs))

    def _cycles(self, graph: dict[str, list[tuple[str, ast.Superiority]]]) -> set[int]:
        """Report each superiority cycle once (iterative DFS); returns ids of statements on cycles."""
        colour: dict[str, int] = {}
        on_cycle: set[int] = set()
        for root in sorted(graph):
            if colour.get(root):
                continue
            stack: list[tuple[str, int]] = [(root, 0)]
            path: list[str] = []
            edges: list[ast.Superiority] = []
            colour[root] = 1
            path.append(root)
            while stack:
                node, i = stack[-1]
                succ = graph.get(node, [])
                if i < len(succ):
                    stack[-1] = (node, i + 1)
                    nxt, stmt = succ[i]
                    c = colour.get(nxt, 0)
                    if c == 0:
                        colour[nxt] = 1
                        stack.append((nxt, 0))
                        path.append(nxt)
                        edges.append(stmt)
                    elif c == 1:
                        k = path.index(nxt)
                        cyc = edges[k:] + [stmt]
                        on_cycle.update(id(e) for e in cyc)
                        names = " > ".join(path[k:] + [nxt])
                        self.diags.append(error(
                            "E103", f"superiority is cyclic: {names}", stmt.span,
                            notes=tuple(f"{e.stronger} > {e.weaker} at {e.span}" for e in cyc[:-1])))
                else:
                    colour[node] = 2
                    stack.pop()
                    path.pop()
                    if edges and len(edges) > len(path) - 1:
                        edges.pop()
        return on_cycle
