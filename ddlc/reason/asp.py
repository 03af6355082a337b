"""The clingo engine: DDL as an ASP meta-program, grounded once, solved per decision.

The theory becomes facts over integer ids; the proof conditions of docs/semantics.md live in
:file:`ddl.lp` as program parts chosen by the semantics options.  The program is stratified
(every tag is a least fixpoint of monotone conditions), so each solve is pure propagation and
yields one model.

What does not depend on the facts of a decision is computed here, in Python, once per
grounding, and handed to the encoding as facts: the rule classes (``rsd``, ``rs``, ``rf``,
``ro``, ``rp``), the opposition and attack relations (``oppD``, ``att``, ``atto``, ``attp``),
superiority joined with them (``bt``, ``ba``), and which literals can be proved at all.  A
literal that no rule concludes, that is no fact and no input, gets its ``-`` tags here
without being grounded (``-D`` when no strict rule concludes it either), and the encoding
only sees it where a body reads it.  The rule behind a ``+`` tag (``Conclusions.rules``) is
read from the final tags on demand (:class:`_Rules`), not grounded.

Multi-shot use: the control has an ``#external in(L)`` for every *open* literal: those of the
lawset's declared inputs, and every literal a call has used as a fact so far.  Everything
else is known at grounding time, so gringo evaluates most of the program while grounding (as
a single-shot encoding with its facts would).  :meth:`ClingoEngine.reason` flips externals and
solves; a call whose facts name a literal that is not open yet opens it and grounds afresh
once.  :meth:`ClingoEngine.amend` merges the new rules and grounds afresh (a fresh control).
"""

from __future__ import annotations

import gc
import re
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import clingo

from ddlc.lang.theory import GBody, GLit, Kind, Theory
from ddlc.reason.conclusions import Conclusions, Semantics, unknown_fact_tags
from ddlc.reason.explain import explain

ENCODING = Path(__file__).with_name("ddl.lp")

# tag bits of one literal: plain +D -D +d -d, modal +d -d
_PD, _MD, _Pd, _Md = 1, 2, 4, 8
#: shown predicate -> (0 plain / 1 [O] / 2 [P], tag bit)
_TAG = {"pD": (0, _PD), "mD": (0, _MD), "pd": (0, _Pd), "md": (0, _Md),
        "pO": (1, _Pd), "mO": (1, _Md), "pP": (2, _Pd), "mP": (2, _Md)}
_TAGSET = [frozenset(t for bit, t in ((_PD, "+D"), (_MD, "-D"), (_Pd, "+d"), (_Md, "-d"))
                     if code & bit) for code in range(16)]
_WIN = {"win": 0, "winO": 1, "winP": 2}


def _sections(text: str) -> dict[str, str]:
    """The ``#program name.`` sections of the encoding, each without its directive."""
    out: dict[str, str] = {}
    name = None
    for line in text.splitlines(keepends=True):
        if line.startswith("#program "):
            name = line[len("#program "):].strip().rstrip(".").strip()
            out[name] = ""
        elif name is not None:
            out[name] += line
    return out


#: the encoding's parts, read once (only the parts the options need go into an engine)
SECTIONS = _sections(ENCODING.read_text(encoding="utf-8"))

#: what an attacker's state reads as under each option (see the header of ddl.lp)
_ATTACKER = {
    "blocking": {"live": "app", "dead": "disc", "liveI": "appI", "deadI": "discI",
                 "nlive": "napp", "nliveI": "nappI"},
    "propagation": {"live": "supp", "dead": "usupp", "liveI": "supI", "deadI": "usupI",
                    "nlive": "nsupp", "nliveI": "nsupI"},
}
_ATTACKER_RE = re.compile(r"\b(live|dead|liveI|deadI|nlive|nliveI)\(")
#: body conjunctions: (plain element, ([O]a, [P]a, ~[O]a, ~[P]a) elements)
_BODIES = {
    "ok": ("pd", ("pO", "pP", "mO", "mP")),
    "okD": ("pD", ("pO", "pP", "mO", "mP")),
    "okS": ("pS", ("pSO", "pSP", "mO", "mP")),
    "ep": ("possd", ("possO", "possP", "not pO", "not pP")),
    "epD": ("possD", ("possO", "possP", "not pO", "not pP")),
    "epS": ("possS", ("possSO", "possSP", "not pO", "not pP")),
}
_BODY_RE = re.compile(r"\bbody_(ok|okD|okS|ep|epD|epS)\((\w+)\)")


