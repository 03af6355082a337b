"""The native engine: linear-time forward propagation of DDL proof conditions (no solver).

The theory is compiled once into flat integer arrays (``array('i')`` in CSR form); every
:meth:`NativeEngine.reason` call copies a pre-propagated start state and runs one worklist
loop over integer events.  There is no recursion, so a chain of 10^6 rules is fine.

Model.  Every plain literal ``l`` has *slots*, one per proof tag family: ``Δ`` (definite),
``∂`` (defeasible), ``∂O`` (obligation), ``∂P`` (strong permission) and, under ambiguity
propagation, the support tags ``∫``, ``∫O``, ``∫P``.  A slot is undecided, ``+`` or ``-``.
Rules become *instances*: a strict factual rule gives one Δ instance and one ∂ instance; an
``[O]`` rule with head ``c1 ⊗ … ⊗ cn`` gives one instance per index ``i`` whose body is
extended with ``[O]cj`` and ``∼cj`` for ``j < i`` (in force and violated), which is exactly
"applicable / discarded at i" of ddl-semantics.md §2.2.  A body element is a *condition*
``(slot, wanted sign)``: ``a`` wants ``+∂a``, ``~[O]a`` wants ``-∂O a``; it is refuted by the
opposite sign.  For each slot X the engine keeps: the instances that support it, the *attack
pairs* (X, s) for every instance s whose head opposes X's literal in the attacking layer, and
for each pair the instances t that beat s for X (t > s).  Counters make every proof
condition an "exists" (a flag) or a "for all" (a counter reaching zero):

* ``+X``: shortcut (``+Δq`` for ``∂q``, ``+∂O q`` for ``∂P q``) or [guard (``-Δm`` for every
  opponent m, ∂ layer only) and a supporting instance applicable and every attack pair
  closed (attacker discarded, or beaten by an applicable t > s)];
* ``-X``: guard (``-Δq`` for ∂, ``-∂O q`` for ∂P) and [shortcut ``+Δm`` (∂ layer), or every
  supporter discarded, or an applicable attacker whose beaters are all discarded].

Options: without team defeat the attack condition is kept per (slot, supporter) pair; under
ambiguity propagation attackers are closed only when *unsupported* and win when *supported*
(support tags of Antoniou et al., TOCL 2001, in every layer); with ``well_founded`` an
unfounded-set pass runs whenever the worklist empties and gives ``-`` to every undecided slot
that no non-discarded rule with a founded body can support (Δ, ∂, ∂O, ∂P layers).

Attackers per layer (§2.2): ∂q is attacked by every factual rule (defeaters included) for an
opponent of q; ∂O q by O-rules and O-defeaters for an opponent at its index and by every
P-rule for an opponent; ∂P q by O-rules and O-defeaters for an opponent only (permissions never
attack permissions).  Beaters of ∂P q are P-rules and O-rules for q.
"""

from __future__ import annotations

from array import array
from collections.abc import Iterable

from ddlc.reason.conclusions import Conclusions, Semantics, all_keys
from ddlc.theory import GBody, GLit, Kind, Theory

# layers (slot = lit * L + layer)
D, DF, OB, PE, SD, SO, SP = range(7)
_LAYER_OF_MODAL = {None: DF, "O": OB, "P": PE}
_PLAIN_TAGS = {
    # st[Δ] * 3 + st[∂]  (0 undecided, 1 plus, 2 minus)
    0: frozenset(),
    1: frozenset({"+d"}),
    2: frozenset({"-d"}),
    3: frozenset({"+D"}),
    4: frozenset({"+D", "+d"}),
    5: frozenset({"+D", "-d"}),
    6: frozenset({"-D"}),
    7: frozenset({"-D", "+d"}),
    8: frozenset({"-D", "-d"}),
}
_MODAL_TAGS = {0: frozenset(), 1: frozenset({"+d"}), 2: frozenset({"-d"})}


def _csr(rows: list[list[int]]) -> tuple[array, array]:
    """Offsets and data of a list of integer lists (compressed sparse rows)."""
    off = array("i", [0]) * (len(rows) + 1)
    total = 0
    for k, row in enumerate(rows):
        total += len(row)
        off[k + 1] = total
    data = array("i")
    for row in rows:
        data.extend(row)
    return off, data


