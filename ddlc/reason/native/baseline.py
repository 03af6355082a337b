"""Where every native reasoning call starts: the prefix and the baselines.

The *prefix* propagates what holds whatever the facts are.  A *baseline* adds the first wave
(the Δ slots of every literal decided from the theory's facts, the ∂ slots re-checked), not
yet propagated; a call copies it and corrects it for its own facts (:meth:`Baselines.make_facts`,
O(|facts|)).  A lawset that declares its inputs gets a baseline where every other literal's
first wave is already propagated; a call naming an undeclared literal takes the general one.
Such a baseline also seals the cascades of its own queued events where it can
(:meth:`Baselines.macros`): a call replays their recorded writes where their gates hold,
instead of running them (:meth:`Baselines.tail`, :func:`~ddlc.reason.native.fixpoint.run`).
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import compress
from operator import not_, or_

from ddlc.lang.theory import GLit
from ddlc.reason.native.fixpoint import run
from ddlc.reason.native.index import Index
from ddlc.reason.native.slots import (
    DF,
    mask,
    minus_masked,
    set_masked,
    unmask,
    where,
    where_zero,
    zero_mask,
)
from ddlc.reason.native.state import MACRO_ARRAYS, Baseline, Macro, State, fresh_state, write_runs

#: a queue up to which a baseline seals its events' cascades (Baselines.macros), and the size
#: of a closure up to which it does
_MACROS = 1 << 10
_SEAL = 32
#: the drop sets a baseline keeps a call's tail for (Baselines.tail)
_TAILS = 1 << 10
#: the positions in MACRO_ARRAYS of the per-slot, per-instance and per-pair arrays
_SLOT_ARRAYS, _INSTANCE_ARRAYS, _PAIR_ARRAYS = range(10), (10, 11, 12), (13, 14)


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
        empty = where_zero(s.unmet)
        applicable = s.applicable
        for i in empty:
            applicable[i] = 1
        stack.extend([EVB + 4 * i for i in empty])
        if ix.prop:
            dsup = ix.dsup
            sup_ok = [i for i in where_zero(s.unmet_support) if dsup[i] < 0]
            supported = s.supported
            for i in sup_ok:
                supported[i] = 1
            stack.extend([EVB + 4 * i + 2 for i in sup_ok])
        # -∂O (and then -∂P) for literals no O-rule (P-rule) concludes, in bulk
        status, live_supporters, minus_guard = s.status, s.live_supporters, s.minus_guard
        dep, L = ix.dep, ix.L
        nl = ix.nl
        ly = ix.layout
        for lo in (x for x in (ly.OB, ly.SO) if x >= 0):  # lo + 1: ∂P (∫P); none if left out
            om = zero_mask(live_supporters[lo::L])
            set_masked(status, lo, L, om, 2)
            set_masked(minus_guard, lo + 1, L, om, 1)
            pm = om & zero_mask(live_supporters[lo + 1::L])
            set_masked(status, lo + 1, L, pm, 2)
            for lay, m in ((lo, om), (lo + 1, pm)):
                e = 2 * lay + 1
                stack.extend(where(unmask(m & mask(dep[e::2 * L]), nl), e, 2 * L))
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
            closed = bytearray(b"\x01") * nl
            for x in ix.theory.inputs:
                a = aid[x]
                closed[2 * a:2 * a + 2] = b"\x00\x00"
            if 1 in closed and 0 in closed:
                pre = self.copy_start()
                self.first_wave_bulk(pre, facts, only=closed)
                run(ix, pre)
                dep = self.live_dep(pre)
                base = pre.copy()
                self.first_wave_bulk(base, facts, dep=dep)
                self.facts_name_no_rule(base, facts)
                self.baseline = Baseline(base, pre.status, dep, ix.narrow)
                for li in facts:  # a theory fact is +Δ in either baseline: naming it changes nothing
                    closed[li] = 0
                self.closed = closed
                bl = self.baseline
                bl.queue = self.macros(bl, closed)
                bl.sealed = any(m.__class__ is not int for m in bl.queue)
                self.baseline_all: Baseline | None = None
                return
        self.baseline = self.general()
        del self.start

    def macros(self, bl: Baseline, closed: bytearray) -> list[int | Macro]:  # noqa: C901
        """The queue of ``bl`` with each event whose cascade is sealed replaced by its macro.

        The fixpoint takes the queue last, in turn, each event's cascade run to its end before
        the next (LIFO).  Run from the baseline, a cascade reads the cells of some slots: those
        it writes, those of the rule instances it fires and those a new tag of it guards; and
        of some instances: those of its root's and its new tags' conditions.  It is *sealed*
        when no call's fact corrects such a slot and every writer of one is among them: the
        instances that support it or an attack pair on it (its *gates*) and the slots that
        guard it (or a slot decided in the baseline that no fact corrects).  Then, where every
        gate still has the baseline's flags (applicable, discarded) when the root is taken,
        and the baseline's ``unmet`` where the cascade may meet a condition of it, nothing has
        entered those cells (a gate's flags change before it writes anything, its counters
        only go down), and the cascade writes what it wrote from the baseline: the macro's
        writes, recorded here.  Otherwise the root event is pushed and runs as before.  Only
        under team defeat without ambiguity propagation, on a lawset's rows."""
        ix = self.ix
        base = bl.state
        queue: list[int | Macro] = list(base.stack)
        if not ix.team or ix.prop or ix.i_rows is None or not queue or len(queue) > _MACROS:
            return queue
        L, then, own, opp_extra, i_rows = ix.L, ix.layout.then, ix.layout.own, ix.opp_extra, ix.i_rows
        c_off, c_data, pX, pS = ix.c_off, ix.c_data, ix.pX, ix.pS
        corrected = bytearray(ix.S)  # the slots a call's facts correct
        for li in compress(range(ix.nl), map(not_, closed)):
            for off in own:
                corrected[li * L + off] = 1
            for m in (li ^ 1, *opp_extra.get(li, ())):
                corrected[m * L + DF] = 1
        writers: dict[int, list[int]] = {}  # per slot, the instances that write its cells
        for i, (Xd, X, beats, _) in enumerate(i_rows):
            for Y in (Xd, X, *(pX[p] for p in beats)):
                if Y >= 0:
                    writers.setdefault(Y, []).append(i)
        for p, Y in enumerate(pX):
            writers.setdefault(Y, []).append(pS[p])
        conds: list[list[int]] = [[] for _ in range(ix.ni)]  # per instance, its conditions
        for ev in compress(range(2 * ix.S), ix.dep):  # the events some condition reads
            for i in c_data[c_off[ev]:c_off[ev + 1]]:
                conds[i].append(ev)

        def guarded(X: int) -> tuple[int, ...]:  # the slots a new tag of X writes
            k, li = then[X % L], X // L
            if k == 2:
                return (X + 1,)
            if k == 1:
                return (X + DF, *(m * L + DF for m in (li ^ 1, *opp_extra.get(li, ()))))
            return ()

        def guards(X: int) -> tuple[int, ...]:  # the slots whose new tag writes X
            lay, li = X % L, X // L
            if lay == DF:
                return tuple(m * L for m in (li, li ^ 1, *opp_extra.get(li, ())))
            return (X - 1,) if lay and then[lay - 1] == 2 else ()

        def changed(a: object, b: object) -> list[int]:  # the positions where a and b differ
            ab, bb = bytes(a), bytes(b)  # type: ignore[call-overload]
            if ab == bb:
                return []
            bits = 8 * len(ab) // len(a)  # type: ignore[arg-type]
            x = int.from_bytes(ab, "little") ^ int.from_bytes(bb, "little")
            out, at = [], 0
            while x:  # the lowest item that differs, then the items above it
                k = ((x & -x).bit_length() - 1) // bits
                out.append(at + k)
                x >>= bits * (k + 1)
                at += k + 1
            return out

        arrays = [getattr(base, n) for n in MACRO_ARRAYS]
        status, applicable, discarded, unmet = base.status, base.applicable, base.discarded, base.unmet
        for pos, root in enumerate(base.stack):
            scratch = base.copy()
            scratch.stack = [root]
            run(ix, scratch, (), bl.dep)
            after = [getattr(scratch, n) for n in MACRO_ARRAYS]
            diff = [changed(a, b) for a, b in zip(after, arrays, strict=True)]
            decided = diff[0]
            fired = {*diff[11], *diff[12]}
            slots = dict.fromkeys((*(Y for k in _SLOT_ARRAYS for Y in diff[k]),
                                   *(pX[p] for k in _PAIR_ARRAYS for p in diff[k])))
            for i in fired:
                Xd, X, beats, atts = i_rows[i]
                slots.update(dict.fromkeys(Y for Y in (Xd, X, *(pX[p] for p in (*beats, *atts)))
                                           if Y >= 0))
            for Y in decided:
                slots.update(dict.fromkeys(guarded(Y)))
            own_insts = c_data[c_off[root & -2]:c_off[(root | 1) + 1]]  # those of its conditions
            insts = dict.fromkeys((*fired, *(i for k in _INSTANCE_ARRAYS for i in diff[k]),
                                   *own_insts,
                                   *(i for Y in decided for i in c_data[c_off[2 * Y]:c_off[2 * Y + 2]]),
                                   *(i for Y in slots for i in writers.get(Y, ()))))
            if len(slots) + len(insts) > _SEAL or any(
                    corrected[Y] or any(g not in slots and (corrected[g] or not status[g])
                                        for g in guards(Y)) for Y in slots):
                continue
            writes = write_runs(((k, Y) for k, d in enumerate(diff) for Y in d), after)
            # an instance decided in the baseline stays so; its flags alone tell whether one the
            # cascade can only refute fired (no condition met by the root or on those slots)
            counted = tuple((i, unmet[i], discarded[i]) for i in insts
                            if any(c == root or c >> 1 in slots for c in conds[i]))
            flagged = tuple(i for i in insts if not applicable[i] and not discarded[i]
                            and all(i != j for j, _, _ in counted))
            queue[pos] = (root, flagged, counted, writes)
            if {*flagged, *(i for i, _, _ in counted)} <= set(own_insts):  # no other gate: one
                bl.cells[root] = frozenset((*slots, *(ix.S + i for i in insts)))  # to group
        return queue

    def general(self) -> Baseline:
        """The baseline for any facts: the prefix plus the first wave with the theory's own
        facts, not yet propagated, and the slots the prefix decided (final in every call)."""
        base = self.copy_start()
        facts = set(self.ix.theory_facts)
        self.first_wave_bulk(base, facts)
        self.facts_name_no_rule(base, facts)
        return Baseline(base, self.start.status, self.ix.dep, self.ix.narrow)

    def facts_name_no_rule(self, s: State, facts: Iterable[int]) -> None:
        """A theory fact's own slots (Δ, ∂, ∫) name no rule, even where a rule proved them
        before the first wave (the prefix, or the literals propagated ahead of declared
        inputs): both baselines agree, as a call's own facts do."""
        L, own = self.ix.L, self.ix.layout.own
        for li in facts:
            for off in own:
                if s.status[li * L + off] == 1:
                    s.proved_by[li * L + off] = -1

    def live_dep(self, s: State) -> bytearray:
        """The slot events that can still change something from state ``s`` on: those of a
        body condition of a rule instance that ``s`` has not decided (applicable or
        discarded are final).  Dropping the others changes no state, and keeps the order of
        the rest.  (Ambiguity propagation also reads support conditions: no refinement.)"""
        if self.ix.prop:
            return self.ix.dep
        ix = self.ix
        off, data = ix.conds_off, ix.conds_data
        dep = bytearray(2 * ix.S)
        for i in compress(range(ix.ni), map(not_, map(or_, s.applicable, s.discarded))):
            for c in data[off[i]:off[i + 1]]:
                dep[c & -2] = dep[c | 1] = 1
        return dep

    def copy_start(self) -> State:
        s = self.start.copy()
        s.stack = []
        return s

    def start_state(self, facts: Iterable[GLit]) -> tuple[State, bytearray, list[GLit]]:
        """The state a call starts from: a copy of the baseline (prefix + first wave with the
        theory's own facts) with the call's facts made facts, the slot events that matter from
        there, and the facts over atoms the theory lacks.  Cost: O(|facts|)."""
        aid = self.aid  # atom text -> id: built at the first fact (10^6 atoms: 70 MB)
        unknown: list[GLit] = []
        ids: list[int] = []
        for f in facts:
            if aid is None:
                aid = self.aid = self.ix.keyspace.aid()
            a = aid.get(f.atom)
            if a is None:
                unknown.append(f)
            else:
                ids.append(2 * a + f.neg)
        s, dep = self.start_ids(ids)
        return s, dep, unknown

    def start_ids(self, ids: list[int]) -> tuple[State, bytearray]:
        """:meth:`start_state` for facts given as literal ids (all of the theory's atoms)."""
        bl = self.baseline
        plain = bl.plain
        new: list[int] = []
        for li in ids:
            if li not in plain:
                return self.start_any(ids)
            if li not in new:
                new.append(li)
        s = bl.state.copy()
        if new:
            self.make_facts(s, new, bl)
        else:
            self.worklist(s, bl, (), [])
        return s, bl.dep

    def start_any(self, ids: list[int]) -> tuple[State, bytearray]:
        """:meth:`start_ids` for any literals: those the declared inputs close take the general
        baseline, a fact of the baseline is left as it is, and a fact's own slots name no
        rule; a literal that needs none of this is noted plain (``Baseline.plain``)."""
        ix = self.ix
        bl = self.baseline
        L = ix.L
        closed = self.closed
        status = bl.state.status
        new: list[int] = []
        general = False
        for li in ids:
            if closed[li]:
                general = True
            if status[li * L] != 1 and li not in new:
                new.append(li)
        if general:
            # a fact the lawset's inputs do not declare: start from the general baseline
            if self.baseline_all is None:
                self.baseline_all = self.general()
            bl = self.baseline_all
            status = bl.state.status
            new = list(dict.fromkeys(li for li in ids if status[li * L] != 1))
        base = bl.state
        s = base.copy()
        if not new:
            self.worklist(s, bl, (), [])
        else:
            self.make_facts(s, new, bl)
        # a fact names no rule, even where the baseline had proved it by one: only a slot the
        # baseline names a rule for can (make_facts writes no rule)
        named, status, proved_by = bl.named, s.status, s.proved_by
        for li in ids:
            nm = named.get(li)
            if nm is None:
                nm = named[li] = self.named(bl, li)
            for Y in nm:
                if status[Y] == 1:
                    proved_by[Y] = -1
            if not (general or nm or closed[li] or base.status[li * L] == 1):
                bl.plain.add(li)
        return s, bl.dep

    def named(self, bl: Baseline, li: int) -> tuple[int, ...]:
        """The own slots (Δ, ∂, ∫) of literal ``li`` that ``bl`` says a rule proved (or would)."""
        L, proved_by = self.ix.L, bl.state.proved_by
        return tuple(li * L + off for off in self.ix.layout.own if proved_by[li * L + off] >= 0)

    def worklist(self, s: State, bl: Baseline, drops: tuple[int, ...], events: list[int]) -> list[int]:
        """Give ``s`` its worklist, the stack (returned): ``events`` above the queue of ``bl``
        less the positions ``drops``; a queue that holds a macro is the tail (taken last, in
        turn, see :func:`run`), any other the stack's bottom."""
        t = bl.tails.get(drops)
        tail = list(t) if t is not None else self.tail(bl, drops)
        if bl.sealed:
            s.tail = tail
            s.stack = events
            return events
        tail += events
        s.stack = tail
        return tail

    def tail(self, bl: Baseline, drops: tuple[int, ...]) -> list[int | Macro]:
        """The queue of ``bl`` without the positions ``drops``, a fresh list: a call's tail.
        Each run of consecutive macros whose gates are their roots' own instances, over
        pairwise disjoint cells (their slots and instances, ``Baseline.cells``), is one macro:
        its members' gates and writes, and its members in place of a root.  Where all its
        gates hold, each member's do at its turn (no other member writes a cell one reads);
        otherwise the members go back on the tail, to be taken one by one.  Kept per drop set
        where there is such a run."""
        if not bl.cells:
            if not drops:
                return list(bl.queue)
            keep = bytearray(b"\x01") * len(bl.queue)
            for k in drops:
                keep[k] = 0
            return list(compress(bl.queue, keep))
        tails = bl.tails
        if len(tails) >= _TAILS:
            tails.clear()
        out: list[int | Macro] = []
        group: list[Macro] = []
        seen: set[int] = set()

        def close() -> None:
            if len(group) > 1:
                out.append((tuple(group), *(sum((m[k] for m in group), ()) for k in (1, 2, 3))))
            else:
                out.extend(group)
            group.clear()
            seen.clear()

        gone = set(drops)
        for j, m in enumerate(bl.queue):
            if j in gone:
                continue
            if m.__class__ is int:
                close()
                out.append(m)
                continue
            cells = bl.cells.get(m[0])  # type: ignore[arg-type]
            if cells is None or not seen.isdisjoint(cells):
                close()
            if cells is None:
                out.append(m)
                continue
            group.append(m)  # type: ignore[arg-type]
            seen.update(cells)
        close()
        tails[drops] = out
        return list(out)

    def make_facts(self, s: State, new: list[int], bl: Baseline) -> None:
        """Correct the baseline's first wave for literals that are facts in this call.  Where
        no two of them touch a slot of the same atom, each one's correction is the one it
        makes alone: its slot writes and events, kept from the first such call
        (``Baseline.effects``) and replayed."""
        effects = bl.effects
        atoms: list[int] = []
        effs = []
        for li in new:
            e = effects.get(li)
            if e is None:
                self.correct(s, new, bl)
                return
            atoms += e[0]
            effs.append(e)
        if len(atoms) > 1 and len(set(atoms)) < len(atoms):
            self.correct(s, new, bl)
            return
        arrs = (s.status, s.minus_guard, s.plus_shortcut, s.minus_shortcut, s.plus_guards_open,
                s.proved_by)
        drops: tuple[int, ...] = ()
        events: list[int] = []
        tail: list[int] = []
        for _, runs, ev, drop, evs in effs:
            for k, Y, v in runs:
                arrs[k][Y] = v
            drops += drop
            events += ev
            tail += evs
        events += tail
        self.worklist(s, bl, drops, events)

    def correct(self, s: State, new: list[int], bl: Baseline) -> None:
        """:meth:`make_facts` step by step (and, where the facts touch distinct atoms, each
        one's correction kept for the next call)."""
        base, patches = bl.state, bl.patches
        status = s.status
        plus_shortcut = s.plus_shortcut
        minus_shortcut = s.minus_shortcut
        minus_guard = s.minus_guard
        plus_guards_open = s.plus_guards_open
        # 1-2. the ∂ (∫) slots whose guards change lose their baseline decision; undo "not a
        # fact" and apply "fact"
        pts = []
        events: list[int] = []
        drops: list[int] = []  # the positions of the baseline's events dropped
        for li in new:
            pt = patches.get(li)
            if pt is None:
                pt = patches[li] = self.patch(bl, li)
            pts.append(pt)
            reset, unguard, reopen, shortcut, X, ev, opps, _, drop, _ = pt
            for Y in reset:  # decided by the first wave: undone
                status[Y] = 0
            for Y in unguard:
                minus_guard[Y] = 0
            for Y in reopen:  # was -Δ: the opponents' +guards reopened
                plus_guards_open[Y] += 1
            drops += drop  # the events of the slots undone
            for Y in shortcut:
                plus_shortcut[Y] = 1
            status[X] = 1
            for Y in opps:
                minus_shortcut[Y] = 1
            if ev >= 0:
                events.append(ev)
        # 3. the baseline's queue without what was undone (the tail, below the stack)
        stack = self.worklist(s, bl, tuple(sorted(set(drops))), events)
        # 4. re-decide the affected slots as the first wave does.  Here that reduces to the
        # shortcuts: a fact's own ∂ (∫) slot has its +shortcut; an opposed ∂ slot has its
        # -shortcut, and its +guard is open (the fact is an opponent not -Δ).  A slot listed
        # twice is decided at its first visit or stays undecided at both.
        dep = bl.dep
        proved_by = s.proved_by
        aff0, ends = len(stack), []  # where the affected slots' events start; each fact's end
        for pt in pts:
            for Y in pt[7]:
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
            ends.append(len(stack))
        atoms = [a for pt in pts for a in pt[9]]
        if len(set(atoms)) == len(atoms):  # distinct atoms: each correction is its fact's alone
            arrs = (status, minus_guard, plus_shortcut, minus_shortcut, plus_guards_open, proved_by)
            olds = (base.status, base.minus_guard, base.plus_shortcut, base.minus_shortcut,
                    base.plus_guards_open, base.proved_by)
            for j, (li, pt) in enumerate(zip(new, pts, strict=True)):
                touched = dict.fromkeys((*pt[0], *pt[1], *pt[2], *pt[3], pt[4], *pt[6], *pt[7]))
                runs = write_runs(((k, Y) for k in range(6) for Y in touched
                                   if arrs[k][Y] != olds[k][Y]), arrs)
                evs = tuple(stack[ends[j - 1] if j else aff0:ends[j]])
                bl.effects[li] = (pt[9], runs, (pt[5],) if pt[5] >= 0 else (), pt[8], evs)

    def patch(self, bl: Baseline, li: int) -> tuple:
        """What making literal ``li`` a fact changes in ``base`` (see :meth:`make_facts`):
        the ∂ (∫) slots the first wave decided, to re-decide; the guards to clear; the
        opponents' +guards to reopen (when it was -Δ); the shortcuts to set; its Δ slot and
        event; the ∂ slots it opposes; every ∂ (∫) slot it affects; the positions in the
        baseline's queue of the events of the slots it undoes (to drop); and the atoms of the
        slots it touches."""
        L, own = self.ix.L, self.ix.layout.own
        X = li * L
        opps = tuple(m * L + DF for m in (li ^ 1, *self.ix.opp_extra.get(li, ())))
        aff = (*(X + lay for lay in own[1:]), *opps)
        status, fixed = bl.state.status, bl.fixed
        reset = tuple(Y for Y in dict.fromkeys(aff) if status[Y] and not fixed[Y])
        was_minus = status[X] == 2  # was -Δ: undo its guard effects
        shortcut = tuple(X + lay for lay in own)
        unguard = shortcut if was_minus else (X,)
        reopen = opps if was_minus else ()
        ev = 2 * X if bl.dep[2 * X] else -1
        undone = {*reset, X} if was_minus else set(reset)
        drop = tuple(k for k, e in enumerate(bl.state.stack) if e >> 1 in undone)
        atoms = tuple({Y // L >> 1: 0 for Y in (*unguard, *reopen, *aff)})
        return reset, unguard, reopen, shortcut, X, ev, opps, aff, drop, atoms

    def first_wave_bulk(self, s: State, isfact: set[int], only: bytearray | None = None,
                         dep: bytearray | None = None) -> None:
        """Decide Δ of every literal (of the literals ``only`` marks) from ``isfact`` and
        re-check every ∂ (∫) slot, in bulk; queue the events ``dep`` keeps.

        Per layer the slots of all literals are one strided slice (``status[DF::L]``); a set
        of literals is a bit mask, one byte per literal (0 or 1), combined as integers."""
        ix = self.ix
        L, prop, nl = ix.L, ix.prop, ix.nl
        SD = ix.layout.SD
        status, plus_shortcut, minus_shortcut = s.status, s.plus_shortcut, s.minus_shortcut
        minus_guard, proved_by = s.minus_guard, s.proved_by
        dep = ix.dep if dep is None else dep
        stack = s.stack
        fact = bytearray(nl)
        for li in isfact:
            fact[li] = 1
        nonfact = mask(fact) ^ ((1 << 8 * nl) - 1) // 255  # one bit per byte: the complement
        if only is not None:
            fact = unmask(mask(fact) & mask(only), nl)
            nonfact &= mask(only)
        undec = zero_mask(status[0::L])
        P = [X for X in where(fact, 0, L) if status[X] == 0]
        M = nonfact & undec & zero_mask(s.live_supporters[0::L])
        for X in where(fact, 0, L):
            plus_shortcut[X] = 1
        set_masked(minus_guard, 0, L, nonfact, 1)
        for X in P:
            status[X] = 1
        set_masked(status, 0, L, M, 2)
        stack.extend([2 * X for X in P if dep[2 * X]])
        stack.extend(where(unmask(M & mask(dep[1::2 * L]), nl), 1, 2 * L))
        for X in P:
            plus_shortcut[X + DF] = 1
            minus_shortcut[((X // L) ^ 1) * L + DF] = 1
        set_masked(minus_guard, DF, L, M, 1)
        if M:  # the opponent's +guard: one open guard fewer (literal ids 2a, 2a + 1 swap)
            mb = unmask(M, nl)
            sw = bytearray(nl)
            sw[0::2], sw[1::2] = mb[1::2], mb[0::2]
            minus_masked(s.plus_guards_open, DF, L, sw)
            mset = where(mb)
        else:
            mb, mset = b"", []
        if ix.opp_extra:
            newp, newm = {X // L for X in P}, set(mset)
            for li, ex in ix.opp_extra.items():
                for m in ex:
                    if li in newp:
                        minus_shortcut[m * L + DF] = 1
                    if li in newm:
                        s.plus_guards_open[m * L + DF] -= 1
        if prop:
            for X in P:
                plus_shortcut[X + SD] = 1
            set_masked(minus_guard, SD, L, M, 1)
        for lay in ix.layout.own[1:]:  # ∂ (and ∫)
            u = zero_mask(status[lay::L])
            ps = mask(plus_shortcut[lay::L])
            ok = ps | (zero_mask(s.plus_guards_open[lay::L]) & mask(s.supporter_applicable[lay::L])
                       & zero_mask(s.open_attacks[lay::L]))
            pl = u & ok
            set_masked(status, lay, L, pl, 1)
            for X in where(unmask(u & ps, nl), lay, L):
                proved_by[X] = -1  # proved by a fact: no rule
            mi = u & ~ok & mask(minus_guard[lay::L]) & (
                mask(minus_shortcut[lay::L]) | zero_mask(s.live_supporters[lay::L])
                | mask(s.attacker_won[lay::L]))
            set_masked(status, lay, L, mi, 2)
            stack.extend(where(unmask(pl & mask(dep[2 * lay::2 * L]), nl), 2 * lay, 2 * L))
            stack.extend(where(unmask(mi & mask(dep[2 * lay + 1::2 * L]), nl), 2 * lay + 1, 2 * L))