def program(semantics: Semantics, strict: bool = True, modal: bool = True,
            defeater: bool = True) -> str:
    """The meta-program for ``semantics``, specialised to a theory with or without strict
    rules, rules or body elements with a mode, and defeaters (see the header of ddl.lp)."""
    parts = ["step"]
    if semantics.ambiguity == "propagation":
        parts.append("propagation")
    parts.append("team" if semantics.team_defeat else "noteam")
    if semantics.well_founded:
        parts += ["wf", "wf_team" if semantics.team_defeat else "wf_noteam"]
        if semantics.ambiguity == "propagation":
            parts.append("wf_propagation")
    suffixes = [s for s, on in (("strict", strict), ("nostrict", not strict), ("modal", modal),
                                ("defeater", defeater)) if on]
    if strict and modal:
        suffixes.append("strict_modal")
    names = _ATTACKER[semantics.ambiguity]

    def body(m: re.Match) -> str:
        plain, mod = _BODIES[m.group(1)]
        r = m.group(2)
        out = [f"{plain}(L) : bl({r},L)"]
        if modal:
            out += [f"{t}(L) : {b}({r},L)" for t, b in zip(mod, ("bo", "bp", "bno", "bnp"),
                                                            strict=True)]
        return "; ".join(out)

    text = "".join(SECTIONS.get(f"{p}_{x}", "") if x else SECTIONS[p]
                   for p in parts for x in ("", *suffixes))
    text = _ATTACKER_RE.sub(lambda m: names[m.group(1)] + "(", text)
    return _BODY_RE.sub(body, text)


def _cover_facts(add: Any, tree: str, li: int, leaves: list[tuple[int, str]], sups: list[int],
                 beats: Callable[[int], Iterable[int]]) -> None:
    """No team defeat, literal ``li``: its attackers as the leaves of a segment tree
    (``<tree>leaf(L,K,S...)``, ``<tree>ch(L,K,C)``), and per rule R for ``li`` the nodes covering
    the attackers R does not beat (``<tree>cover(R,L,K)``), so "every attacker R does not beat
    is out" grounds in O(log n) nodes per beaten attacker, not once per attacker and rule (a
    superiority chain of n rules was quadratic).  ``leaves``: (rule, term text) per attacker;
    ``beats(R)``: the rules R is superior to."""
    n = len(leaves)
    size = 1
    while size < n:
        size *= 2
    # node k covers the leaves below it; leaves k = size + i; children 2k, 2k + 1
    first = [0] * (2 * size)  # leftmost leaf index under each node
    for k in range(2 * size - 1, 0, -1):
        first[k] = k - size if k >= size else first[2 * k]
    for i, (_, term) in enumerate(leaves):
        add(f"{tree}leaf({li},{size + i},{term}).")
    for k in range(1, size):
        for c in (2 * k, 2 * k + 1):
            if first[c] < n:
                add(f"{tree}ch({li},{k},{c}).")

    def nodes(lo: int, hi: int) -> list[int]:  # the canonical cover of leaves [lo, hi)
        out = []
        lo += size
        hi += size
        while lo < hi:
            if lo & 1:
                out.append(lo)
                lo += 1
            if hi & 1:
                hi -= 1
                out.append(hi)
            lo //= 2
            hi //= 2
        return out

    at: dict[int, list[int]] = {}  # attacker rule -> its leaves
    for i, (s, _) in enumerate(leaves):
        at.setdefault(s, []).append(i)
    for r in dict.fromkeys(sups):
        cut = sorted({i for b in beats(r) for i in at.get(b, ())})
        prev = 0
        for b in [*cut, n]:
            for k in nodes(prev, b):
                add(f"{tree}cover({r},{li},{k}).")
            prev = b + 1


