"""Where every native reasoning call starts: the prefix and the baselines.

The *prefix* propagates what holds whatever the facts are.  A *baseline* adds the first wave
(the Δ slots of every literal decided from the theory's facts, the ∂ slots re-checked), not
yet propagated; a call copies it and corrects it for its own facts (:meth:`Baselines.make_facts`,
O(|facts|)).  A lawset that declares its inputs gets a baseline where every other literal's
first wave is already propagated; a call naming an undeclared literal takes the general one.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ddlc.lang.theory import GLit
from ddlc.reason.native.fixpoint import run
from ddlc.reason.native.index import Index
from ddlc.reason.native.slots import DF, OB, SD, SO, i32, u8
from ddlc.reason.native.state import Baseline, State, fresh_state


class Baselines:
    """The prefix state and the baselines of one index (see the module docstring)."""

    def __init__(self, ix: Index) -> None:
        self.ix = ix
        self.aid: dict[str, int] | None = None  # the keyspace's, once a call needs it
        self.baseline_all: Baseline | None = None
        self.prefix()

    def prefix(self) -> None:
        """Propagate everything that holds whatever the facts are; every call starts here."""
        ix = self.ix
        s = fresh_state(ix)
        for name in ("nlive0", "gplus0", "gminus0", "open0", "cnt0", "livebeat0",
                     "scnt0", "open_pairs0", "cntS0"):  # start values: copied, not needed again
            ix.__dict__.pop(name, None)
        stack = s.stack
        EVB = 2 * ix.S
        empty = np.nonzero(i32(s.unmet) == 0)[0]
        u8(s.applicable)[empty] = 1
        stack.extend((EVB + 4 * empty).tolist())
        if ix.prop:
            sup_ok = np.nonzero((i32(s.unmet_support) == 0) & (np.frombuffer(ix.dsup, np.int32) < 0))[0]
            u8(s.supported)[sup_ok] = 1
            stack.extend((EVB + 4 * sup_ok + 2).tolist())
        # -∂O (and then -∂P) for literals no O-rule (P-rule) concludes, in bulk
        status = u8(s.status)
        live_supporters = i32(s.live_supporters)
        minus_guard = u8(s.minus_guard)
        dep = u8(ix.dep)
        lits = ix.dslots
        for lo in (OB, SO) if ix.prop else (OB,):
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
        run(ix, s)
        self.start = s
        facts = set(ix.theory_facts)
        nl = ix.nl
        self.closed = bytearray(nl)  # literals a call cannot make facts (none by default)
        if ix.theory.inputs:
            # A lawset that declares its inputs: the other literals are facts only as the
            # theory says (a call naming one takes the general baseline below instead), so
            # their first wave is propagated here, once, instead of in every call.
            aid = self.aid = ix.keyspace.aid()
            closed = np.ones(nl, dtype=bool)
            for x in ix.theory.inputs:
                a = aid[x]
                closed[2 * a:2 * a + 2] = False
            if closed.any() and not closed.all():
                pre = self.copy_start()
                self.first_wave_bulk(pre, facts, only=closed)
                run(ix, pre)
                dep = self.live_dep(pre)
                base = pre.copy()
                self.first_wave_bulk(base, facts, dep=dep)
                self.baseline = Baseline(base, pre.status, dep)
                if facts:  # a theory fact is +Δ in either baseline: naming it changes nothing
                    closed[np.fromiter(facts, dtype=np.int64)] = False
                self.closed = bytearray(closed.astype(np.uint8).tobytes())
                self.baseline_all: Baseline | None = None
                return
        self.baseline = self.general()
        del self.start

    def general(self) -> Baseline:
        """The baseline for any facts: the prefix plus the first wave with the theory's own
        facts, not yet propagated, and the slots the prefix decided (final in every call)."""
        base = self.copy_start()
        self.first_wave_bulk(base, set(self.ix.theory_facts))
        return Baseline(base, self.start.status, self.ix.dep)

    def live_dep(self, s: State) -> bytearray:
        """The slot events that can still change something from state ``s`` on: those of a
        body condition of a rule instance that ``s`` has not decided (applicable or
        discarded are final).  Dropping the others changes no state, and keeps the order of
        the rest.  (Ambiguity propagation also reads support conditions: no refinement.)"""
        if self.ix.prop:
            return self.ix.dep
        c_off = np.frombuffer(self.ix.c_off, dtype=np.int32)
        owner = np.frombuffer(self.ix.c_data, dtype=np.int32)
        decided = (u8(s.applicable) | u8(s.discarded)).astype(bool)
        ev = np.repeat(np.arange(len(c_off) - 1, dtype=np.int64), np.diff(c_off))
        live = np.bincount(ev[~decided[owner]], minlength=2 * self.ix.S).reshape(-1, 2).sum(1) > 0
        return bytearray(np.repeat(live, 2).astype(np.uint8).tobytes())

    def copy_start(self) -> State:
        s = self.start.copy()
        s.stack = []
        return s

    def start_state(self, facts: Iterable[GLit]) -> tuple[State, bytearray, list[GLit]]:
        """The state a call starts from: a copy of the baseline (prefix + first wave with the
        theory's own facts) with the call's facts made facts, the slot events that matter from
        there, and the facts over atoms the theory lacks.  Cost: O(|facts|)."""
        ix = self.ix
        bl = self.baseline
        base = bl.state
        aid = self.aid
        if aid is None:
            aid = self.aid = ix.keyspace.aid()
        L = ix.L
        status = base.status
        closed = self.closed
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
            if self.baseline_all is None:
                self.baseline_all = self.general()
            bl = self.baseline_all
            base = bl.state
            status = base.status
            new = list(dict.fromkeys(li for li in ids if status[li * L] != 1))
        s = base.copy()
        if not new:
            s.stack = list(base.stack)
        else:
            self.make_facts(s, new, bl)
        own = (0, DF, SD) if ix.prop else (0, DF)
        for li in ids:  # a fact names no rule, even where the baseline had proved it by one
            for off in own:
                if s.status[li * L + off] == 1:
                    s.proved_by[li * L + off] = -1
        return s, bl.dep, unknown

    def make_facts(self, s: State, new: list[int], bl: Baseline) -> None:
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
                pt = patches[li] = self.patch(bl, li)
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

    def patch(self, bl: Baseline, li: int) -> tuple:
        """What making literal ``li`` a fact changes in ``base`` (see :meth:`_make_facts`):
        the ∂ (∫) slots the first wave decided, to re-decide; the guards to clear; the
        opponents' +guards to reopen (when it was -Δ); the shortcuts to set; its Δ slot and
        event; the ∂ slots it opposes; and every ∂ (∫) slot it affects."""
        L, prop = self.ix.L, self.ix.prop
        X = li * L
        opps = tuple(m * L + DF for m in (li ^ 1, *self.ix.opp_extra.get(li, ())))
        aff = (X + DF, X + SD, *opps) if prop else (X + DF, *opps)
        status, fixed = bl.state.status, bl.fixed
        reset = tuple(Y for Y in dict.fromkeys(aff) if status[Y] and not fixed[Y])
        was_minus = status[X] == 2  # was -Δ: undo its guard effects
        unguard = ((X, X + DF, X + SD) if prop else (X, X + DF)) if was_minus else (X,)
        reopen = opps if was_minus else ()
        shortcut = (X, X + DF, X + SD) if prop else (X, X + DF)
        ev = 2 * X if bl.dep[2 * X] else -1
        return reset, unguard, reopen, shortcut, X, ev, opps, aff

    def first_wave_bulk(self, s: State, isfact: set[int], only: np.ndarray | None = None,
                         dep: bytearray | None = None) -> None:
        """Decide Δ of every literal (of the literals in the mask ``only``) from ``isfact`` and
        re-check every ∂ (∫) slot (vectorised); queue the events ``dep`` keeps."""
        L, prop, nl = self.ix.L, self.ix.prop, self.ix.nl
        status, plus_shortcut, minus_shortcut = u8(s.status), u8(s.plus_shortcut), u8(s.minus_shortcut)
        minus_guard = u8(s.minus_guard)
        supporter_applicable = u8(s.supporter_applicable)
        attacker_won = u8(s.attacker_won)
        live_supporters = i32(s.live_supporters)
        open_attacks = i32(s.open_attacks)
        plus_guards_open = i32(s.plus_guards_open)
        dep = u8(self.ix.dep if dep is None else dep)
        stack = s.stack
        Dsl = self.ix.dslots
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
        if self.ix.opp_extra:
            newp, newm = set(lp.tolist()), set(lm.tolist())
            for li, ex in self.ix.opp_extra.items():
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
            i32(s.proved_by)[c[plus_shortcut[c] == 1]] = -1  # proved by a fact: no rule
            c = c[~ok]
            mi = c[(minus_guard[c] == 1) & ((minus_shortcut[c] == 1) | (live_supporters[c] == 0)
                                            | (attacker_won[c] == 1))]
            status[mi] = 2
            ev = np.concatenate([2 * pl, 2 * mi + 1])
            stack.extend(ev[dep[ev] == 1].tolist())
