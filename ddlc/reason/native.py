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

from abc import abstractmethod
from array import array
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from itertools import compress
from typing import Any

import numpy as np

from ddlc.lang.theory import GBody, GLit, Kind, Theory
from ddlc.reason.conclusions import Conclusions, Semantics, unknown_fact_tags
from ddlc.reason.explain import explain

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


def _arr(x: np.ndarray) -> array:
    """A numpy integer vector as ``array('i')`` (fast to index from Python)."""
    return array("i", np.ascontiguousarray(x, dtype=np.int32).tobytes())


def _group(keys: np.ndarray, vals: np.ndarray, n: int) -> tuple[array, array]:
    """CSR (offsets, data) of ``vals`` grouped by ``keys`` in ``0..n-1``, order kept per key."""
    keys = np.asarray(keys, dtype=np.int64)
    vals = np.asarray(vals, dtype=np.int32)
    order = np.argsort(keys, kind="stable")
    off = array("i", [0]) * (n + 1)
    if len(keys):
        np.cumsum(np.bincount(keys, minlength=n), out=_i32(off)[1:], dtype=np.int32)
    return off, _arr(vals[order])


def _np(a: array) -> np.ndarray:
    """An ``array('i')`` as an int64 numpy vector (a copy)."""
    return np.frombuffer(a, dtype=np.int32).astype(np.int64) if len(a) else np.zeros(0, np.int64)


def _u8(b: bytearray) -> np.ndarray:
    return np.frombuffer(b, dtype=np.uint8)


def _i32(a: array) -> np.ndarray:
    return np.frombuffer(a, dtype=np.int32)


@dataclass(slots=True)
class State:
    """The propagation state of one call (copied from the baseline, then run to a fixpoint).

    Per slot: ``status`` (0 undecided, 1 ``+``, 2 ``-``); the shortcuts (``+Δq`` for ``∂q``,
    ``+∂O q`` for ``∂P q``; an opponent ``+Δ`` for ``-∂``); ``minus_guard`` (``-Δq`` for ``-∂q``,
    ``-∂O q`` for ``-∂P q``); ``plus_guards_open`` (opponents not yet ``-Δ``);
    ``supporter_applicable``; ``live_supporters`` (not yet discarded); ``open_attacks`` (attack
    pairs not yet closed); ``attacker_won`` (an applicable attacker whose beaters are all
    discarded); ``proved_by`` (the rule instance behind a ``+``).  Per rule instance:
    ``unmet`` body conditions, ``applicable``, ``discarded``, and under ambiguity propagation
    ``unmet_support``, ``supported``, ``unsupported``; without team defeat ``open_pairs`` (per
    slot: attackers not yet out), ``open_beaten`` (per rule: those of them it beats),
    ``defeated``, and ``survivors`` (per slot with a live attacker: the supporters that beat
    every live attacker so far), and the support-layer twins ``open_support_attacks``,
    ``support_defeated``.  Per attack pair: ``attack_closed`` and ``live_beaters``.
    ``stack``: the worklist of events.
    """

    status: bytearray
    plus_shortcut: bytearray
    minus_shortcut: bytearray
    minus_guard: bytearray
    supporter_applicable: bytearray
    attacker_won: bytearray
    live_supporters: array
    open_attacks: array
    plus_guards_open: array
    proved_by: array
    unmet: array
    applicable: bytearray
    discarded: bytearray
    unmet_support: array
    supported: bytearray
    unsupported: bytearray
    attack_closed: bytearray
    live_beaters: array
    open_pairs: array
    open_beaten: array
    defeated: bytearray
    survivors: dict[int, list[int]]
    open_support_attacks: array
    support_defeated: bytearray
    stack: list[int]

    def copy(self) -> State:
        """An independent copy with an empty stack (every array copied; written out, as it
        runs in every call)."""
        return State(
            self.status[:], self.plus_shortcut[:], self.minus_shortcut[:], self.minus_guard[:],
            self.supporter_applicable[:], self.attacker_won[:], self.live_supporters[:],
            self.open_attacks[:], self.plus_guards_open[:], self.proved_by[:], self.unmet[:],
            self.applicable[:], self.discarded[:], self.unmet_support[:], self.supported[:],
            self.unsupported[:], self.attack_closed[:], self.live_beaters[:],
            self.open_pairs[:], self.open_beaten[:], self.defeated[:],
            {X: v[:] for X, v in self.survivors.items()}, self.open_support_attacks[:],
            self.support_defeated[:], [])


