"""The native engine's index: a ground theory compiled into flat integer arrays.

Built once per theory (an ``amend`` builds a new one).  Rule instances (one per rule, per
index of an ``[O]`` chain, two for a strict rule), their body conditions ``(slot, wanted
sign)`` in CSR form both ways, the attack pairs ``(slot, attacker)``, the beaters of each pair,
the support conditions under ambiguity propagation, and without team defeat the structures
that keep it linear (per pair its beaters, per supporter the number of pairs it beats, per
slot its supporters ordered by that number).  Start values of the state (``*0``) are read once
by :func:`ddlc.reason.native.state.fresh_state` and dropped after the prefix.
"""

from __future__ import annotations

from array import array

import numpy as np

from ddlc.lang.theory import GBody, GLit, Kind, Theory
from ddlc.reason.conclusions import Semantics
from ddlc.reason.native.slots import DF, OB, PE, SD, SO, SP, D, arr, group, np64
from ddlc.reason.native.views import Keys


class Index:
    """The compiled theory (see the module docstring); its fields are read by the fixpoint,
    the unfounded-set pass and the baselines."""

    def __init__(self, theory: Theory, semantics: Semantics) -> None:  # noqa: C901
        self.theory = theory
        sem = semantics
        prop = sem.ambiguity == "propagation"
        team = sem.team_defeat
        L = 7 if prop else 4
        self.L, self.prop, self.team = L, prop, team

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
        self.opp_extra = extra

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
        rule_insts: dict[str, list[int]] = {}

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
        self.atoms = atoms
        nl = 2 * len(atoms)
        S = nl * L
        self.nl, self.S = nl, S
        ni = len(inst_rule)
        self.ni = ni
        self.inst_rule = inst_rule
        self.dsup = dsup
        self.supslot = supslot
        np_ccount = np64(ccount)
        np_acount = np64(acount)
        att_off = np.zeros(ni + 1, dtype=np.int64)
        np.cumsum(np_acount, out=att_off[1:])
        b_off = np.zeros(ni + 1, dtype=np.int64)
        np.cumsum(np64(bcount), out=b_off[1:])
        self.att_off = arr(att_off)
        pX = np64(aflat)
        pS = np.repeat(np.arange(ni, dtype=np.int64), np_acount)
        npairs = len(pX)
        self.pX, self.pS = arr(pX), arr(pS)

        # superiority over instances -> beaters of attack pairs
        beat_t: list[int] = []
        beat_p: list[int] = []
        sig_p: list[int] = []
        sig_r: list[int] = []
        pXl = self.pX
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
        self.beat_off, self.beat_data = group(np.array(beat_t), np.array(beat_p), ni)
        self.livebeat0 = arr(np.bincount(np.array(beat_p, dtype=np.int64), minlength=npairs))
        if prop:
            self.sig_off, self.sig_data = group(np.array(sig_p), np.array(sig_r), npairs)
            self.cntS0 = arr(np.bincount(np.array(sig_r, dtype=np.int64), minlength=ni))

        # supporters per slot
        np_dsup = np64(dsup)
        np_sup = np64(supslot)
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
            self.pb_off, self.pb_data = group(bp, bt, npairs)
            bc = np.bincount(bt, minlength=ni)
            self.bc = arr(bc)
            rs = np.nonzero(np_sup >= 0)[0]
            rs = rs[np.lexsort((rs, -bc[rs], np_sup[rs]))]
            self.sp_off, self.sp_data = group(np_sup[rs], rs, S)
            self.beats = set((bt * npairs + bp).tolist())
            self.open_pairs0 = arr(np.bincount(pX, minlength=S))

        # conditions -> instances
        np_cflat = np64(cflat)
        owner = np.repeat(np.arange(ni, dtype=np.int64), np_ccount)
        self.c_off, self.c_data = group(np_cflat, owner, 2 * S)
        c_off = np.zeros(ni + 1, dtype=np.int64)
        np.cumsum(np_ccount, out=c_off[1:])
        self.conds_off, self.conds_data = arr(c_off), arr(np_cflat)
        self.cnt0 = arr(np_ccount)
        refs = np.bincount(np_cflat, minlength=2 * S)
        if prop:
            # support conditions (only ∂ instances): plain/modal wanted + -> its ∫ slot
            keep = np_dsup[owner] < 0
            sc = np_cflat[keep]
            slot = sc >> 1
            lay = slot % L
            up = ((sc & 1) == 0) & ((lay == DF) | (lay == OB) | (lay == PE))
            sc = np.where(up, (slot + 3) * 2, sc)
            self.s_off, self.s_data = group(sc, owner[keep], 2 * S)
            unmet_support = np.bincount(owner[keep], minlength=ni)
            unmet_support[np_dsup >= 0] = 0
            self.scnt0 = arr(unmet_support)
            refs = refs + np.bincount(sc, minlength=2 * S)
        else:
            self.scnt0 = array("i")
        # an event matters to the loop only if some condition mentions its slot
        pair_refs = refs.reshape(-1, 2)
        dep = (pair_refs[:, 0] + pair_refs[:, 1]) > 0
        self.dep = bytearray(np.repeat(dep, 2).astype(np.uint8).tobytes())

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
        self.nlive0 = arr(live_supporters)
        self.gplus0 = arr(plus_guards_open)
        self.gminus0 = bytearray(minus_guard.tobytes())
        self.open0 = arr(open0)
        self.dslots = lits
        # the ∂ (and ∫) slots the first wave re-checks, and the first wave's plain loop
        self.theory_facts = [lid(f) for f in theory.facts]
        self.labels = [theory.rules[ri].label for ri in inst_rule]
        # what results read, fixed for this build (an amend builds a new one)
        self.keyspace = Keys(atoms, L, nl, self.dslots, self.labels)
