"""Explanations of conclusions: proof trees and "why not", from the theory and the final tags.

Engine-agnostic: it reads only :class:`~ddlc.lang.theory.Theory` and ``Conclusions.proved``, so the
native and the clingo engine explain the same way.  :func:`explain` returns an
:class:`Explanation`, a plain tree of :class:`Node` values with :meth:`Explanation.text` (an
indented tree) and :meth:`Explanation.to_json` (schema ``ddlc.explanation/1``).

A *literal* node states a tagged claim (``+d [O]~in_cell(4)``) and why it holds; a *rule* node
shows one rule in its role (``supporter``, ``attacker``, ``beater``) and its verdict
(``applicable``, ``discarded``, ``beaten``, ``not beaten``, ``unsupported``, ``open``), with
the rule's source text and its ``@source`` annotation.  The children of a node are the claims
that justify it, down to facts.  A claim explained once is referred back to ("see above").

The helpers :func:`supporters`, :func:`attackers`, :func:`beaters` and :func:`conditions` spell
out ddl-semantics.md §2 rule by rule; they are the readable twin of the native engine's index.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ddlc.lang.theory import GLit, GRule, Kind, Theory
from ddlc.reason.conclusions import Conclusions, key

SCHEMA = "ddlc.explanation/1"
MAX_DEPTH = 40

#: a rule instance: the rule and the index of the head element it is used for (⊗ chains)
Inst = tuple[GRule, int]
#: a condition of an instance: (key, wanted tag, text of the body element)
Cond = tuple[str, str, str]


# ---------------------------------------------------------------------- the semantics, spelt out
def split_key(k: str) -> tuple[str | None, GLit]:
    """``[O]~a`` -> ("O", ~a); ``a`` -> (None, a)."""
    if k.startswith("[") and len(k) > 3 and k[2] == "]":
        return k[1], GLit.of(k[3:])
    return None, GLit.of(k)


def conditions(r: GRule, i: int = 0) -> list[Cond]:
    """The conditions of rule ``r`` used for head element ``i``: its body, and for ``i > 0`` each
    earlier chain element in force (``+d [O]cj``) and violated (``+d ~cj``)."""
    out: list[Cond] = []
    for b in r.body:
        if b.modal is None:
            out.append((key(b.lit), "+d", str(b)))
        else:
            out.append((key(b.lit, b.modal), "-d" if b.negated else "+d", str(b)))
    for cj in r.head[:i]:
        out.append((key(cj, "O"), "+d", f"[O]{cj} (in force)"))
        out.append((key(cj.complement()), "+d", f"{cj.complement()} (violated)"))
    return out


class RuleIndex:
    """Rules by (mode, head literal), built once per theory so explanations stay cheap."""

    def __init__(self, theory: Theory) -> None:
        self.theory = theory
        self.by_head: dict[tuple[str | None, GLit], list[Inst]] = {}
        for r in theory.rules:
            for i, h in enumerate(r.head):
                self.by_head.setdefault((r.mode, h), []).append((r, i))

    def get(self, mode: str | None, lit: GLit) -> list[Inst]:
        return self.by_head.get((mode, lit), [])


_INDEX: dict[int, RuleIndex] = {}


def _index(theory: Theory) -> RuleIndex:
    idx = _INDEX.get(id(theory))
    if idx is None or idx.theory is not theory:
        if len(_INDEX) > 8:
            _INDEX.clear()
        idx = _INDEX[id(theory)] = RuleIndex(theory)
    return idx


def supporters(theory: Theory, k: str, definite: bool = False) -> list[Inst]:
    """Rule instances that can prove key ``k`` (defeaters never do)."""
    modal, lit = split_key(k)
    insts = _index(theory).get(modal, lit)
    if definite:
        if modal is not None:
            return []
        return [(r, i) for r, i in insts if r.kind is Kind.STRICT]
    return [(r, i) for r, i in insts if r.kind is not Kind.DEFEATER]


def beaters(theory: Theory, k: str) -> list[Inst]:
    """Instances that may beat an attacker of ``k``: the supporters, and for ``[P]q`` also the
    O-rules for q."""
    modal, lit = split_key(k)
    out = supporters(theory, k)
    if modal == "P":
        out += supporters(theory, key(lit, "O"))
    return out


def attackers(theory: Theory, k: str) -> list[Inst]:
    """Instances attacking ``k``: factual rules for an opponent (for plain keys); O-rules and
    P-rules for an opponent (for ``[O]q``); O-rules for an opponent (for ``[P]q``)."""
    modal, lit = split_key(k)
    idx = _index(theory)
    modes = {None: (None,), "O": ("O", "P"), "P": ("O",)}[modal]
    out: list[Inst] = []
    for m in theory.opponents(lit):
        for mode in modes:
            out.extend(idx.get(mode, m))
    return sorted(out, key=lambda inst: (idx_order(theory, inst[0]), inst[1]))


def idx_order(theory: Theory, r: GRule) -> int:
    """Position of a rule in the theory (explanations list rules in source order)."""
    order = getattr(_index(theory), "order", None)
    if order is None:
        order = {id(x): n for n, x in enumerate(theory.rules)}
        _index(theory).order = order  # type: ignore[attr-defined]
    return order[id(r)]


def superior(theory: Theory) -> set[tuple[str, str]]:
    return set(theory.superiority)


_OPPOSITE = {"+d": "-d", "-d": "+d", "+D": "-D", "-D": "+D"}


def cond_state(proved: dict[str, frozenset[str]], c: Cond, definite: bool = False) -> str:
    """``holds``, ``refuted`` or ``open`` for a condition under the final tags."""
    k, want, _ = c
    if definite and not k.startswith("["):
        want = "+D"
    tags = proved.get(k, frozenset())
    if want in tags:
        return "holds"
    if _OPPOSITE[want] in tags:
        return "refuted"
    return "open"


def inst_state(proved: dict[str, frozenset[str]], inst: Inst, definite: bool = False) -> str:
    """``applicable``, ``discarded`` (some condition refuted) or ``open``."""
    states = [cond_state(proved, c, definite) for c in conditions(*inst)]
    if "refuted" in states:
        return "discarded"
    return "applicable" if all(s == "holds" for s in states) else "open"


# ---------------------------------------------------------------------- the tree
@dataclass(frozen=True)
class Node:
    """One step of an explanation (a tagged literal, or a rule in a role)."""

    kind: str  # "literal" | "rule"
    claim: str  # "+d [O]~in_cell(4)" | rule id
    why: str
    role: str | None = None  # rule nodes: supporter | attacker | beater
    verdict: str | None = None  # rule nodes: applicable | discarded | beaten | not beaten | ...
    text: str | None = None  # rule's source text
    legal: str | None = None  # the rule's @source annotation
    children: tuple[Node, ...] = field(default=())

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"kind": self.kind, "claim": self.claim, "why": self.why}
        if self.kind == "rule":
            d.update(role=self.role, verdict=self.verdict, text=self.text, source=self.legal)
        d["children"] = [c.to_json() for c in self.children]
        return d

    def lines(self, prefix: str = "", last: bool = True, root: bool = True) -> list[str]:
        if self.kind == "literal":
            head = f"{self.claim}  — {self.why}"
        else:
            head = f"{self.role} {self.claim}: {self.verdict}"
            if self.why:
                head += f" — {self.why}"
        branch = "" if root else ("└─ " if last else "├─ ")
        out = [prefix + branch + head]
        sub = prefix if root else prefix + ("   " if last else "│  ")
        if self.kind == "rule":
            if self.text:
                out.append(sub + ("│  " if self.children else "   ") + f"  rule: {self.text}")
            if self.legal:
                out.append(sub + ("│  " if self.children else "   ") + f"  source: {self.legal}")
        for n, c in enumerate(self.children):
            out.extend(c.lines(sub, n == len(self.children) - 1, False))
        return out


@dataclass(frozen=True)
class Explanation:
    """The explanation of one key under one set of conclusions."""

    key: str
    status: str  # "proved" | "refuted" | "undecided"
    root: Node
    engine: str
    semantics: dict[str, Any]

    def text(self) -> str:
        return "\n".join(self.root.lines())

    def __str__(self) -> str:
        return self.text()

    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "key": self.key,
            "status": self.status,
            "engine": self.engine,
            "semantics": self.semantics,
            "root": self.root.to_json(),
        }


class _Builder:
    def __init__(self, conc: Conclusions) -> None:
        self.c = conc
        self.th = conc.theory
        self.proved = conc.proved
        self.sup = superior(self.th)
        self.sem = conc.semantics
        self.done: set[str] = set()

    # -- helpers
    def tags(self, k: str) -> frozenset[str]:
        return self.proved.get(k, frozenset())

    def rule_node(self, inst: Inst, role: str, verdict: str, why: str, children=()) -> Node:
        r, i = inst
        rid = r.id if i == 0 else f"{r.id}#{i + 1}"
        text = r.source.text if r.source else str(r)
        return Node("rule", rid, why, role, verdict, text, r.annotation("source"), tuple(children))

    def cond_node(self, c: Cond, depth: int, definite: bool = False) -> Node:
        k, want, _ = c
        if definite and not k.startswith("["):
            want = "+D"
        state = cond_state(self.proved, c, definite)
        if state == "holds":
            return self.claim(k, want, depth)
        if state == "refuted":
            return self.claim(k, _OPPOSITE[want], depth)
        return self.claim(k, "?D" if want == "+D" else "?d", depth)

    def body_children(self, inst: Inst, depth: int, only: str | None = None,
                      definite: bool = False) -> list[Node]:
        out = []
        for c in conditions(*inst):
            if only is None or cond_state(self.proved, c, definite) == only:
                out.append(self.cond_node(c, depth + 1, definite))
                if only == "refuted":
                    break  # one refuted element is enough
        return out

    def refuted_text(self, inst: Inst, definite: bool = False) -> str:
        for c in conditions(*inst):
            if cond_state(self.proved, c, definite) == "refuted":
                return f"{c[2]} is refuted"
        return ""

    def beats(self, t: Inst, s: Inst) -> bool:
        return (t[0].id, s[0].id) in self.sup

    def attacker_active(self, s: Inst) -> bool:
        if self.sem.ambiguity == "propagation":
            return inst_state(self.proved, s) == "applicable" or self.supported(s)
        return inst_state(self.proved, s) == "applicable"

    def supported(self, s: Inst) -> bool:
        """Support of the attacker's body (ambiguity propagation): no element refuted at the
        support level; approximated from the final tags as "not discarded"."""
        return inst_state(self.proved, s) != "discarded"

    # -- claims
    def claim(self, k: str, tag: str, depth: int) -> Node:
        c = f"{tag} {k}"
        if depth > MAX_DEPTH:
            return Node("literal", c, "(explanation cut at depth limit)")
        if c in self.done:
            return Node("literal", c, "see above")
        self.done.add(c)
        modal, lit = split_key(k)
        if tag == "+D":
            return self.plus_definite(k, c, depth)
        if tag == "-D":
            return self.minus_definite(k, c, depth)
        if tag == "?D":
            return Node("literal", c, "not decided definitely (a loop of strict rules)")
        if tag == "+d":
            return self.plus(k, c, modal, lit, depth)
        if tag == "-d":
            return self.minus(k, c, modal, lit, depth)
        return self.undecided(k, c, depth)

    def plus_definite(self, k: str, c: str, depth: int) -> Node:
        for inst in supporters(self.th, k, definite=True):
            if inst_state(self.proved, inst, True) == "applicable":
                kids = self.body_children(inst, depth, definite=True)
                return Node("literal", c, f"strict rule {inst[0].id} applies", children=(
                    self.rule_node(inst, "supporter", "applicable", "every body element is +D",
                                   kids),))
        return Node("literal", c, "fact")

    def minus_definite(self, k: str, c: str, depth: int) -> Node:
        rules = supporters(self.th, k, definite=True)
        if not rules:
            return Node("literal", c, "not a fact, and no strict rule concludes it")
        kids = [
            self.rule_node(i, "supporter", "discarded", self.refuted_text(i, True),
                           self.body_children(i, depth, "refuted", True))
            for i in rules
        ]
        return Node("literal", c, "not a fact, and every strict rule for it is discarded",
                    children=tuple(kids))

    def plus(self, k: str, c: str, modal: str | None, lit: GLit, depth: int) -> Node:
        if modal is None and "+D" in self.tags(k):
            return Node("literal", c, "definitely provable",
                        children=(self.claim(k, "+D", depth + 1),))
        if modal == "P" and "+d" in self.tags(key(lit, "O")):
            return Node("literal", c, "obligatory, hence strongly permitted",
                        children=(self.claim(key(lit, "O"), "+d", depth + 1),))
        label = self.c.rules.get(("+d", k))
        sups = [i for i in supporters(self.th, k)
                if inst_state(self.proved, i) == "applicable"]
        sups.sort(key=lambda i: i[0].label != label)
        atts = attackers(self.th, k)
        if not self.sem.team_defeat:
            # the one rule that beats every attacker that is not out
            alone = [r for r in sups if all(
                inst_state(self.proved, s) == "discarded" or not self.attacker_active(s)
                or self.beats(r, s) for s in atts)]
            sups = alone + [r for r in sups if r not in alone]
        kids: list[Node] = []
        winner = sups[0] if sups else None
        if winner is not None:
            kids.append(self.rule_node(winner, "supporter", "applicable",
                                       "every body element holds",
                                       self.body_children(winner, depth)))
        if modal is None:
            for m in self.th.opponents(lit):
                if supporters(self.th, key(m), definite=True):
                    kids.append(self.claim(key(m), "-D", depth + 1))
        for s in atts:
            kids.append(self.attacker_beaten(k, s, sups, depth))
        why = f"rule {winner[0].id} applies and every attack fails" if winner else "proved"
        return Node("literal", c, why, children=tuple(kids))

    def attacker_beaten(self, k: str, s: Inst, sups: list[Inst], depth: int) -> Node:
        st = inst_state(self.proved, s)
        if st == "discarded":
            return self.rule_node(s, "attacker", "discarded", self.refuted_text(s),
                                  self.body_children(s, depth, "refuted"))
        cands = beaters(self.th, k) if self.sem.team_defeat else sups[:1]
        for t in cands:
            if self.beats(t, s) and inst_state(self.proved, t) == "applicable":
                bt = self.rule_node(t, "beater", "applicable", f"{t[0].id} > {s[0].id}",
                                    self.body_children(t, depth))
                return self.rule_node(s, "attacker", "beaten", f"by {t[0].id}", [bt])
        return self.rule_node(s, "attacker", "unsupported" if st == "open" else st,
                              "its body is not supported (ambiguity propagation)")

    def minus(self, k: str, c: str, modal: str | None, lit: GLit, depth: int) -> Node:
        kids: list[Node] = []
        if modal is None:
            for m in self.th.opponents(lit):
                if "+D" in self.tags(key(m)):
                    return Node("literal", c, f"the opponent {m} is definitely provable",
                                children=(self.claim(key(m), "+D", depth + 1),))
            if "-D" in self.tags(k) and supporters(self.th, k, definite=True):
                kids.append(self.claim(k, "-D", depth + 1))
        if modal == "P":
            kids.append(self.claim(key(lit, "O"), "-d", depth + 1))
        sups = supporters(self.th, k)
        if all(inst_state(self.proved, i) == "discarded" for i in sups):
            why = ("no rule concludes it" if not sups else "every rule for it is discarded")
            for i in sups:
                kids.append(self.rule_node(i, "supporter", "discarded", self.refuted_text(i),
                                           self.body_children(i, depth, "refuted")))
            return Node("literal", c, why, children=tuple(kids))
        # some supporter is not discarded: an attack succeeds
        bt = beaters(self.th, k)
        for s in attackers(self.th, k):
            if not self.attacker_active(s):
                continue
            if self.sem.team_defeat:
                live = [t for t in bt if self.beats(t, s)
                        and inst_state(self.proved, t) != "discarded"]
                if live:
                    continue
                why = "no rule for it that is superior to this attacker applies"
            else:
                alive = [r for r in sups if inst_state(self.proved, r) != "discarded"]
                if alive and all(self.beats(r, s) for r in alive):
                    continue
                why = "no single rule for it beats this attacker (no team defeat)"
            kids.append(self.rule_node(s, "attacker", "not beaten", why,
                                       self.body_children(s, depth)))
            for i in sups:
                st = inst_state(self.proved, i)
                kids.append(self.rule_node(
                    i, "supporter", st,
                    self.refuted_text(i) if st == "discarded" else
                    ("superior to the attacker but discarded" if self.beats(i, s) else
                     f"not superior to {s[0].id}"),
                    self.body_children(i, depth, "refuted") if st == "discarded" else ()))
            return Node("literal", c, f"the attack of {s[0].id} is not beaten",
                        children=tuple(kids))
        if not self.sem.team_defeat:
            for i in sups:
                st = inst_state(self.proved, i)
                kids.append(self.rule_node(
                    i, "supporter", st, "discarded, or beaten by some applicable attacker",
                    self.body_children(i, depth, "refuted") if st == "discarded" else ()))
            return Node("literal", c, "every rule for it loses to some attacker",
                        children=tuple(kids))
        return Node("literal", c, "refuted (unfounded: every derivation loops)"
                    if self.sem.well_founded else "refuted", children=tuple(kids))

    def undecided(self, k: str, c: str, depth: int) -> Node:
        kids = []
        for i in supporters(self.th, k):
            st = inst_state(self.proved, i)
            kids.append(self.rule_node(i, "supporter", st, "some body element is undecided"
                                       if st == "open" else "",
                                       self.body_children(i, depth, "open")))
        for s in attackers(self.th, k):
            st = inst_state(self.proved, s)
            if st != "discarded":
                kids.append(self.rule_node(s, "attacker", st, ""))
        why = "neither provable nor refutable"
        if not self.sem.well_founded:
            why += " (e.g. a loop; --well-founded refutes unfounded loops)"
        return Node("literal", c, why, children=tuple(kids))


def explain(conclusions: Conclusions, k: str) -> Explanation:
    """Why key ``k`` (``[O]~in_cell(4)``, ``sign(green)``) is proved, refuted or undecided."""
    b = _Builder(conclusions)
    tags = b.tags(k)
    if "+d" in tags:
        status, tag = "proved", "+d"
    elif "-d" in tags:
        status, tag = "refuted", "-d"
    else:
        status, tag = "undecided", "?d"
    root = b.claim(k, tag, 0)
    return Explanation(k, status, root, conclusions.engine, conclusions.semantics.to_json())


__all__ = [
    "Explanation",
    "Node",
    "attackers",
    "beaters",
    "cond_state",
    "conditions",
    "explain",
    "inst_state",
    "split_key",
    "supporters",
]