class NativeEngine:
    """Forward-chaining DDL engine over a ground theory (see the module docstring)."""

    name = "native"

    def __init__(self, theory: Theory, semantics: Semantics | None = None) -> None:
        self.semantics = semantics or Semantics()
        self._build(theory)
        self._prefix()  # outside _build's frame, so its temporaries are freed first

    # ------------------------------------------------------------------ public API
    def amend(self, theory: Theory) -> None:
        """Insert the rules, superiority and conflicts of ``theory`` (the index is rebuilt)."""
        self._build(self.theory.merged(theory))
        self._prefix()

    def reason(self, facts: Iterable[GLit] = ()) -> Conclusions:
        """Conclusions of the theory plus ``facts``."""
        s, unknown = self._run(facts)
        return self._conclusions(s, unknown)

    # ------------------------------------------------------------------ indexing
    def _build(self, theory: Theory) -> None:  # noqa: C901
        self.theory = theory
        sem = self.semantics
        prop = sem.ambiguity == "propagation"
        team = sem.team_defeat
        L = 7 if prop else 4
        self._L, self._prop, self._team = L, prop, team

        # atom ids in first-seen order (keys are matched to slots, so no sorting is needed)
        atoms: list[str] = []
        aid: dict[str, int] = {}

        def lid(lit: GLit) -> int:
            a = aid.get(lit.atom)
            if a is None:
                a = aid[lit.atom] = len(atoms)
                atoms.append(lit.atom)
            return 2 * a + lit.neg

        for x in theory.inputs:
            lid(GLit(x))
        for f in theory.facts:
            lid(f)

        # opponents beyond the complement (declared conflicts), symmetric
        extra: dict[int, list[int]] = {}
        for a, b in theory.conflicts:
            ia, ib = lid(a), lid(b)
            if ia == ib or ia == ib ^ 1:
                continue
            extra.setdefault(ia, []).append(ib)
            extra.setdefault(ib, []).append(ia)
        for k, v in extra.items():
            extra[k] = list(dict.fromkeys(v))
        self._opp_extra = extra

        def cond(b: GBody, delta: bool) -> int:
            li = lid(b.lit)
            if b.modal is None:
                return (li * L + (D if delta else DF)) * 2
            return (li * L + (OB if b.modal == "O" else PE)) * 2 + (1 if b.negated else 0)

        # instances, flat: conditions, attacked slots, beaten slots
        inst_rule = array("i")
        dsup = array("i")  # Δ slot a strict instance supports, else -1
        supslot = array("i")  # ∂/O/P slot supported (non-defeaters), else -1
        cflat = array("i")
        ccount = array("i")
        aflat = array("i")  # attacked slots = attack pairs, numbered in order
        acount = array("i")
        bflat = array("i")
        bcount = array("i")
        rule_insts: State[str, list[int]] = {}

        def add(ri, conds, ds, ss, bs, ats) -> int:
            inst_rule.append(ri)
            dsup.append(ds)
            supslot.append(ss)
            cflat.extend(conds)
            ccount.append(len(conds))
            aflat.extend(ats)
            acount.append(len(ats))
            bflat.extend(bs)
            bcount.append(len(bs))
            return len(inst_rule) - 1

        sup_ids = {x for pair in theory.superiority for x in pair}
        DEFEASIBLE = Kind.DEFEASIBLE
        for ri, r in enumerate(theory.rules):
            if r.mode is None and r.kind is DEFEASIBLE and not extra:
                # the common case, inlined: factual defeasible rule, complement only
                h = lid(r.head[0])
                n = 0
                for b in r.body:
                    if b.modal is None:
                        lt = b.lit
                        a = aid.get(lt.atom)
                        if a is None:
                            a = lid(lt) >> 1
                        cflat.append(((2 * a + lt.neg) * L + DF) * 2)
                    else:
                        cflat.append(cond(b, False))
                    n += 1
                ss = h * L + DF
                if r.id in sup_ids:
                    rule_insts.setdefault(r.id, []).append(len(inst_rule))
                inst_rule.append(ri)
                dsup.append(-1)
                supslot.append(ss)
                ccount.append(n)
                aflat.append((h ^ 1) * L + DF)
                acount.append(1)
                bflat.append(ss)
                bcount.append(1)
                continue
            mine = rule_insts.setdefault(r.id, []) if r.id in sup_ids else []
            defeater = r.kind is Kind.DEFEATER
            if r.mode is None:
                h = lid(r.head[0])
                e = extra.get(h)
                opps = [h ^ 1, *e] if e else [h ^ 1]
                if r.kind is Kind.STRICT:
                    add(ri, [cond(b, True) for b in r.body], h * L + D, -1, (), ())
                ss = -1 if defeater else h * L + DF
                mine.append(add(ri, [cond(b, False) for b in r.body], -1, ss,
                                () if defeater else (ss,), [m * L + DF for m in opps]))
            elif r.mode == "O":
                base = [cond(b, False) for b in r.body]
                for i, c in enumerate(r.head):
                    h = lid(c)
                    e = extra.get(h)
                    opps = [h ^ 1, *e] if e else [h ^ 1]
                    conds = list(base)
                    for cj in r.head[:i]:
                        j = lid(cj)
                        conds.append((j * L + OB) * 2)
                        conds.append(((j ^ 1) * L + DF) * 2)
                    ss = -1 if defeater else h * L + OB
                    bs = () if defeater else (h * L + OB, h * L + PE)
                    ats = [m * L + OB for m in opps] + [m * L + PE for m in opps]
                    mine.append(add(ri, conds, -1, ss, bs, ats))
            else:  # "P"
                base = [cond(b, False) for b in r.body]
                for c in r.head:
                    h = lid(c)
                    e = extra.get(h)
                    opps = [h ^ 1, *e] if e else [h ^ 1]
                    ss = -1 if defeater else h * L + PE
                    mine.append(add(ri, base, -1, ss, () if defeater else (ss,),
                                    [m * L + OB for m in opps]))
        self._atoms = atoms
        nl = 2 * len(atoms)
        S = nl * L
        self._nl, self._S = nl, S
        ni = len(inst_rule)
        self._ni = ni
        self._inst_rule = inst_rule
        self._dsup = dsup
        self._supslot = supslot
        np_ccount = _np(ccount)
        np_acount = _np(acount)
        att_off = np.zeros(ni + 1, dtype=np.int64)
        np.cumsum(np_acount, out=att_off[1:])
        b_off = np.zeros(ni + 1, dtype=np.int64)
        np.cumsum(_np(bcount), out=b_off[1:])
        self._att_off = _arr(att_off)
        pX = _np(aflat)
        pS = np.repeat(np.arange(ni, dtype=np.int64), np_acount)
        npairs = len(pX)
        self._pX, self._pS = _arr(pX), _arr(pS)

        # superiority over instances -> beaters of attack pairs
        beat_t: list[int] = []
        beat_p: list[int] = []
        sig_p: list[int] = []
        sig_r: list[int] = []
        pXl = self._pX
        for a, b in theory.superiority:
            for t in rule_insts.get(a, ()):
                for s_ in rule_insts.get(b, ()):
                    lo, hi = att_off[s_], att_off[s_ + 1]
                    for X in bflat[b_off[t]:b_off[t + 1]]:
                        for p in range(lo, hi):
                            if pXl[p] == X:
                                beat_t.append(t)
                                beat_p.append(p)
                    if prop:  # attacker t superior to supporter s_ of the slot t attacks
                        ss = supslot[s_]
                        if ss >= 0:
                            for p in range(att_off[t], att_off[t + 1]):
                                if pXl[p] == ss:
                                    sig_p.append(p)
                                    sig_r.append(s_)
        self._beat_off, self._beat_data = _group(np.array(beat_t), np.array(beat_p), ni)
        self._livebeat0 = _arr(np.bincount(np.array(beat_p, dtype=np.int64), minlength=npairs))
        if prop:
            self._sig_off, self._sig_data = _group(np.array(sig_p), np.array(sig_r), npairs)
            self._cntS0 = _arr(np.bincount(np.array(sig_r, dtype=np.int64), minlength=ni))

        # supporters per slot
        np_dsup = _np(dsup)
        np_sup = _np(supslot)
        live_supporters = np.bincount(np_dsup[np_dsup >= 0], minlength=S)
        live_supporters += np.bincount(np_sup[np_sup >= 0], minlength=S)

        # no team defeat, in space linear in the theory (no table per attack and supporter):
        # per attack pair the supporters of its slot that beat it (``pb``), per supporter the
        # number of pairs it beats (``bc``), per slot its supporters by ``bc``, most first
        if not team:
            bt = np.array(beat_t, dtype=np.int64)
            bp = np.array(beat_p, dtype=np.int64)
            own = np_sup[bt] == pX[bp] if len(bt) else np.zeros(0, dtype=bool)
            bt, bp = bt[own], bp[own]
            self._pb_off, self._pb_data = _group(bp, bt, npairs)
            bc = np.bincount(bt, minlength=ni)
            self._bc = _arr(bc)
            rs = np.nonzero(np_sup >= 0)[0]
            rs = rs[np.lexsort((rs, -bc[rs], np_sup[rs]))]
            self._sp_off, self._sp_data = _group(np_sup[rs], rs, S)
            self._beats = set((bt * npairs + bp).tolist())
            self._open_pairs0 = _arr(np.bincount(pX, minlength=S))

        # conditions -> instances
        np_cflat = _np(cflat)
        owner = np.repeat(np.arange(ni, dtype=np.int64), np_ccount)
        self._c_off, self._c_data = _group(np_cflat, owner, 2 * S)
        c_off = np.zeros(ni + 1, dtype=np.int64)
        np.cumsum(np_ccount, out=c_off[1:])
        self._conds_off, self._conds_data = _arr(c_off), _arr(np_cflat)
        self._cnt0 = _arr(np_ccount)
        refs = np.bincount(np_cflat, minlength=2 * S)
        if prop:
            # support conditions (only ∂ instances): plain/modal wanted + -> its ∫ slot
            keep = np_dsup[owner] < 0
            sc = np_cflat[keep]
            slot = sc >> 1
            lay = slot % L
            up = ((sc & 1) == 0) & ((lay == DF) | (lay == OB) | (lay == PE))
            sc = np.where(up, (slot + 3) * 2, sc)
            self._s_off, self._s_data = _group(sc, owner[keep], 2 * S)
            unmet_support = np.bincount(owner[keep], minlength=ni)
            unmet_support[np_dsup >= 0] = 0
            self._scnt0 = _arr(unmet_support)
            refs = refs + np.bincount(sc, minlength=2 * S)
        else:
            self._scnt0 = array("i")
        # an event matters to the loop only if some condition mentions its slot
        pair_refs = refs.reshape(-1, 2)
        dep = (pair_refs[:, 0] + pair_refs[:, 1]) > 0
        self._dep = bytearray(np.repeat(dep, 2).astype(np.uint8).tobytes())

        # slot start values
        lits = np.arange(nl, dtype=np.int64) * L
        plus_guards_open = np.zeros(S, dtype=np.int64)
        plus_guards_open[lits + DF] = 1
        for li, ex in extra.items():
            plus_guards_open[li * L + DF] += len(ex)
        minus_guard = np.zeros(S, dtype=np.uint8)
        minus_guard[lits + OB] = 1
        if prop:
            minus_guard[lits + SO] = 1
            for lay_ in (SD, SO, SP):
                live_supporters[lits + lay_] = live_supporters[lits + lay_ - 3]
        open0 = np.bincount(pX, minlength=S) if team else np.zeros(S, dtype=np.int64)
        self._nlive0 = _arr(live_supporters)
        self._gplus0 = _arr(plus_guards_open)
        self._gminus0 = bytearray(minus_guard.tobytes())
        self._open0 = _arr(open0)
        self._dslots = lits
        # the ∂ (and ∫) slots the first wave re-checks, and the first wave's plain loop
        self._theory_facts = [lid(f) for f in theory.facts]
        self._labels = [theory.rules[ri].label for ri in inst_rule]
        # what results read, fixed for this build (an amend builds a new one)
        self._keyspace = _Keys(atoms, L, nl, self._dslots, self._labels)
        self._aid: dict[str, int] | None = None  # the keyspace's, once a call needs it

    # ------------------------------------------------------------------ propagation state
    def _fresh_state(self) -> State:
        S, ni, prop, team = self._S, self._ni, self._prop, self._team
        return State(
            status=bytearray(S),
            plus_shortcut=bytearray(S),
            minus_shortcut=bytearray(S),
            minus_guard=bytearray(self._gminus0),
            supporter_applicable=bytearray(S),
            attacker_won=bytearray(S),
            live_supporters=array("i", self._nlive0),
            open_attacks=array("i", self._open0),
            plus_guards_open=array("i", self._gplus0),
            proved_by=array("i", [-1]) * S,
            unmet=array("i", self._cnt0),
            applicable=bytearray(ni),
            discarded=bytearray(ni),
            # the arrays of the other options stay empty (never read under these options)
            unmet_support=array("i", self._scnt0) if prop else array("i"),
            supported=bytearray(ni if prop else 0),
            unsupported=bytearray(ni if prop else 0),
            attack_closed=bytearray(len(self._pX)),
            live_beaters=array("i", self._livebeat0),
            open_pairs=array("i", self._open_pairs0) if not team else array("i"),
            open_beaten=array("i", self._bc) if not team else array("i"),
            defeated=bytearray(0 if team else ni),
            survivors={},
            open_support_attacks=array("i", self._cntS0) if prop else array("i"),
            support_defeated=bytearray(ni if prop else 0),
            stack=[],
        )

    def _prefix(self) -> None:
        """Propagate everything that holds whatever the facts are; every call starts here."""
        s = self._fresh_state()
        for name in ("_nlive0", "_gplus0", "_gminus0", "_open0", "_cnt0", "_livebeat0",
                     "_scnt0", "_open_pairs0", "_cntS0"):  # start values: copied, not needed again
            self.__dict__.pop(name, None)
        stack = s.stack
        EVB = 2 * self._S
        empty = np.nonzero(_i32(s.unmet) == 0)[0]
        _u8(s.applicable)[empty] = 1
        stack.extend((EVB + 4 * empty).tolist())
        if self._prop:
            sup_ok = np.nonzero((_i32(s.unmet_support) == 0) & (np.frombuffer(self._dsup, np.int32) < 0))[0]
            _u8(s.supported)[sup_ok] = 1
            stack.extend((EVB + 4 * sup_ok + 2).tolist())
        # -∂O (and then -∂P) for literals no O-rule (P-rule) concludes, in bulk
        status = _u8(s.status)
        live_supporters = _i32(s.live_supporters)
        minus_guard = _u8(s.minus_guard)
        dep = _u8(self._dep)
        lits = self._dslots
        for lo in (OB, SO) if self._prop else (OB,):
            o = lits + lo
            om = o[live_supporters[o] == 0]
            status[om] = 2
            minus_guard[om + 1] = 1
            p = om + 1
            pm = p[live_supporters[p] == 0]
            status[pm] = 2
            ev = np.concatenate([2 * om + 1, 2 * pm + 1])
            stack.extend(ev[dep[ev] == 1].tolist())
        del status, live_supporters, minus_guard, dep
        self._loop(s)
        self._start = s
        facts = set(self._theory_facts)
        nl = self._nl
        self._closed = bytearray(nl)  # literals a call cannot make facts (none by default)
        if self.theory.inputs:
            # A lawset that declares its inputs: the other literals are facts only as the
            # theory says (a call naming one takes the general baseline below instead), so
            # their first wave is propagated here, once, instead of in every call.
            aid = self._aid = self._keyspace.aid()
            closed = np.ones(nl, dtype=bool)
            for x in self.theory.inputs:
                a = aid[x]
                closed[2 * a:2 * a + 2] = False
            if closed.any() and not closed.all():
                pre = self._copy_start()
                self._first_wave_bulk(pre, facts, only=closed)
                self._loop(pre)
                dep = self._live_dep(pre)
                base = pre.copy()
                self._first_wave_bulk(base, facts, dep=dep)
                self._baseline = _Baseline(base, pre.status, dep)
                if facts:  # a theory fact is +Δ in either baseline: naming it changes nothing
                    closed[np.fromiter(facts, dtype=np.int64)] = False
                self._closed = bytearray(closed.astype(np.uint8).tobytes())
                self._baseline_all: _Baseline | None = None
                return
        self._baseline = self._general_baseline()
        del self._start

    def _general_baseline(self) -> _Baseline:
        """The baseline for any facts: the prefix plus the first wave with the theory's own
        facts, not yet propagated, and the slots the prefix decided (final in every call)."""
        base = self._copy_start()
        self._first_wave_bulk(base, set(self._theory_facts))
        return _Baseline(base, self._start.status, self._dep)

    def _live_dep(self, s: State) -> bytearray:
        """The slot events that can still change something from state ``s`` on: those of a
        body condition of a rule instance that ``s`` has not decided (applicable or
        discarded are final).  Dropping the others changes no state, and keeps the order of
        the rest.  (Ambiguity propagation also reads support conditions: no refinement.)"""
        if self._prop:
            return self._dep
        c_off = np.frombuffer(self._c_off, dtype=np.int32)
        owner = np.frombuffer(self._c_data, dtype=np.int32)
        decided = (_u8(s.applicable) | _u8(s.discarded)).astype(bool)
        ev = np.repeat(np.arange(len(c_off) - 1, dtype=np.int64), np.diff(c_off))
        live = np.bincount(ev[~decided[owner]], minlength=2 * self._S).reshape(-1, 2).sum(1) > 0
        return bytearray(np.repeat(live, 2).astype(np.uint8).tobytes())

    def _copy_start(self) -> State:
        s = self._start.copy()
        s.stack = []
        return s

    def _run(self, facts: Iterable[GLit]) -> tuple[State, list[GLit]]:
        """Start from the baseline (prefix + first wave with the theory's own facts), turn the
        call's facts into facts, then run the worklist.  Cost: O(|facts|) plus propagation."""
        bl = self._baseline
        base = bl.state
        aid = self._aid
        if aid is None:
            aid = self._aid = self._keyspace.aid()
        L = self._L
        status = base.status
        closed = self._closed
        unknown: list[GLit] = []
        new: list[int] = []
        ids: list[int] = []
        general = False
        for f in facts:
            a = aid.get(f.atom)
            if a is None:
                unknown.append(f)
                continue
            li = 2 * a + f.neg
            if closed[li]:
                general = True
            ids.append(li)
            if status[li * L] != 1 and li not in new:
                new.append(li)
        if general:
            # a fact the lawset's inputs do not declare: start from the general baseline
            if self._baseline_all is None:
                self._baseline_all = self._general_baseline()
            bl = self._baseline_all
            base = bl.state
            status = base.status
            new = list(dict.fromkeys(li for li in ids if status[li * L] != 1))
        s = base.copy()
        if not new:
            s.stack = list(base.stack)
        else:
            self._make_facts(s, new, bl)
        dep = bl.dep
        self._loop(s, (), dep)
        if self.semantics.well_founded:
            while True:
                refute = self._unfounded(s)
                if not refute:
                    break
                self._loop(s, refute, dep)
        return s, unknown

    def _make_facts(self, s: State, new: list[int], bl: _Baseline) -> None:
        """Correct the baseline's first wave for literals that are facts in this call."""
        base, patches = bl.state, bl.patches
        status = s.status
        plus_shortcut = s.plus_shortcut
        minus_shortcut = s.minus_shortcut
        minus_guard = s.minus_guard
        plus_guards_open = s.plus_guards_open
        # 1-2. the ∂ (∫) slots whose guards change lose their baseline decision; undo "not a
        # fact" and apply "fact"
        affected: list[int] = []
        events: list[int] = []
        removed: set[int] = set()
        for li in new:
            pt = patches.get(li)
            if pt is None:
                pt = patches[li] = self._patch(bl, li)
            reset, unguard, reopen, shortcut, X, ev, opps, aff = pt
            if reset:  # decided by the first wave: undone (and its event dropped)
                for Y in reset:
                    status[Y] = 0
                removed.update(reset)
            for Y in unguard:
                minus_guard[Y] = 0
            if reopen:  # was -Δ: its event dropped, the opponents' +guards reopened
                for Y in reopen:
                    plus_guards_open[Y] += 1
                removed.add(X)
            for Y in shortcut:
                plus_shortcut[Y] = 1
            status[X] = 1
            for Y in opps:
                minus_shortcut[Y] = 1
            if ev >= 0:
                events.append(ev)
            affected += aff
        # 3. the baseline's queue without what was undone
        if removed:
            stack = s.stack = [e for e in base.stack if (e >> 1) not in removed]
        else:
            stack = s.stack = list(base.stack)
        stack.extend(events)
        # 4. re-decide the affected slots as the first wave does.  Here that reduces to the
        # shortcuts: a fact's own ∂ (∫) slot has its +shortcut; an opposed ∂ slot has its
        # -shortcut, and its +guard is open (the fact is an opponent not -Δ).  A slot listed
        # twice is decided at its first visit or stays undecided at both.
        dep = bl.dep
        proved_by = s.proved_by
        for Y in affected:
            if status[Y]:
                continue
            if plus_shortcut[Y]:
                status[Y] = 1
                proved_by[Y] = -1  # proved by the fact: no rule
                if dep[2 * Y]:
                    stack.append(2 * Y)
            elif minus_guard[Y]:
                status[Y] = 2
                if dep[2 * Y + 1]:
                    stack.append(2 * Y + 1)

    def _patch(self, bl: _Baseline, li: int) -> tuple:
        """What making literal ``li`` a fact changes in ``base`` (see :meth:`_make_facts`):
        the ∂ (∫) slots the first wave decided, to re-decide; the guards to clear; the
        opponents' +guards to reopen (when it was -Δ); the shortcuts to set; its Δ slot and
        event; the ∂ slots it opposes; and every ∂ (∫) slot it affects."""
        L, prop = self._L, self._prop
        X = li * L
        opps = tuple(m * L + DF for m in (li ^ 1, *self._opp_extra.get(li, ())))
        aff = (X + DF, X + SD, *opps) if prop else (X + DF, *opps)
        status, fixed = bl.state.status, bl.fixed
        reset = tuple(Y for Y in dict.fromkeys(aff) if status[Y] and not fixed[Y])
        was_minus = status[X] == 2  # was -Δ: undo its guard effects
        unguard = ((X, X + DF, X + SD) if prop else (X, X + DF)) if was_minus else (X,)
        reopen = opps if was_minus else ()
        shortcut = (X, X + DF, X + SD) if prop else (X, X + DF)
        ev = 2 * X if bl.dep[2 * X] else -1
        return reset, unguard, reopen, shortcut, X, ev, opps, aff

    def _first_wave_bulk(self, s: State, isfact: set[int], only: np.ndarray | None = None,
                         dep: bytearray | None = None) -> None:
        """Decide Δ of every literal (of the literals in the mask ``only``) from ``isfact`` and
        re-check every ∂ (∫) slot (vectorised); queue the events ``dep`` keeps."""
        L, prop, nl = self._L, self._prop, self._nl
        status, plus_shortcut, minus_shortcut = _u8(s.status), _u8(s.plus_shortcut), _u8(s.minus_shortcut)
        minus_guard = _u8(s.minus_guard)
        supporter_applicable = _u8(s.supporter_applicable)
        attacker_won = _u8(s.attacker_won)
        live_supporters = _i32(s.live_supporters)
        open_attacks = _i32(s.open_attacks)
        plus_guards_open = _i32(s.plus_guards_open)
        dep = _u8(self._dep if dep is None else dep)
        stack = s.stack
        Dsl = self._dslots
        fact = np.zeros(nl, dtype=bool)
        if isfact:
            fact[np.fromiter(isfact, dtype=np.int64)] = True
        undec = status[Dsl] == 0
        nonfact = ~fact
        if only is not None:
            fact &= only
            nonfact &= only
        plus_shortcut[Dsl[fact]] = 1
        minus_guard[Dsl[nonfact]] = 1
        P = Dsl[fact & undec]
        M = Dsl[nonfact & undec & (live_supporters[Dsl] == 0)]
        status[P] = 1
        status[M] = 2
        ev = np.concatenate([2 * P, 2 * M + 1])
        stack.extend(ev[dep[ev] == 1].tolist())
        lp = P // L
        lm = M // L
        plus_shortcut[P + DF] = 1
        minus_shortcut[(lp ^ 1) * L + DF] = 1
        minus_guard[M + DF] = 1
        plus_guards_open[(lm ^ 1) * L + DF] -= 1
        if self._opp_extra:
            newp, newm = set(lp.tolist()), set(lm.tolist())
            for li, ex in self._opp_extra.items():
                for m in ex:
                    if li in newp:
                        minus_shortcut[m * L + DF] = 1
                    if li in newm:
                        plus_guards_open[m * L + DF] -= 1
        if prop:
            plus_shortcut[P + SD] = 1
            minus_guard[M + SD] = 1
        for lay in (DF, SD) if prop else (DF,):
            c = Dsl + lay
            c = c[status[c] == 0]
            ok = (plus_shortcut[c] == 1) | ((plus_guards_open[c] == 0)
                                            & (supporter_applicable[c] == 1) & (open_attacks[c] == 0))
            pl = c[ok]
            status[pl] = 1
            _i32(s.proved_by)[c[plus_shortcut[c] == 1]] = -1  # proved by a fact: no rule
            c = c[~ok]
            mi = c[(minus_guard[c] == 1) & ((minus_shortcut[c] == 1) | (live_supporters[c] == 0)
                                            | (attacker_won[c] == 1))]
            status[mi] = 2
            ev = np.concatenate([2 * pl, 2 * mi + 1])
            stack.extend(ev[dep[ev] == 1].tolist())

    def _loop(self, s: State, refute: list[int] = (), dep: bytearray | None = None) -> None:
        """Run the worklist to its fixpoint; ``refute``: slots to give ``-`` first (unfounded);
        ``dep``: the slot events that can still change something (default: every event some
        body condition mentions)."""
        if dep is None:
            dep = self._dep
        if self._team and not self._prop:
            self._loop_default(s, refute, dep)
        else:
            self._loop_any(s, refute, dep)

    def _loop_default(self, s: State, refute: list[int], dep: bytearray) -> None:  # noqa: C901
        """:meth:`_loop_any` for the default options (team defeat, ambiguity blocking), with
        their branches resolved: the same events in the same order, so the same results."""
        L = self._L
        EVB = 2 * self._S
        status = s.status
        plus_shortcut = s.plus_shortcut
        minus_shortcut = s.minus_shortcut
        minus_guard = s.minus_guard
        supporter_applicable = s.supporter_applicable
        attacker_won = s.attacker_won
        live_supporters = s.live_supporters
        open_attacks = s.open_attacks
        plus_guards_open = s.plus_guards_open
        proved_by = s.proved_by
        unmet, applicable, discarded = s.unmet, s.applicable, s.discarded
        attack_closed, live_beaters = s.attack_closed, s.live_beaters
        stack = s.stack
        push = stack.append
        c_off, c_data = self._c_off, self._c_data
        dsup, supslot = self._dsup, self._supslot
        beat_off, beat_data = self._beat_off, self._beat_data
        att_off, pX, pS = self._att_off, self._pX, self._pS
        opp_extra = self._opp_extra

        def derived(X: int, minus: int) -> None:
            """Effects of a new tag on the slots guarded by it (Δ -> ∂, O -> P)."""
            ev = 2 * X + minus
            if dep[ev]:
                push(ev)
            lay = X % L
            if lay == D:
                li = X // L
                Y = X + DF
                if not minus:
                    plus_shortcut[Y] = 1
                    if proved_by[Y] < 0:
                        proved_by[Y] = proved_by[X]
                    try_plus(Y)
                    Z = (li ^ 1) * L + DF
                    minus_shortcut[Z] = 1
                    try_minus(Z)
                    for m in opp_extra.get(li, ()):
                        Z = m * L + DF
                        minus_shortcut[Z] = 1
                        try_minus(Z)
                else:
                    minus_guard[Y] = 1
                    try_minus(Y)
                    Z = (li ^ 1) * L + DF
                    plus_guards_open[Z] -= 1
                    try_plus(Z)
                    for m in opp_extra.get(li, ()):
                        Z = m * L + DF
                        plus_guards_open[Z] -= 1
                        try_plus(Z)
            elif lay == OB:
                Y = X + 1  # ∂P of the same literal
                if not minus:
                    plus_shortcut[Y] = 1
                    if proved_by[Y] < 0:
                        proved_by[Y] = proved_by[X]
                    try_plus(Y)
                else:
                    minus_guard[Y] = 1
                    try_minus(Y)

        def try_plus(X: int) -> None:
            if status[X] == 0 and (plus_shortcut[X] or (
                    plus_guards_open[X] == 0 and supporter_applicable[X] and open_attacks[X] == 0)):
                status[X] = 1
                derived(X, 0)

        def try_minus(X: int) -> None:
            if status[X] == 0 and minus_guard[X] and (
                    minus_shortcut[X] or live_supporters[X] == 0 or attacker_won[X]):
                status[X] = 2
                derived(X, 1)

        for X in refute:
            if status[X] == 0:
                status[X] = 2
                derived(X, 1)

        pop = stack.pop
        while stack:
            ev = pop()
            if ev < EVB:
                # body conditions satisfied by ev, and refuted by it (condition ev ^ 1)
                a, b = c_off[ev], c_off[ev + 1]
                if a != b:
                    for i in c_data[a:b]:
                        unmet[i] -= 1
                        if unmet[i] == 0 and not discarded[i]:
                            applicable[i] = 1
                            push(EVB + 4 * i)
                e2 = ev ^ 1
                a, b = c_off[e2], c_off[e2 + 1]
                if a != b:
                    for i in c_data[a:b]:
                        if not discarded[i] and not applicable[i]:
                            discarded[i] = 1
                            push(EVB + 4 * i + 1)
                continue
            k = ev - EVB
            i = k >> 2
            if not k & 1:  # applicable
                X = dsup[i]
                if X >= 0:
                    if status[X] == 0:
                        status[X] = 1
                        proved_by[X] = i
                        derived(X, 0)
                    continue
                X = supslot[i]
                if X >= 0 and not status[X]:  # set_sup + try_plus, inlined
                    if not supporter_applicable[X]:
                        supporter_applicable[X] = 1
                        proved_by[X] = i
                    if plus_shortcut[X] or (plus_guards_open[X] == 0 and open_attacks[X] == 0):
                        status[X] = 1
                        derived(X, 0)
                a, b = beat_off[i], beat_off[i + 1]
                if a != b:
                    for p in beat_data[a:b]:  # close(p), inlined
                        Y = pX[p]
                        if not status[Y] and not attack_closed[p]:
                            attack_closed[p] = 1
                            open_attacks[Y] -= 1
                            if open_attacks[Y] == 0 and (plus_shortcut[Y] or (
                                    plus_guards_open[Y] == 0 and supporter_applicable[Y])):
                                status[Y] = 1
                                derived(Y, 0)
                for p in range(att_off[i], att_off[i + 1]):
                    Y = pX[p]
                    if live_beaters[p] == 0 and not status[Y] and not attacker_won[Y]:
                        attacker_won[Y] = 1  # attacker_wins(p), inlined
                        try_minus(Y)
            else:  # discarded
                X = dsup[i]
                if X >= 0:
                    live_supporters[X] -= 1
                    try_minus(X)
                    continue
                X = supslot[i]
                if X >= 0 and not status[X]:  # try_minus(X), inlined
                    live_supporters[X] -= 1
                    if minus_guard[X] and (minus_shortcut[X] or live_supporters[X] == 0
                                           or attacker_won[X]):
                        status[X] = 2
                        derived(X, 1)
                a, b = beat_off[i], beat_off[i + 1]
                if a != b:
                    for p in beat_data[a:b]:
                        Y = pX[p]
                        if status[Y]:
                            continue
                        live_beaters[p] -= 1
                        if live_beaters[p] == 0 and applicable[pS[p]] and not attacker_won[Y]:
                            attacker_won[Y] = 1  # attacker_wins(p), inlined
                            try_minus(Y)
                for p in range(att_off[i], att_off[i + 1]):  # close(p), inlined
                    Y = pX[p]
                    if not status[Y] and not attack_closed[p]:
                        attack_closed[p] = 1
                        open_attacks[Y] -= 1
                        if open_attacks[Y] == 0 and (plus_shortcut[Y] or (
                                plus_guards_open[Y] == 0 and supporter_applicable[Y])):
                            status[Y] = 1
                            derived(Y, 0)

    def _loop_any(self, s: State, refute: list[int], dep: bytearray) -> None:  # noqa: C901
        """Run the worklist to its fixpoint under any options (see :meth:`_loop`)."""
        L, prop, team = self._L, self._prop, self._team
        EVB = 2 * self._S
        status = s.status
        plus_shortcut = s.plus_shortcut
        minus_shortcut = s.minus_shortcut
        minus_guard = s.minus_guard
        supporter_applicable = s.supporter_applicable
        attacker_won = s.attacker_won
        live_supporters = s.live_supporters
        open_attacks = s.open_attacks
        plus_guards_open = s.plus_guards_open
        proved_by = s.proved_by
        unmet, applicable, discarded = s.unmet, s.applicable, s.discarded
        unmet_support, supported, unsupported = s.unmet_support, s.supported, s.unsupported
        attack_closed, live_beaters = s.attack_closed, s.live_beaters
        open_pairs, open_beaten = s.open_pairs, s.open_beaten
        defeated, survivors = s.defeated, s.survivors
        open_support_attacks = s.open_support_attacks
        support_defeated = s.support_defeated
        stack = s.stack
        c_off, c_data = self._c_off, self._c_data
        s_off = self._s_off if prop else c_off
        s_data = self._s_data if prop else c_data
        dsup, supslot = self._dsup, self._supslot
        beat_off, beat_data = self._beat_off, self._beat_data
        att_off, pX, pS = self._att_off, self._pX, self._pS
        if not team:
            pb_off, pb_data, bc = self._pb_off, self._pb_data, self._bc
            sp_off, sp_data, beats = self._sp_off, self._sp_data, self._beats
            npairs = len(pX)
        sig_off = self._sig_off if prop else None
        sig_data = self._sig_data if prop else None
        opp_extra = self._opp_extra
        active = supported if prop else applicable

        def derived(X: int, minus: int) -> None:
            """Effects of a new tag on the slots guarded by it (Δ -> ∂/∫, O -> P)."""
            ev = 2 * X + minus
            if dep[ev]:
                stack.append(ev)
            lay = X % L
            if lay == D:
                li = X // L
                Y = X + DF
                if not minus:
                    plus_shortcut[Y] = 1
                    if proved_by[Y] < 0:
                        proved_by[Y] = proved_by[X]
                    try_plus(Y)
                    Z = (li ^ 1) * L + DF
                    minus_shortcut[Z] = 1
                    try_minus(Z)
                    for m in opp_extra.get(li, ()):
                        Z = m * L + DF
                        minus_shortcut[Z] = 1
                        try_minus(Z)
                    if prop:
                        plus_shortcut[X + SD] = 1
                        try_plus(X + SD)
                else:
                    minus_guard[Y] = 1
                    try_minus(Y)
                    Z = (li ^ 1) * L + DF
                    plus_guards_open[Z] -= 1
                    try_plus(Z)
                    for m in opp_extra.get(li, ()):
                        Z = m * L + DF
                        plus_guards_open[Z] -= 1
                        try_plus(Z)
                    if prop:
                        minus_guard[X + SD] = 1
                        try_minus(X + SD)
            elif lay == OB or lay == SO:
                Y = X + 1  # ∂P / ∫P of the same literal
                if not minus:
                    plus_shortcut[Y] = 1
                    if proved_by[Y] < 0:
                        proved_by[Y] = proved_by[X]
                    try_plus(Y)
                else:
                    minus_guard[Y] = 1
                    try_minus(Y)

        def try_plus(X: int) -> None:
            if status[X] == 0 and (plus_shortcut[X] or (
                    plus_guards_open[X] == 0 and supporter_applicable[X] and open_attacks[X] == 0)):
                status[X] = 1
                derived(X, 0)

        def try_minus(X: int) -> None:
            if status[X] == 0 and minus_guard[X] and (
                    minus_shortcut[X] or live_supporters[X] == 0 or attacker_won[X]):
                status[X] = 2
                derived(X, 1)

        def set_sup(X: int, r: int) -> None:
            if not supporter_applicable[X]:
                supporter_applicable[X] = 1
                if not status[X]:  # the rule behind a decided slot stays the one that decided it
                    proved_by[X] = r
            try_plus(X)

        def kill(r: int) -> None:  # no team defeat: supporter r defeated
            if not defeated[r]:
                defeated[r] = 1
                X = supslot[r]
                live_supporters[X] -= 1
                try_minus(X)

        def activate(p: int) -> None:
            """No team defeat: the attacker of pair p is live, so every supporter of its slot
            that does not beat it is defeated.  After the slot's first live attacker only the
            survivors (the beaters of that attacker) are looked at again."""
            X = pX[p]
            if status[X]:
                return
            surv = survivors.get(X)
            if surv is None:
                keep = pb_data[pb_off[p]:pb_off[p + 1]]
                keepset = set(keep)
                for r in sp_data[sp_off[X]:sp_off[X + 1]]:
                    if r not in keepset:
                        kill(r)
                survivors[X] = [r for r in keep if not defeated[r]]
                return
            alive = []
            for r in surv:
                if defeated[r]:
                    continue
                if r * npairs + p in beats:
                    alive.append(r)
                else:
                    kill(r)
            survivors[X] = alive

        def closed(p: int) -> None:
            """No team defeat: the attacker of pair p is out.  A supporter r of the slot wins
            once every attacker it does not beat is out: ``open_pairs == open_beaten[r]``,
            which only a supporter beating at least that many pairs can meet (supporters are
            stored by that number, most first), so the scan is linear over the call."""
            X = pX[p]
            if status[X]:
                return
            n = open_pairs[X] - 1
            open_pairs[X] = n
            for t in pb_data[pb_off[p]:pb_off[p + 1]]:
                open_beaten[t] -= 1
            for k in range(sp_off[X], sp_off[X + 1]):
                r = sp_data[k]
                if bc[r] < n or status[X]:
                    break
                if open_beaten[r] == n and applicable[r] and not defeated[r]:
                    set_sup(X, r)

        def killS(r: int) -> None:
            if not support_defeated[r]:
                support_defeated[r] = 1
                X = supslot[r] + 3
                live_supporters[X] -= 1
                try_minus(X)

        def decS(r: int) -> None:
            open_support_attacks[r] -= 1
            if open_support_attacks[r] == 0 and supported[r] and not support_defeated[r]:
                set_sup(supslot[r] + 3, r)

        def close(p: int) -> None:
            # the counters of a decided slot are never read again: skip them
            X = pX[p]
            if not status[X] and not attack_closed[p]:
                attack_closed[p] = 1
                open_attacks[X] -= 1
                if open_attacks[X] == 0 and (plus_shortcut[X] or (
                        plus_guards_open[X] == 0 and supporter_applicable[X])):
                    status[X] = 1
                    derived(X, 0)

        def attacker_wins(p: int) -> None:
            X = pX[p]
            if not attacker_won[X]:
                attacker_won[X] = 1
                try_minus(X)

        for X in refute:
            if status[X] == 0:
                status[X] = 2
                derived(X, 1)

        while stack:
            ev = stack.pop()
            if ev < EVB:
                # body conditions satisfied by ev, and refuted by it (condition ev ^ 1)
                a, b = c_off[ev], c_off[ev + 1]
                if a != b:
                    for i in c_data[a:b]:
                        unmet[i] -= 1
                        if unmet[i] == 0 and not discarded[i]:
                            applicable[i] = 1
                            stack.append(EVB + 4 * i)
                e2 = ev ^ 1
                a, b = c_off[e2], c_off[e2 + 1]
                if a != b:
                    for i in c_data[a:b]:
                        if not discarded[i] and not applicable[i]:
                            discarded[i] = 1
                            stack.append(EVB + 4 * i + 1)
                if prop:
                    for i in s_data[s_off[ev]:s_off[ev + 1]]:
                        unmet_support[i] -= 1
                        if unmet_support[i] == 0 and not unsupported[i]:
                            supported[i] = 1
                            stack.append(EVB + 4 * i + 2)
                    for i in s_data[s_off[e2]:s_off[e2 + 1]]:
                        if not unsupported[i] and not supported[i]:
                            unsupported[i] = 1
                            stack.append(EVB + 4 * i + 3)
                continue

            k = ev - EVB
            i = k >> 2
            kind = k & 3
            if kind == 0:  # applicable
                X = dsup[i]
                if X >= 0:
                    if status[X] == 0:
                        status[X] = 1
                        proved_by[X] = i
                        derived(X, 0)
                    continue
                X = supslot[i]
                if team:
                    if X >= 0 and not status[X]:  # set_sup + try_plus, inlined
                        if not supporter_applicable[X]:
                            supporter_applicable[X] = 1
                            proved_by[X] = i
                        if plus_shortcut[X] or (plus_guards_open[X] == 0 and open_attacks[X] == 0):
                            status[X] = 1
                            derived(X, 0)
                    a, b = beat_off[i], beat_off[i + 1]
                    if a != b:
                        for p in beat_data[a:b]:
                            close(p)
                    if not prop:
                        for p in range(att_off[i], att_off[i + 1]):
                            if live_beaters[p] == 0 and not status[pX[p]]:
                                attacker_wins(p)
                else:
                    if X >= 0 and not defeated[i] and open_pairs[X] == open_beaten[i]:
                        set_sup(X, i)
                    if not prop:
                        for p in range(att_off[i], att_off[i + 1]):
                            activate(p)
                if prop:
                    for p in range(att_off[i], att_off[i + 1]):
                        for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                            killS(r)
            elif kind == 1:  # discarded
                X = dsup[i]
                if X >= 0:
                    live_supporters[X] -= 1
                    try_minus(X)
                    continue
                X = supslot[i]
                if team:
                    if X >= 0 and not status[X]:  # try_minus(X), inlined
                        live_supporters[X] -= 1
                        if minus_guard[X] and (minus_shortcut[X] or live_supporters[X] == 0
                                               or attacker_won[X]):
                            status[X] = 2
                            derived(X, 1)
                    a, b = beat_off[i], beat_off[i + 1]
                    if a != b:
                        for p in beat_data[a:b]:
                            if status[pX[p]]:
                                continue
                            live_beaters[p] -= 1
                            if live_beaters[p] == 0 and active[pS[p]]:
                                attacker_wins(p)
                    if not prop:
                        for p in range(att_off[i], att_off[i + 1]):  # close(p), inlined
                            X = pX[p]
                            if not status[X] and not attack_closed[p]:
                                attack_closed[p] = 1
                                open_attacks[X] -= 1
                                if open_attacks[X] == 0 and (plus_shortcut[X] or (
                                        plus_guards_open[X] == 0 and supporter_applicable[X])):
                                    status[X] = 1
                                    derived(X, 0)
                else:
                    if X >= 0:
                        kill(i)
                    if not prop:
                        for p in range(att_off[i], att_off[i + 1]):
                            closed(p)
                if prop:
                    for p in range(att_off[i], att_off[i + 1]):
                        for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                            decS(r)
            elif kind == 2:  # supported (ambiguity propagation)
                X = supslot[i]
                if X >= 0 and open_support_attacks[i] == 0 and not support_defeated[i]:
                    set_sup(X + 3, i)
                for p in range(att_off[i], att_off[i + 1]):
                    if team:
                        if live_beaters[p] == 0:
                            attacker_wins(p)
                    else:
                        activate(p)
            else:  # unsupported
                X = supslot[i]
                if X >= 0:
                    killS(i)
                for p in range(att_off[i], att_off[i + 1]):
                    if team:
                        close(p)
                    else:
                        closed(p)

    # ------------------------------------------------------------------ well-founded pass
    def _unfounded(self, s: State) -> list[int]:  # noqa: C901
        """The undecided slots outside the *possible* set; they are refuted next.

        A set U of undecided slots is unfounded when every slot in it meets its ``-``
        condition once every slot of U is read as ``-`` (a body element wanting ``-∂O a``,
        ``~[O]a``, then holds when ∂O a is in U); the greatest such set is refuted.  Its
        complement among the undecided slots, *possible*, is the least fixpoint of the duals
        of the ``-`` conditions: Δq when a strict rule for q has a possible body; ∂q when Δq is,
        or when some rule for q has a possible body, no opponent is +Δ, and every attacker that
        is still applicable under U is beaten by a rule for q with a possible body (without team
        defeat: by that same rule); ∂O/∂P alike per index, and ∂P q when ∂O q is.  A body is
        possible when no element is refuted under U: a plain or modal element is proved or
        possible, a negated modal one is not proved.  An attacker is applicable under U when
        its positive elements are proved and its negated modal ones are ``-`` or in U: it stops
        being so when one of those becomes possible.  Under ambiguity propagation the attacks
        of the ∂ layers read *supported under U* instead, and the support slots ∫ are refuted
        alike: ∫q is possible when Δq is (∫P q: when ∫O q is) or some rule for q has a
        possibly supported body and no attacker superior to it is applicable under U.
        """
        L, S, ni, team, prop = self._L, self._S, self._ni, self._team, self._prop
        status = s.status
        discarded = s.discarded
        minus_shortcut = s.minus_shortcut
        attack_closed = s.attack_closed
        conds_off, conds_data = self._conds_off, self._conds_data
        c_off, c_data = self._c_off, self._c_data
        dsup, supslot = self._dsup, self._supslot
        beat_off, beat_data = self._beat_off, self._beat_data
        att_off, pX, pS = self._att_off, self._pX, self._pS
        npairs = len(pX)
        founded = bytearray(S)
        supf = bytearray(S)  # some supporter with a possible body (and, no team: unbeaten)
        need = array("i", [0]) * S  # live attack pairs still without a possible beater
        needp = bytearray(npairs)
        fcnt = array("i", [0]) * ni  # positive body conditions not yet proved or possible
        body_ok = bytearray(ni)  # the body is possible
        uapp = bytearray(ni)  # applicable under U
        work: list[int] = []
        for i in range(ni):
            if discarded[i]:
                continue
            n = 0
            for c in conds_data[conds_off[i]:conds_off[i + 1]]:
                if not (c & 1) and status[c >> 1] != 1:
                    n += 1
            fcnt[i] = n
            if n == 0 and dsup[i] < 0:
                uapp[i] = 1
        if prop:
            s_off, s_data = self._s_off, self._s_data
            unsupported = s.unsupported
            fcntS = array("i", [0]) * ni  # positive support conditions not yet + or possible
            bodyS_ok = bytearray(ni)
            usup = bytearray(ni)  # supported under U
            for i in range(ni):
                if dsup[i] >= 0 or unsupported[i]:
                    continue
                n = 0
                for c in conds_data[conds_off[i]:conds_off[i + 1]]:
                    if not (c & 1) and status[(c >> 1) + 3] != 1:
                        n += 1
                fcntS[i] = n
                if n == 0:
                    usup[i] = 1
            # per supporter: the attackers superior to it that are applicable under U
            sig_off, sig_data = self._sig_off, self._sig_data
            sigcnt = array("i", [0]) * ni
            for p in range(npairs):
                if uapp[pS[p]]:
                    for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                        sigcnt[r] += 1
        active = usup if prop else uapp
        if team:
            for p in range(npairs):
                X = pX[p]
                if status[X] == 0 and active[pS[p]] and not attack_closed[p]:
                    needp[p] = 1
                    need[X] += 1
        else:  # per slot, the pairs active under U; per supporter, those of them it beats
            pb_off, pb_data, bc = self._pb_off, self._pb_data, self._bc
            sp_off, sp_data = self._sp_off, self._sp_data
            uact = array("i", [0]) * S
            uact_b = array("i", [0]) * ni
            for p in range(npairs):
                if active[pS[p]]:
                    uact[pX[p]] += 1
                    for t in pb_data[pb_off[p]:pb_off[p + 1]]:
                        uact_b[t] += 1

        def found(X: int) -> None:
            if status[X] == 0 and not founded[X]:
                founded[X] = 1
                work.append(X)

        def check(X: int) -> None:
            if supf[X] and need[X] == 0 and not minus_shortcut[X]:
                found(X)

        def support(i: int) -> None:  # no team: rule i has a possible body and is unbeaten
            X = supslot[i]
            if X >= 0:
                supf[X] = 1
                check(X)

        def possible(i: int) -> None:
            body_ok[i] = 1
            if dsup[i] >= 0:
                found(dsup[i])
                return
            if team:
                X = supslot[i]
                if X >= 0:
                    supf[X] = 1
                    check(X)
                for p in beat_data[beat_off[i]:beat_off[i + 1]]:
                    if needp[p]:
                        needp[p] = 0
                        Y = pX[p]
                        need[Y] -= 1
                        check(Y)
            elif supslot[i] >= 0 and uact[supslot[i]] == uact_b[i]:
                support(i)

        def inactive(i: int) -> None:  # attacker i no longer active under U (∂ layers)
            for p in range(att_off[i], att_off[i + 1]):
                if team:
                    if needp[p]:
                        needp[p] = 0
                        Y = pX[p]
                        need[Y] -= 1
                        check(Y)
                else:  # as in the loop's closed(): supporters by pairs beaten, most first
                    X = pX[p]
                    n = uact[X] - 1
                    uact[X] = n
                    for t in pb_data[pb_off[p]:pb_off[p + 1]]:
                        uact_b[t] -= 1
                    for k in range(sp_off[X], sp_off[X + 1]):
                        r = sp_data[k]
                        if bc[r] < n:
                            break
                        if uact_b[r] == n and body_ok[r]:
                            support(r)

        def inapplicable(i: int) -> None:  # attacker i no longer applicable under U
            if not prop:
                inactive(i)
                return
            for p in range(att_off[i], att_off[i + 1]):
                for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                    sigcnt[r] -= 1
                    if sigcnt[r] == 0 and bodyS_ok[r]:
                        found(supslot[r] + 3)

        for i in range(ni):
            if not discarded[i] and fcnt[i] == 0:
                possible(i)
            if prop and dsup[i] < 0 and not unsupported[i] and fcntS[i] == 0:
                bodyS_ok[i] = 1
                if supslot[i] >= 0 and sigcnt[i] == 0:
                    found(supslot[i] + 3)
        while work:
            X = work.pop()
            lay = X % L
            if lay == D:
                found(X + DF)
                if prop:
                    found(X + SD)
            elif lay == OB or lay == SO:
                found(X + 1)
            ev = 2 * X
            for i in c_data[c_off[ev]:c_off[ev + 1]]:
                if discarded[i]:
                    continue
                fcnt[i] -= 1
                if fcnt[i] == 0:
                    possible(i)
            for i in c_data[c_off[ev + 1]:c_off[ev + 2]]:  # ~[O]a, ~[P]a: no longer met under U
                if uapp[i]:
                    uapp[i] = 0
                    inapplicable(i)
            if prop:
                for i in s_data[s_off[ev]:s_off[ev + 1]]:
                    if unsupported[i]:
                        continue
                    fcntS[i] -= 1
                    if fcntS[i] == 0:
                        bodyS_ok[i] = 1
                        if supslot[i] >= 0 and sigcnt[i] == 0:
                            found(supslot[i] + 3)
                for i in s_data[s_off[ev + 1]:s_off[ev + 2]]:
                    if usup[i]:
                        usup[i] = 0
                        inactive(i)
        stv = _u8(status)
        new = np.nonzero((stv == 0) & (_u8(founded) == 0))[0].tolist()
        del stv
        return new

    # ------------------------------------------------------------------ results
    def keys(self) -> list[str]:
        """``conclusions.all_keys(theory)``, computed once."""
        return self._keyspace.keys()

    def _conclusions(self, s: State, unknown: list[GLit]) -> Conclusions:
        """A :class:`Conclusions` over the final slot states (the rest of the state is freed)."""
        result = _Final(self._keyspace, s.status, s.proved_by)
        del s
        extra = unknown_fact_tags(unknown) if unknown else {}
        return Conclusions(self.name, self.semantics, self.theory, LazyProved(result, extra),
                           LazyRules(result), explain)