def _csr_sparse(pairs: list[tuple[int, int]], n: int) -> tuple[array, array]:
    """CSR over ``n`` keys from (key, value) pairs, values kept in insertion order per key."""
    counts = array("i", [0]) * (n + 1)
    for k, _ in pairs:
        counts[k + 1] += 1
    for k in range(n):
        counts[k + 1] += counts[k]
    data = array("i", [0]) * len(pairs)
    fill = array("i", counts)
    for k, v in pairs:
        data[fill[k]] = v
        fill[k] += 1
    return counts, data


class NativeEngine:
    """Forward-chaining DDL engine over a ground theory (see the module docstring)."""

    name = "native"

    def __init__(self, theory: Theory, semantics: Semantics | None = None) -> None:
        self.semantics = semantics or Semantics()
        self._build(theory)

    # ------------------------------------------------------------------ public API
    def amend(self, theory: Theory) -> None:
        """Insert the rules, superiority and conflicts of ``theory`` (the index is rebuilt)."""
        self._build(self.theory.merged(theory))

    def reason(self, facts: Iterable[GLit] = ()) -> Conclusions:
        """Conclusions of the theory plus ``facts``."""
        st = self._run(facts)
        return self._conclusions(st)

    # ------------------------------------------------------------------ indexing
    def _build(self, theory: Theory) -> None:
        self.theory = theory
        sem = self.semantics
        prop = sem.ambiguity == "propagation"
        team = sem.team_defeat
        L = 7 if prop else 4
        self._L, self._prop, self._team = L, prop, team

        atoms = theory.atoms()
        self._atoms = atoms
        self._lit_id = lit_id = {}
        for i, a in enumerate(atoms):
            lit_id[GLit(a, False)] = 2 * i
            lit_id[GLit(a, True)] = 2 * i + 1
        nl = 2 * len(atoms)
        S = nl * L
        self._nl, self._S = nl, S

        # opponents (complement + declared conflicts), symmetric
        extra: dict[int, list[int]] = {}
        for a, b in theory.conflicts:
            ia, ib = lit_id[a], lit_id[b]
            if ia == ib or ia == ib ^ 1:
                continue
            extra.setdefault(ia, []).append(ib)
            extra.setdefault(ib, []).append(ia)
        for k, v in extra.items():
            extra[k] = list(dict.fromkeys(x for x in v if x != k ^ 1))
        self._opp_extra = extra

        def opp(li: int) -> list[int]:
            e = extra.get(li)
            return [li ^ 1, *e] if e else [li ^ 1]

        def cond(b: GBody, delta: bool) -> int:
            li = lit_id[b.lit]
            if b.modal is None:
                return (li * L + (D if delta else DF)) * 2
            return (li * L + _LAYER_OF_MODAL[b.modal]) * 2 + (1 if b.negated else 0)

        # instances
        inst_rule: list[int] = []
        inst_conds: list[list[int]] = []
        dsup: list[int] = []  # Δ slot supported (Δ instances) else -1
        supslot: list[int] = []  # ∂/O/P slot supported (non-defeaters) else -1
        beats_slots: list[list[int]] = []  # slots for which this instance is a beater
        att_slots: list[list[int]] = []  # slots this instance attacks
        rule_insts: dict[str, list[int]] = {}

        def add(ri: int, conds: list[int], ds: int, ss: int, bs: list[int], ats: list[int]) -> int:
            k = len(inst_rule)
            inst_rule.append(ri)
            inst_conds.append(conds)
            dsup.append(ds)
            supslot.append(ss)
            beats_slots.append(bs)
            att_slots.append(ats)
            return k

        for ri, r in enumerate(theory.rules):
            mine = rule_insts.setdefault(r.id, [])
            defeater = r.kind is Kind.DEFEATER
            if r.mode is None:
                h = lit_id[r.head[0]]
                if r.kind is Kind.STRICT:
                    add(ri, [cond(b, True) for b in r.body], h * L + D, -1, [], [])
                conds = [cond(b, False) for b in r.body]
                ss = -1 if defeater else h * L + DF
                k = add(ri, conds, -1, ss, [] if defeater else [ss], [m * L + DF for m in opp(h)])
                mine.append(k)
            elif r.mode == "O":
                base = [cond(b, False) for b in r.body]
                for i, c in enumerate(r.head):
                    h = lit_id[c]
                    conds = list(base)
                    for cj in r.head[:i]:
                        j = lit_id[cj]
                        conds.append((j * L + OB) * 2)
                        conds.append(((j ^ 1) * L + DF) * 2)
                    ss = -1 if defeater else h * L + OB
                    bs = [] if defeater else [h * L + OB, h * L + PE]
                    ats = [m * L + OB for m in opp(h)] + [m * L + PE for m in opp(h)]
                    mine.append(add(ri, conds, -1, ss, bs, ats))
            else:  # "P"
                conds = [cond(b, False) for b in r.body]
                for c in r.head:
                    h = lit_id[c]
                    ss = -1 if defeater else h * L + PE
                    bs = [] if defeater else [ss]
                    ats = [m * L + OB for m in opp(h)]
                    mine.append(add(ri, conds, -1, ss, bs, ats))
        ni = len(inst_rule)
        self._ni = ni
        self._inst_rule = array("i", inst_rule)
        self._dsup = array("i", dsup)
        self._supslot = array("i", supslot)

        # attack pairs (slot, attacker instance)
        pX: list[int] = []
        pS: list[int] = []
        pair_of: dict[tuple[int, int], int] = {}
        att_pairs: list[list[int]] = []
        slot_pairs: dict[int, list[int]] = {}
        for s in range(ni):
            row = []
            for X in att_slots[s]:
                p = len(pX)
                pX.append(X)
                pS.append(s)
                pair_of[(X, s)] = p
                row.append(p)
                slot_pairs.setdefault(X, []).append(p)
            att_pairs.append(row)
        npairs = len(pX)
        self._pX, self._pS = array("i", pX), array("i", pS)

        # superiority over instances
        sup_inst: list[tuple[int, int]] = []
        for a, b in theory.superiority:
            for t in rule_insts.get(a, ()):
                for s in rule_insts.get(b, ()):
                    sup_inst.append((t, s))
        stronger: set[tuple[int, int]] = set(sup_inst)

        beat_rows: list[tuple[int, int]] = []  # (beater t, pair p)
        livebeat = array("i", [0]) * npairs
        sigma_rows: list[tuple[int, int]] = []  # (pair p=(X,s), supporter r with s > r)
        for t, s in sup_inst:
            for X in beats_slots[t]:
                p = pair_of.get((X, s))
                if p is not None:
                    beat_rows.append((t, p))
                    livebeat[p] += 1
            if prop:  # attacker t superior to supporter s: (X, t) pair kills (X, s) support
                ss = supslot[s]
                if ss >= 0:
                    p = pair_of.get((ss, t))
                    if p is not None:
                        sigma_rows.append((p, s))
        self._beat_off, self._beat_data = _csr_sparse(beat_rows, ni)
        self._livebeat0 = livebeat
        self._att_off, self._att_data = _csr(att_pairs)
        if prop:
            self._sig_off, self._sig_data = _csr_sparse(sigma_rows, npairs)

        # supporters per slot
        sup_count = array("i", [0]) * S
        slot_sups: dict[int, list[int]] = {}
        for i in range(ni):
            X = dsup[i]
            if X >= 0:
                sup_count[X] += 1
            X = supslot[i]
            if X >= 0:
                sup_count[X] += 1
                slot_sups.setdefault(X, []).append(i)

        # no team defeat: per attack pair, the supporters of X that do not beat s
        if not team:
            nb_rows: list[tuple[int, int]] = []
            cnt_sp = array("i", [0]) * ni
            for X, ps in slot_pairs.items():
                for r in slot_sups.get(X, ()):
                    for p in ps:
                        if (r, pS[p]) not in stronger:
                            nb_rows.append((p, r))
                            cnt_sp[r] += 1
            self._nb_off, self._nb_data = _csr_sparse(nb_rows, npairs)
            self._cnt_sp0 = cnt_sp
        if prop:
            cntS = array("i", [0]) * ni
            for _p, r in sigma_rows:
                cntS[r] += 1
            self._cntS0 = cntS

        # conditions -> instances
        crow: list[tuple[int, int]] = []
        srow: list[tuple[int, int]] = []
        cnt = array("i", [0]) * ni
        scnt = array("i", [0]) * ni
        for i, conds in enumerate(inst_conds):
            cnt[i] = len(conds)
            for c in conds:
                crow.append((c, i))
            if prop and dsup[i] < 0:
                sc = []
                for c in conds:
                    if c & 1:  # negated modal: support = -∂ itself
                        sc.append(c)
                    else:
                        slot = c >> 1
                        lay = slot % L
                        sc.append(((slot + 3) * 2) if lay in (DF, OB, PE) else c)
                scnt[i] = len(sc)
                for c in sc:
                    srow.append((c, i))
        self._c_off, self._c_data = _csr_sparse(crow, 2 * S)
        self._conds_off, self._conds_data = _csr(inst_conds)
        if prop:
            self._s_off, self._s_data = _csr_sparse(srow, 2 * S)
        self._cnt0 = cnt
        self._scnt0 = scnt

        # slot arrays (start values)
        opp_n = array("i", [0]) * S
        gminus = bytearray(S)
        open0 = array("i", [0]) * S
        for li in range(nl):
            b = li * L
            opp_n[b + DF] = 1 + len(extra.get(li, ()))
            gminus[b + OB] = 1
            if prop:
                gminus[b + SO] = 1
                for lay in (SD, SO, SP):
                    sup_count[b + lay] = sup_count[b + lay - 3]
        if team:
            for X, ps in slot_pairs.items():
                open0[X] = len(ps)
        self._nlive0 = sup_count
        self._gplus0 = opp_n
        self._gminus0 = gminus
        self._open0 = open0

        fact_ids = [lit_id[f] for f in theory.facts]
        self._theory_facts = fact_ids
        self._keys = all_keys(theory)
        # slots read for each key of all_keys: plain keys (Δ, ∂), then [O], then [P]
        plain = []
        for a in atoms:
            for neg in (False, True):
                li = lit_id[GLit(a, neg)]
                plain.append(li * L)
        modal = []
        for lay in (OB, PE):
            for a in atoms:
                for neg in (False, True):
                    modal.append(lit_id[GLit(a, neg)] * L + lay)
        self._plain_slots = plain
        self._modal_slots = modal
        self._labels = [theory.rules[ri].label for ri in inst_rule]
        self._prefix()

    # ------------------------------------------------------------------ propagation
    def _fresh_state(self) -> dict:
        return {
            "st": bytearray(self._S),
            "splus": bytearray(self._S),
            "sminus": bytearray(self._S),
            "gminus": bytearray(self._gminus0),
            "supapp": bytearray(self._S),
            "win": bytearray(self._S),
            "nlive": array("i", self._nlive0),
            "open": array("i", self._open0),
            "gplus": array("i", self._gplus0),
            "by": array("i", [-1]) * self._S,
            "cnt": array("i", self._cnt0),
            "appl": bytearray(self._ni),
            "disc": bytearray(self._ni),
            "scnt": array("i", self._scnt0),
            "supp": bytearray(self._ni),
            "usupp": bytearray(self._ni),
            "closed": bytearray(len(self._pX)),
            "livebeat": array("i", self._livebeat0),
            "cnt_sp": array("i", self._cnt_sp0) if not self._team else None,
            "dead": bytearray(self._ni),
            "cntS": array("i", self._cntS0) if self._prop else None,
            "deadS": bytearray(self._ni),
            "plus": [],
            "stack": [],
        }

    def _prefix(self) -> None:
        """Propagate everything that holds whatever the facts are; reused by every call."""
        s = self._fresh_state()
        stack = s["stack"]
        EVB = 2 * self._S
        cnt = s["cnt"]
        for i in range(self._ni):
            if cnt[i] == 0:
                stack.append(EVB + 4 * i)
                s["appl"][i] = 1
        if self._prop:
            scnt = s["scnt"]
            for i in range(self._ni):
                if self._dsup[i] < 0 and scnt[i] == 0:
                    stack.append(EVB + 4 * i + 2)
                    s["supp"][i] = 1
        # slots decided from the start: -∂O with no O-rule, and the like
        for X in range(self._S):
            lay = X % self._L
            if lay == D:
                continue
            self._try_minus_static(s, X)
        self._loop(s)
        self._start = s

    def _try_minus_static(self, s: dict, X: int) -> None:
        if s["st"][X] == 0 and s["gminus"][X] and s["nlive"][X] == 0:
            s["st"][X] = 2
            s["stack"].append(2 * X + 1)

    def _run(self, facts: Iterable[GLit]) -> dict:
        st0 = self._start
        s = {
            k: (v[:] if isinstance(v, (bytearray, array)) else (list(v) if isinstance(v, list) else v))
            for k, v in st0.items()
        }
        lit_id = self._lit_id
        isfact = set(self._theory_facts)
        unknown = []
        for f in facts:
            li = lit_id.get(f)
            if li is None:
                unknown.append(f)
            else:
                isfact.add(li)
        self._unknown = unknown
        L = self._L
        st, splus, gminus, nlive, stack = s["st"], s["splus"], s["gminus"], s["nlive"], s["stack"]
        plus = s["plus"]
        for li in range(self._nl):
            X = li * L
            if li in isfact:
                splus[X] = 1
                if st[X] == 0:
                    st[X] = 1
                    plus.append(X)
                    stack.append(2 * X)
            else:
                gminus[X] = 1
                if st[X] == 0 and nlive[X] == 0:
                    st[X] = 2
                    stack.append(2 * X + 1)
        self._loop(s)
        if self.semantics.well_founded:
            while self._unfounded(s):
                self._loop(s)
        return s

    def _loop(self, s: dict) -> None:  # noqa: C901  (one dispatch loop, kept flat for speed)
        L, prop, team = self._L, self._prop, self._team
        EVB = 2 * self._S
        st, splus, sminus, gminus = s["st"], s["splus"], s["sminus"], s["gminus"]
        supapp, win, nlive, open_, gplus, by = (
            s["supapp"], s["win"], s["nlive"], s["open"], s["gplus"], s["by"])
        cnt, appl, disc = s["cnt"], s["appl"], s["disc"]
        scnt, supp, usupp = s["scnt"], s["supp"], s["usupp"]
        closed, livebeat = s["closed"], s["livebeat"]
        cnt_sp, dead, cntS, deadS = s["cnt_sp"], s["dead"], s["cntS"], s["deadS"]
        plus, stack = s["plus"], s["stack"]
        c_off, c_data = self._c_off, self._c_data
        s_off = self._s_off if prop else None
        s_data = self._s_data if prop else None
        dsup, supslot = self._dsup, self._supslot
        beat_off, beat_data = self._beat_off, self._beat_data
        att_off, att_data = self._att_off, self._att_data
        pX, pS = self._pX, self._pS
        nb_off = self._nb_off if not team else None
        nb_data = self._nb_data if not team else None
        sig_off = self._sig_off if prop else None
        sig_data = self._sig_data if prop else None
        opp_extra = self._opp_extra

        def try_plus(X: int) -> None:
            if st[X] == 0 and (splus[X] or (gplus[X] == 0 and supapp[X] and open_[X] == 0)):
                st[X] = 1
                plus.append(X)
                stack.append(2 * X)

        def try_minus(X: int) -> None:
            if st[X] == 0 and gminus[X] and (sminus[X] or nlive[X] == 0 or win[X]):
                st[X] = 2
                stack.append(2 * X + 1)

        def set_sup(X: int, r: int) -> None:
            if not supapp[X]:
                supapp[X] = 1
                by[X] = r
            try_plus(X)

        def kill(r: int) -> None:  # no team defeat: supporter r defeated
            if not dead[r]:
                dead[r] = 1
                X = supslot[r]
                nlive[X] -= 1
                try_minus(X)

        def dec(r: int) -> None:  # no team defeat: one more attacker of r's slot closed
            cnt_sp[r] -= 1
            if cnt_sp[r] == 0 and appl[r]:
                set_sup(supslot[r], r)

        def killS(r: int) -> None:
            if not deadS[r]:
                deadS[r] = 1
                X = supslot[r] + 3
                nlive[X] -= 1
                try_minus(X)

        def decS(r: int) -> None:
            cntS[r] -= 1
            if cntS[r] == 0 and supp[r]:
                set_sup(supslot[r] + 3, r)

        def close(p: int) -> None:
            if not closed[p]:
                closed[p] = 1
                X = pX[p]
                open_[X] -= 1
                try_plus(X)

        def attacker_wins(p: int) -> None:
            X = pX[p]
            if not win[X]:
                win[X] = 1
                try_minus(X)

        while stack:
            ev = stack.pop()
            if ev < EVB:
                X = ev >> 1
                minus = ev & 1
                # body conditions satisfied by ev / refuted by ev (condition ev ^ 1)
                for i in c_data[c_off[ev]:c_off[ev + 1]]:
                    cnt[i] -= 1
                    if cnt[i] == 0 and not disc[i]:
                        appl[i] = 1
                        stack.append(EVB + 4 * i)
                e2 = ev ^ 1
                for i in c_data[c_off[e2]:c_off[e2 + 1]]:
                    if not disc[i] and not appl[i]:
                        disc[i] = 1
                        stack.append(EVB + 4 * i + 1)
                if prop:
                    for i in s_data[s_off[ev]:s_off[ev + 1]]:
                        scnt[i] -= 1
                        if scnt[i] == 0 and not usupp[i]:
                            supp[i] = 1
                            stack.append(EVB + 4 * i + 2)
                    for i in s_data[s_off[e2]:s_off[e2 + 1]]:
                        if not usupp[i] and not supp[i]:
                            usupp[i] = 1
                            stack.append(EVB + 4 * i + 3)
                lay = X % L
                base = X - lay
                if lay == D:
                    li = base // L
                    opps = [li ^ 1, *opp_extra[li]] if li in opp_extra else [li ^ 1]
                    Y = base + DF
                    if not minus:
                        splus[Y] = 1
                        if by[Y] < 0:
                            by[Y] = by[X]
                        try_plus(Y)
                        for m in opps:
                            Z = m * L + DF
                            sminus[Z] = 1
                            try_minus(Z)
                        if prop:
                            splus[base + SD] = 1
                            try_plus(base + SD)
                    else:
                        gminus[Y] = 1
                        try_minus(Y)
                        for m in opps:
                            Z = m * L + DF
                            gplus[Z] -= 1
                            try_plus(Z)
                        if prop:
                            gminus[base + SD] = 1
                            try_minus(base + SD)
                elif lay == OB or lay == SO:
                    Y = X + 1  # ∂P / ∫P of the same literal
                    if not minus:
                        splus[Y] = 1
                        if by[Y] < 0:
                            by[Y] = by[X]
                        try_plus(Y)
                    else:
                        gminus[Y] = 1
                        try_minus(Y)
                continue

            k = ev - EVB
            i = k >> 2
            kind = k & 3
            if kind == 0:  # applicable
                X = dsup[i]
                if X >= 0:
                    if st[X] == 0:
                        st[X] = 1
                        by[X] = i
                        plus.append(X)
                        stack.append(2 * X)
                    continue
                X = supslot[i]
                if team:
                    if X >= 0:
                        set_sup(X, i)
                    for p in beat_data[beat_off[i]:beat_off[i + 1]]:
                        close(p)
                    if not prop:
                        for p in att_data[att_off[i]:att_off[i + 1]]:
                            if livebeat[p] == 0:
                                attacker_wins(p)
                else:
                    if X >= 0 and cnt_sp[i] == 0 and not dead[i]:
                        set_sup(X, i)
                    if not prop:
                        for p in att_data[att_off[i]:att_off[i + 1]]:
                            for r in nb_data[nb_off[p]:nb_off[p + 1]]:
                                kill(r)
                if prop:
                    for p in att_data[att_off[i]:att_off[i + 1]]:
                        for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                            killS(r)
            elif kind == 1:  # discarded
                X = dsup[i]
                if X >= 0:
                    nlive[X] -= 1
                    try_minus(X)
                    continue
                X = supslot[i]
                if team:
                    if X >= 0:
                        nlive[X] -= 1
                        try_minus(X)
                    for p in beat_data[beat_off[i]:beat_off[i + 1]]:
                        livebeat[p] -= 1
                        if livebeat[p] == 0 and (supp if prop else appl)[pS[p]]:
                            attacker_wins(p)
                    if not prop:
                        for p in att_data[att_off[i]:att_off[i + 1]]:
                            close(p)
                else:
                    if X >= 0:
                        kill(i)
                    if not prop:
                        for p in att_data[att_off[i]:att_off[i + 1]]:
                            for r in nb_data[nb_off[p]:nb_off[p + 1]]:
                                dec(r)
                if prop:
                    for p in att_data[att_off[i]:att_off[i + 1]]:
                        for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                            decS(r)
            elif kind == 2:  # supported (ambiguity propagation)
                X = supslot[i]
                if X >= 0 and cntS[i] == 0 and not deadS[i]:
                    set_sup(X + 3, i)
                for p in att_data[att_off[i]:att_off[i + 1]]:
                    if team:
                        if livebeat[p] == 0:
                            attacker_wins(p)
                    else:
                        for r in nb_data[nb_off[p]:nb_off[p + 1]]:
                            kill(r)
            else:  # unsupported
                X = supslot[i]
                if X >= 0:
                    killS(i)
                for p in att_data[att_off[i]:att_off[i + 1]]:
                    if team:
                        close(p)
                    else:
                        for r in nb_data[nb_off[p]:nb_off[p + 1]]:
                            dec(r)

    # ------------------------------------------------------------------ well-founded pass
    def _unfounded(self, s: dict) -> bool:
        """Give ``-`` to every undecided slot of an unfounded set; True if any was found."""
        L, S, ni = self._L, self._S, self._ni
        st, disc = s["st"], s["disc"]
        conds_off, conds_data = self._conds_off, self._conds_data
        c_off, c_data = self._c_off, self._c_data
        dsup, supslot = self._dsup, self._supslot
        founded = bytearray(S)
        fcnt = array("i", [0]) * ni
        work: list[int] = []

        def found(X: int) -> None:
            if st[X] == 0 and not founded[X]:
                founded[X] = 1
                work.append(X)

        for i in range(ni):
            if disc[i]:
                continue
            n = 0
            for c in conds_data[conds_off[i]:conds_off[i + 1]]:
                if not (c & 1) and st[c >> 1] == 0:
                    n += 1
            fcnt[i] = n
            if n == 0:
                X = dsup[i] if dsup[i] >= 0 else supslot[i]
                if X >= 0:
                    found(X)
        while work:
            X = work.pop()
            lay = X % L
            if lay == D:
                found(X + 1)
            elif lay == OB:
                found(X + 1)
            ev = 2 * X
            for i in c_data[c_off[ev]:c_off[ev + 1]]:
                if disc[i]:
                    continue
                fcnt[i] -= 1
                if fcnt[i] == 0:
                    Y = dsup[i] if dsup[i] >= 0 else supslot[i]
                    if Y >= 0:
                        found(Y)
        stack = s["stack"]
        any_new = False
        for X in range(S):
            if st[X] == 0 and not founded[X] and X % L <= PE:
                st[X] = 2
                stack.append(2 * X + 1)
                any_new = True
        return any_new

    # ------------------------------------------------------------------ results
    def _conclusions(self, s: dict) -> Conclusions:
        st, by = s["st"], s["by"]
        keys = self._keys
        codes = [st[X] * 3 + st[X + 1] for X in self._plain_slots]
        codes.extend(st[X] for X in self._modal_slots)
        np_ = len(self._plain_slots)
        proved = {}
        for n, (k, c) in enumerate(zip(keys, codes, strict=True)):
            if c:
                proved[k] = _PLAIN_TAGS[c] if n < np_ else _MODAL_TAGS[c]
        for f in self._unknown:
            proved[str(f)] = _PLAIN_TAGS[4]
        rules: dict[tuple[str, str], str] = {}
        L = self._L
        labels = self._labels
        atoms = self._atoms
        for X in s["plus"]:
            lay = X % L
            if lay > PE:
                continue
            r = by[X]
            if r < 0:
                continue
            li = X // L
            lit = ("~" if li & 1 else "") + atoms[li >> 1]
            if lay == D:
                rules[("+D", lit)] = labels[r]
            elif lay == DF:
                rules[("+d", lit)] = labels[r]
            elif lay == OB:
                rules[("+d", "[O]" + lit)] = labels[r]
            else:
                rules[("+d", "[P]" + lit)] = labels[r]
        from ddlc.reason.explain import explain

        return Conclusions(
            engine=self.name,
            semantics=self.semantics,
            theory=self.theory,
            proved=proved,
            rules=rules,
            explainer=explain,
        )


__all__ = ["NativeEngine"]