def _show(semantics: Semantics) -> str:
    out = ["#show pD/1.", "#show mD(L) : mD(L), dp(L).", "#show pd/1.", "#show md/1.",
           "#show pO/1.", "#show mO/1.", "#show pP/1.", "#show mP/1."]
    if not semantics.team_defeat:
        out += ["#show win/2.", "#show winO/2.", "#show winP/2."]
    if semantics.well_founded:
        out.append("#show unf/2.")
    return "\n".join(out) + "\n"


_BODY = {(None, False): "bl", ("O", False): "bo", ("P", False): "bp", ("O", True): "bno",
         ("P", True): "bnp"}


class _Index:
    """What one grounding knows about its theory, and what its results read (an amendment or
    a newly opened literal makes a new one, so older results stay right)."""

    __slots__ = ("theory", "atoms", "atom_ids", "static", "dlit", "rs_of", "rsd_of", "ro_of",
                 "rp_of", "tfacts", "_keys")

    def __init__(self, theory: Theory, atoms: list[str], atom_ids: dict[str, int]) -> None:
        self.theory = theory
        self.atoms, self.atom_ids = atoms, atom_ids
        self.static = bytearray(2 * len(atoms))  # plain tag bits nothing grounds (-D, -d)
        self.dlit: set[int] = set()
        self.rs_of: dict[int, list[int]] = {}
        self.rsd_of: dict[int, list[int]] = {}
        self.ro_of: dict[int, list[tuple[int, int]]] = {}
        self.rp_of: dict[int, list[int]] = {}
        self.tfacts: set[int] = set()
        self._keys: list[list[str]] | None = None

    def keys(self) -> list[list[str]]:
        """Plain, [O] and [P] key of every literal id (built on first use)."""
        if self._keys is None:
            plain = [x for a in self.atoms[:len(self.static) // 2] for x in (a, "~" + a)]
            self._keys = [plain, ["[O]" + k for k in plain], ["[P]" + k for k in plain]]
        return self._keys

    def lit_of(self, k: str) -> tuple[int, int] | None:
        """``(modal index, literal id)`` of a key, or None for an atom the theory lacks."""
        m = 0
        if k[:1] == "[":
            m = {"[O]": 1, "[P]": 2}.get(k[:3], -1)
            if m < 0:
                return None
            k = k[3:]
        neg = k[:1] == "~"
        a = self.atom_ids.get(k[1:] if neg else k)
        return None if a is None else (m, 2 * a + neg)


class ClingoEngine:
    """A live clingo reasoner over one ground theory (see the module docstring)."""

    name = "clingo"

    def __init__(self, theory: Theory, semantics: Semantics) -> None:
        self.semantics = semantics
        self.theory = Theory()
        self._atoms: list[str] = []
        self._atom_ids: dict[str, int] = {}
        self._open: set[int] = set()  # literal ids with an in(L) external
        self._inputs: set[int] = set()  # literal ids whose in(L) is currently true
        self._cache: dict[clingo.Symbol, tuple] = {}
        self._add(theory, first=True)

    # -- building -------------------------------------------------------------------------
    def _add(self, theory: Theory, first: bool = False) -> None:
        merged = theory if first else self.theory.merged(theory)
        ids = {r.id for r in merged.rules}
        for s, w in theory.superiority:
            if s not in ids or w not in ids:
                missing = s if s not in ids else w
                raise ValueError(f"superiority {s} > {w} names an unknown rule {missing}")
        for a in theory.atoms():
            if a not in self._atom_ids:
                self._atom_ids[a] = len(self._atoms)
                self._atoms.append(a)
        for atom in theory.inputs:  # declared inputs: open from the start, both polarities
            a = self._atom_ids[atom]
            self._open.update((2 * a, 2 * a + 1))
        self.theory = merged
        self._ground()

    def _facts(self) -> tuple[str, _Index, dict[str, bool]]:  # noqa: C901  (flat for speed)
        """The theory as facts of ddl.lp (see its header), the index its results read, and the
        theory's features the program is specialised to (:func:`program`)."""
        th, aid = self.theory, self._atom_ids
        ix = _Index(th, self._atoms, aid)  # shared: atoms are only ever appended
        prop = self.semantics.ambiguity == "propagation"
        out: list[str] = []
        add = out.append
        rs_of, rsd_of, ro_of, rp_of, dlit = ix.rs_of, ix.rsd_of, ix.ro_of, ix.rp_of, ix.dlit
        heads: dict[int, list[int]] = {}  # rules without a mode, defeaters included, per head
        oheads: dict[int, list[tuple[int, int]]] = {}  # O-rules (and defeaters): (rule, index)
        pheads: dict[int, list[int]] = {}  # P-rules (and defeaters)
        head_of: list[int] = []  # head of a rule without a mode (else -1)
        is_rsd = bytearray(len(th.rules))
        has_defeater = False
        STRICT, DEFEATER = Kind.STRICT, Kind.DEFEATER
        for rid, r in enumerate(th.rules):
            kind, mode = r.kind, r.mode
            if mode is None:
                h0 = r.head[0]
                h = 2 * aid[h0.atom] + h0.neg
                head_of.append(h)
                heads.setdefault(h, []).append(rid)
                if kind is DEFEATER:
                    add(f"rf({rid},{h}).")
                    has_defeater = True
                else:
                    is_rsd[rid] = 1
                    add(f"rsd({rid},{h}).")
                    rsd_of.setdefault(h, []).append(rid)
                    if kind is STRICT:
                        add(f"rs({rid},{h}).")
                        rs_of.setdefault(h, []).append(rid)
            else:
                head_of.append(-1)
                defeater = kind is DEFEATER
                prev = -1
                for i, c in enumerate(r.head, 1):
                    h = 2 * aid[c.atom] + c.neg
                    dlit.add(h)
                    add(f"mh({rid},{i},{h}).")
                    if prev >= 0:
                        add(f"chain({rid},{i - 1},{prev},{prev ^ 1}).")
                    prev = h
                    if mode == "O":
                        oheads.setdefault(h, []).append((rid, i))
                        if not defeater:
                            add(f"ro({rid},{i},{h}).")
                            ro_of.setdefault(h, []).append((rid, i))
                    else:
                        pheads.setdefault(h, []).append(rid)
                        if not defeater:
                            add(f"rp({rid},{h}).")
                            rp_of.setdefault(h, []).append(rid)
            for b in r.body:
                lt = b.lit
                li = 2 * aid[lt.atom] + lt.neg
                if b.modal is None:
                    add(f"bl({rid},{li}).")
                else:
                    add(f"{_BODY[(b.modal, b.negated)]}({rid},{li}).")
                    dlit.add(li)
        extra: dict[int, list[int]] = {}
        for x, y in th.conflicts:
            if x.atom == y.atom:  # l vs ~l is implicit; l vs l is meaningless
                continue
            ix_, iy = 2 * aid[x.atom] + x.neg, 2 * aid[y.atom] + y.neg
            extra.setdefault(ix_, []).append(iy)
            extra.setdefault(iy, []).append(ix_)

        def opponents(li: int) -> list[int]:
            e = extra.get(li)
            return [li ^ 1, *dict.fromkeys(e)] if e else [li ^ 1]

        tfacts = ix.tfacts
        for f in th.facts:
            li = 2 * aid[f.atom] + f.neg
            tfacts.add(li)
            add(f"tfact({li}).")
        dposs = tfacts | self._open | rs_of.keys()  # literals that can be +D
        for li in dposs:
            add(f"dp({li}).")
        for li in self._open:
            add(f"open({li}).")
        for li in dlit:
            add(f"dlit({li}).")
        # superiority, and joined with the attack relation of rules without a mode
        rid_of = {r.id: n for n, r in enumerate(th.rules)}
        beaten: set[tuple[int, int]] = set()  # (attacker, literal) with a beater in rsd
        team = self.semantics.team_defeat
        plain_sup = team and not dlit  # sup/2 read by neither layer
        beats_of: dict[tuple[int, int], list[int]] = {}  # (rule, literal) -> attackers it beats
        for a, b in th.superiority:
            s, w = rid_of[a], rid_of[b]
            if not plain_sup:
                add(f"sup({s},{w}).")
            hs, hw = head_of[s], head_of[w]
            if hs >= 0 and hw >= 0 and hw in opponents(hs):
                if is_rsd[s]:
                    if team:  # without team defeat, sup/2 says which rule beats which
                        add(f"bt({s},{w},{hs}).")  # s beats its attacker w for hs
                    else:
                        beats_of.setdefault((s, hs), []).append(w)
                    beaten.add((w, hs))
                if prop and is_rsd[w]:
                    add(f"ba({s},{w},{hw}).")  # attacker s beats supporter w of hw
        # +d of a literal with rules: its attackers (att0 where no rule for it is superior)
        # and the opponents that can be +D; atk1 / atk: attacked, with one / more supporters
        for li, sups in rsd_of.items():
            attacked = False
            beaten_here: list[int] = []
            for m in opponents(li):
                if m in dposs:
                    add(f"oppD({li},{m}).")
                    attacked = True
                for s in heads.get(m, ()):
                    if (s, li) in beaten:
                        add(f"att({s},{li}).")
                        beaten_here.append(s)
                    else:
                        add(f"att0({s},{li}).")
                    attacked = True
            if not team and beaten_here:
                here = list(dict.fromkeys(beaten_here))
                _cover_facts(add, "s", li, [(x, str(x)) for x in here], sups,
                             lambda r, li=li: beats_of.get((r, li), ()))
            if attacked:
                add(f"atk1({li})." if len(sups) == 1 else f"atk({li}).")
        # [O] and [P]: their attackers (O-rules at their index, P-rules attack [O] only)
        sup_of: dict[int, set[int]] = {}  # without team defeat: rule -> rules it beats
        if not team:
            for a, b in th.superiority:
                sup_of.setdefault(rid_of[a], set()).add(rid_of[b])
        for q, sups_q in ro_of.items():
            leaves: list[tuple[int, str]] = []
            for m in opponents(q):
                for s, j in oheads.get(m, ()):
                    add(f"atto({s},{j},{q}).")
                    leaves.append((s, f"{s},{j}"))
                for s in pheads.get(m, ()):
                    add(f"atto({s},1,{q}).")
                    leaves.append((s, f"{s},1"))
            if not team:
                _cover_facts(add, "o", q, leaves, [r for r, _ in sups_q],
                             lambda r: sup_of.get(r, ()))
        for q, sups_q in rp_of.items():
            leaves = []
            for m in opponents(q):
                for s, j in oheads.get(m, ()):
                    add(f"attp({s},{j},{q}).")
                    leaves.append((s, f"{s},{j}"))
            if not team:
                _cover_facts(add, "p", q, leaves, sups_q, lambda r: sup_of.get(r, ()))
        # literals that cannot be +D: -D without grounding (ddl.lp derives it where read)
        static = ix.static
        for li in range(2 * len(ix.atoms)):
            if li not in dposs:
                static[li] = _MD if li in rsd_of else _MD | _Md
        features = {"strict": bool(rs_of), "modal": bool(dlit), "defeater": has_defeater}
        return "\n".join(out), ix, features

    def _ground(self) -> None:
        """A fresh control: the theory's facts, the open inputs as externals, the meta-program.

        Only the literals in ``self._open`` get an ``#external in(L)``: everything else is a
        fact or not at grounding time, so gringo evaluates most of the (stratified) program
        while grounding, as a single-shot encoding does, instead of grounding every rule
        symbolically.  ``reason`` opens more literals (and grounds again) when a call's facts
        need them; the declared inputs of a lawset are open from the start."""
        gc_was_on = gc.isenabled()
        gc.disable()  # tens of thousands of fact strings, no cycles: keep the collector out
        try:
            facts, self._index, features = self._facts()
        finally:
            if gc_was_on:
                gc.enable()
        ctl = clingo.Control(["--warn=none"])
        ctl.add("base", [], facts + "\n#external in(L) : open(L).\n"
                + program(self.semantics, **features) + _show(self.semantics))
        ctl.ground([("base", [])])
        self._ctl = ctl
        self._inputs = set()
        self._cache.clear()

    def amend(self, theory: Theory) -> None:
        """Insert ``theory``'s rules, superiority, conflicts and facts (grounds afresh)."""
        self._add(theory)

    # -- solving --------------------------------------------------------------------------
    def _set_inputs(self, ids: set[int]) -> None:
        ctl = self._ctl
        for lid in self._inputs - ids:
            ctl.assign_external(clingo.Function("in", [clingo.Number(lid)]), False)
        for lid in ids - self._inputs:
            ctl.assign_external(clingo.Function("in", [clingo.Number(lid)]), True)
        self._inputs = ids

    @staticmethod
    def _decode(sym: clingo.Symbol) -> tuple:
        name, args = sym.name, sym.arguments
        if name in _WIN:  # win(R,L): the winning rule under no team defeat
            return ("w", _WIN[name], args[1].number, args[0].number)
        if name == "unf":
            return ("u", args[0].name, args[1].number)
        m, bit = _TAG[name]
        return ("t", m, args[0].number, bit)

    def _solve(self) -> list[tuple]:
        out: list[clingo.Symbol] = []

        def on_model(m: clingo.Model) -> None:
            out.extend(m.symbols(shown=True))

        self._ctl.solve(on_model=on_model)
        cache = self._cache
        rows = []
        for s in out:
            row = cache.get(s)
            if row is None:
                row = cache[s] = self._decode(s)
            rows.append(row)
        return rows

    def reason(self, facts: Iterable[GLit]) -> Conclusions:
        """Conclusions of the theory plus ``facts`` (input facts of one decision)."""
        facts = list(facts)
        ids: set[int] = set()
        unknown: list[GLit] = []
        for f in facts:
            a = self._atom_ids.get(f.atom)
            if a is None:
                unknown.append(f)
            else:
                ids.add(2 * a + (1 if f.neg else 0))
        if not ids <= self._open:
            self._open |= ids
            self._ground()
        self._set_inputs(ids)
        rows = self._solve()
        if self.semantics.well_founded:
            rows = self._well_founded(rows)
        gc_was_on = gc.isenabled()
        gc.disable()  # one dict entry per key, no cycles
        try:
            return self._conclusions(rows, ids, unknown)
        finally:
            if gc_was_on:
                gc.enable()

    def _well_founded(self, rows: list[tuple]) -> list[tuple]:
        """Assert greatest unfounded sets as ``wn`` until none is new, then retract them."""
        asserted: list[clingo.Symbol] = []
        while True:
            unf = [r for r in rows if r[0] == "u"]
            if not unf:
                break
            for _, t, lid in unf:
                sym = clingo.Function("wn", [clingo.Function(t), clingo.Number(lid)])
                self._ctl.assign_external(sym, True)
                asserted.append(sym)
            rows = self._solve()
        for sym in asserted:
            self._ctl.assign_external(sym, False)
        return rows

    def _conclusions(self, rows: list[tuple], facts: set[int], unknown: list[GLit]) -> Conclusions:
        ix = self._index
        codes: list[dict[int, int]] = [{}, {}, {}]
        wins: list[dict[int, int]] = [{}, {}, {}]
        for row in rows:
            if row[0] == "t":
                _, m, lid, bit = row
                c = codes[m]
                c[lid] = c.get(lid, 0) | bit
            elif row[0] == "w":
                _, m, lid, rid = row
                w = wins[m]
                if rid < w.get(lid, rid + 1):
                    w[lid] = rid
        plain, ob, pe = ix.keys()
        static, dlit = ix.static, ix.dlit
        tagset = _TAGSET
        proved: dict[str, frozenset[str]] = {}
        dyn = codes[0]
        for lid, key_ in enumerate(plain):
            c = static[lid] | dyn.get(lid, 0)
            if c:
                proved[key_] = tagset[c]
        minus = tagset[_Md]
        for m, keys in ((1, ob), (2, pe)):  # no O- or P-rule and in no modal body: -d
            c = codes[m]
            for lid, key_ in enumerate(keys):
                if lid not in dlit:
                    proved[key_] = minus
                elif lid in c:
                    proved[key_] = tagset[c[lid]]
        if unknown:  # an atom the theory never mentions: +D +d, and its minus tags
            proved.update(unknown_fact_tags(unknown))
        rules = _Rules(ix, proved, ix.tfacts | facts,
                       None if self.semantics.team_defeat else wins)
        return Conclusions(self.name, self.semantics, self.theory, proved, rules,
                           explainer=explain)


def _holds(b: GBody, proved: dict[str, frozenset[str]], definite: bool) -> bool:
    """Whether a body element is proved (for +D when ``definite``: a plain element by +D)."""
    if b.modal is None:
        return ("+D" if definite else "+d") in proved.get(str(b.lit), ())
    tags = proved.get(f"[{b.modal}]{b.lit}", ())
    return ("-d" in tags) if b.negated else ("+d" in tags)


class _Rules(Mapping):
    """``Conclusions.rules`` of the clingo engine: ``(tag, key)`` -> the label of the
    lowest-numbered rule that is applicable for a ``+`` tag (for ``+D`` by ``+D`` bodies, and
    not for a fact; without team defeat the lowest-numbered winning rule, from ``win*``),
    read from the final tags on demand; iteration builds the dict once."""

    __slots__ = ("_ix", "_proved", "_facts", "_wins", "_dict")

    def __init__(self, ix: _Index, proved: dict[str, frozenset[str]], facts: set[int],
                 wins: list[dict[int, int]] | None) -> None:
        self._ix, self._proved, self._facts, self._wins = ix, proved, facts, wins
        self._dict: dict[tuple[str, str], str] | None = None

    def _app(self, rid: int, definite: bool = False, index: int = 1) -> bool:
        r = self._ix.theory.rules[rid]
        proved = self._proved
        if not all(_holds(b, proved, definite) for b in r.body):
            return False
        for c in r.head[:index - 1]:  # earlier elements of a chain: in force and violated
            if "+d" not in proved.get(f"[O]{c}", ()) or "+d" not in proved.get(
                    str(c.complement()), ()):
                return False
        return True

    def _label(self, tag: str, k: str) -> str | None:
        ix = self._ix
        loc = ix.lit_of(k)
        tags = self._proved.get(k, ())
        if loc is None or tag not in tags or tag not in ("+D", "+d"):
            return None
        m, lid = loc
        rid = None
        if m == 0 and "+D" in tags:  # +D, and +d by +D: a strict rule, none for a fact
            if lid not in self._facts:
                rid = next((r for r in ix.rs_of.get(lid, ()) if self._app(r, True)), None)
        elif m == 0:
            if self._wins is not None:
                rid = self._wins[0].get(lid)
            else:
                rid = next((r for r in ix.rsd_of.get(lid, ()) if self._app(r)), None)
        elif m == 2 and "+d" in self._proved.get("[O]" + k[3:], ()):
            return self._label("+d", "[O]" + k[3:])
        elif self._wins is not None:
            rid = self._wins[m].get(lid)
        elif m == 1:
            rid = next((r for r, i in ix.ro_of.get(lid, ()) if self._app(r, index=i)), None)
        else:
            rid = next((r for r in ix.rp_of.get(lid, ()) if self._app(r)), None)
        return None if rid is None else ix.theory.rules[rid].label

    def __getitem__(self, tk: tuple[str, str]) -> str:
        lab = self.get(tk)
        if lab is None:
            raise KeyError(tk)
        return lab

    def get(self, tk: Any, default: Any = None) -> Any:
        if not (isinstance(tk, tuple) and len(tk) == 2):
            return default
        lab = self._label(*tk)
        return default if lab is None else lab

    def __contains__(self, tk: object) -> bool:
        return self.get(tk) is not None

    def materialise(self) -> dict[tuple[str, str], str]:
        """The plain dict (built on first use, then kept)."""
        if self._dict is None:
            d: dict[tuple[str, str], str] = {}
            for k, tags in self._proved.items():
                for t in ("+D", "+d"):
                    if t in tags:
                        lab = self._label(t, k)
                        if lab is not None:
                            d[(t, k)] = lab
            self._dict = d
        return self._dict

    def __iter__(self) -> Iterator[tuple[str, str]]:
        return iter(self.materialise())

    def __len__(self) -> int:
        return len(self.materialise())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, _Rules):
            other = other.materialise()
        return self.materialise() == other

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"_Rules({self.materialise()!r})"

    def __reduce__(self) -> tuple:
        return (dict, (self.materialise(),))