class _Baseline:
    """Where every call starts: the state (prefix + first wave, not yet propagated), the
    slots decided before the first wave (final in every call), the slot events that matter
    from there on, and what making a literal a fact changes (per literal, built on first use,
    see :meth:`NativeEngine._patch`)."""

    __slots__ = ("state", "fixed", "dep", "patches")

    def __init__(self, state: State, fixed: bytearray, dep: bytearray) -> None:
        self.state, self.fixed, self.dep = state, fixed, dep
        self.patches: dict[int, tuple] = {}


class _Keys:
    """How one build of the engine names its slots: atoms, layers, rule labels (read by the
    results of every call on that build; an ``amend`` makes a new one, so older results stay
    right)."""

    __slots__ = ("atoms", "L", "nl", "dslots", "labels", "_aid", "_keys")

    def __init__(self, atoms: list[str], L: int, nl: int, dslots: np.ndarray,
                 labels: list[str]) -> None:
        self.atoms, self.L, self.nl, self.dslots, self.labels = atoms, L, nl, dslots, labels
        self._aid: dict[str, int] | None = None
        self._keys: list[str] | None = None

    def aid(self) -> dict[str, int]:
        """Atom text -> atom id (built on first use)."""
        if self._aid is None:
            self._aid = {a: i for i, a in enumerate(self.atoms)}
        return self._aid

    def keys(self) -> list[str]:
        """``conclusions.all_keys(theory)``, computed once."""
        if self._keys is None:
            plain = [x for a in self.atoms for x in (a, "~" + a)]
            self._keys = plain + ["[O]" + k for k in plain] + ["[P]" + k for k in plain]
        return self._keys

    def codes(self, status: np.ndarray) -> np.ndarray:
        """One code per key of :meth:`keys`: Δ*3+∂ for plain keys, 16+state for modal keys."""
        Dsl = self.dslots
        return np.concatenate([status[Dsl] * 3 + status[Dsl + DF], status[Dsl + OB] + 16,
                               status[Dsl + PE] + 16])

    def key_of(self, text: str) -> tuple[int, int, bool] | None:
        """``(literal id, layer, modal)`` of a key (``[O]~a``), or None for an unknown atom."""
        modal = text[:1] == "["
        layer = DF
        if modal:
            head = text[:3]
            if head == "[O]":
                layer = OB
            elif head == "[P]":
                layer = PE
            else:
                return None
            text = text[3:]
        neg = text[:1] == "~"
        a = self.aid().get(text[1:] if neg else text)
        return None if a is None else (2 * a + neg, layer, modal)


class _Final:
    """The final slot states of one call and the key space that names them (shared by the
    two lazy mappings of one :class:`Conclusions`)."""

    __slots__ = ("engine", "status", "proved_by")

    def __init__(self, keyspace: _Keys, status: bytearray, proved_by: array) -> None:
        self.engine, self.status, self.proved_by = keyspace, status, proved_by


class _LazyMapping(Mapping):
    """A read-only mapping answered from the engine's arrays; whole-mapping operations
    (iteration, ``len``, ``==``, ``repr``, pickling) go through the plain dict that
    :meth:`materialise` builds once."""

    __slots__ = ()

    @abstractmethod
    def materialise(self) -> dict[Any, Any]:
        """The plain dict, built on first use and then kept."""

    def __iter__(self) -> Iterator[Any]:
        return iter(self.materialise())

    # whole-mapping views straight from the dict: Mapping's own would look every key up again
    # (a parse per key: 2 M lookups in a paper-scale reproduction's analysis)
    def items(self) -> Any:
        return self.materialise().items()

    def keys(self) -> Any:
        return self.materialise().keys()

    def values(self) -> Any:
        return self.materialise().values()

    def __len__(self) -> int:
        return len(self.materialise())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, _LazyMapping):
            other = other.materialise()
        return self.materialise() == other

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.materialise()!r})"

    def __reduce__(self) -> tuple:
        return (dict, (self.materialise(),))  # pickles (and deep-copies) as the plain dict


class LazyProved(_LazyMapping):
    """``Conclusions.proved`` of the native engine: key -> tag set, read from the slot array.

    A lookup (``proved.get(k)``, ``tags()``, ``holds()``) costs one parse of the key; only
    iteration (``items()``, ``==``, JSON output) builds the text keys of every decided literal,
    once.  The mapping is read-only and holds the same entries as the dict it replaces: every
    key with at least one tag, plus facts over atoms the theory never mentions.
    """

    __slots__ = ("_r", "_extra", "_dict")

    def __init__(self, result: _Final, extra: dict[str, frozenset[str]]) -> None:
        self._r, self._extra = result, extra
        self._dict: dict[str, frozenset[str]] | None = None

    def _code(self, k: str) -> int:
        e = self._r.engine
        loc = e.key_of(k)
        if loc is None:
            return -1
        li, layer, modal = loc
        status, base = self._r.status, li * e.L
        return 16 + status[base + layer] if modal else status[base] * 3 + status[base + DF]

    def __getitem__(self, k: str) -> frozenset[str]:
        code = self._code(k)
        if code < 0:
            return self._extra[k]
        if not code & 15:
            raise KeyError(k)
        return _TAGS[code]

    def get(self, k: str, default: Any = None) -> Any:
        code = self._code(k)
        if code < 0:
            return self._extra.get(k, default)
        return _TAGS[code] if code & 15 else default

    def __contains__(self, k: object) -> bool:
        return isinstance(k, str) and self.get(k) is not None

    def materialise(self) -> dict[str, frozenset[str]]:
        """The plain dict (built on first use, then kept)."""
        if self._dict is None:
            e = self._r.engine
            codes = e.codes(_u8(self._r.status)).tolist()
            d = dict(compress(zip(e.keys(), map(_TAGS.__getitem__, codes), strict=True),
                              map(_DECIDED.__getitem__, codes)))
            d.update(self._extra)
            self._dict = d
        return self._dict



class LazyRules(_LazyMapping):
    """``Conclusions.rules`` of the native engine: ``(tag, key)`` -> label of the rule behind a
    positive conclusion, read from the prover array; iteration builds the dict once."""

    __slots__ = ("_r", "_dict")

    def __init__(self, result: _Final) -> None:
        self._r = result
        self._dict: dict[tuple[str, str], str] | None = None

    def _label(self, tk: tuple[str, str]) -> str | None:
        tag, k = tk
        e = self._r.engine
        loc = e.key_of(k)
        if loc is None:
            return None
        li, layer, modal = loc
        if tag == "+D" and not modal:
            layer = D
        elif tag != "+d":
            return None
        X = li * e.L + layer
        if self._r.status[X] != 1:
            return None
        r = self._r.proved_by[X]
        return e.labels[r] if r >= 0 else None

    def __getitem__(self, tk: tuple[str, str]) -> str:
        lab = self._label(tk)
        if lab is None:
            raise KeyError(tk)
        return lab

    def get(self, tk: tuple[str, str], default: Any = None) -> Any:
        lab = self._label(tk)
        return default if lab is None else lab

    def __contains__(self, tk: object) -> bool:
        return isinstance(tk, tuple) and len(tk) == 2 and self._label(tk) is not None

    def materialise(self) -> dict[tuple[str, str], str]:
        if self._dict is None:
            e = self._r.engine
            L, nl = e.L, e.nl
            status = _u8(self._r.status)
            byv = _i32(self._r.proved_by)
            pl = np.nonzero((status == 1) & (byv >= 0))[0]
            lay = pl % L
            pl = pl[lay <= PE]
            lay = lay[lay <= PE]
            kidx = (pl // L + nl * np.maximum(lay - 1, 0)).tolist()
            definite = (lay == D).tolist()
            keys, labels = e.keys(), e.labels
            self._dict = {("+D" if dd else "+d", keys[k]): labels[r]
                          for dd, k, r in zip(definite, kidx, byv[pl].tolist(), strict=True)}
        return self._dict



_TAGS = dict(_PLAIN_TAGS)
_TAGS.update({16 + k: v for k, v in _MODAL_TAGS.items()})
_DECIDED = {c: bool(c & 15) for c in _TAGS}

__all__ = ["LazyProved", "LazyRules", "NativeEngine", "State"]
