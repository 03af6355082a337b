"""The native engine's fixpoint: one worklist loop over integer events, for every option.

Events: ``2 * slot + minus`` (a slot got ``+`` / ``-``) and, from ``EVB = 2 * S`` on,
``EVB + 4 * instance + kind`` with kind 0 applicable, 1 discarded, 2 supported, 3 unsupported
(the last two under ambiguity propagation).  The options select data and a branch per event,
not another copy of the loop: under team defeat the attack pairs close and their attackers
win through the pair counters; without it through the linear structures of the index
(``closed`` and ``activate``); under ambiguity propagation the attacker side of an instance
moves from its applicable/discarded events to its supported/unsupported ones, and the support
slots ∫ follow their own conditions (``s_off``/``s_data``).  No recursion: a chain of 10^6
rules is fine (functions only nest as deep as one slot's consequences).  Once the stack is
empty the state's tail (a baseline's queue) is taken in turn: an event is pushed and run, a
sealed cascade's writes replayed where its gates hold (``Baselines.macros``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ddlc.reason.native.slots import DF
from ddlc.reason.native.state import State

if TYPE_CHECKING:
    from ddlc.reason.native.index import Index


def run(ix: Index, s: State, refute: list[int] = (), dep: bytearray | None = None) -> None:  # noqa: C901
    """Run the worklist of ``s`` to its fixpoint; ``refute``: slots to give ``-`` first
    (unfounded); ``dep``: the slot events that can still change something (default: every
    event some body condition mentions)."""
    if dep is None:
        dep = ix.dep
    L, prop, team = ix.L, ix.prop, ix.team
    SD, sup = ix.layout.SD, ix.layout.sup  # -1: left out
    EVB = 2 * ix.S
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
    c_off, c_data, c_rows = ix.c_off, ix.c_data, ix.c_rows
    dsup, supslot = ix.dsup, ix.supslot
    beat_off, beat_data, i_rows = ix.beat_off, ix.beat_data, ix.i_rows
    att_off, pX, pS = ix.att_off, ix.pX, ix.pS
    opp_extra = ix.opp_extra
    active = applicable  # an attacker in play: applicable, or supported under propagation
    if prop:
        unmet_support, supported, unsupported = s.unmet_support, s.supported, s.unsupported
        open_support_attacks, support_defeated = s.open_support_attacks, s.support_defeated
        s_off, s_data = ix.s_off, ix.s_data
        sig_off, sig_data = ix.sig_off, ix.sig_data
        active = supported
    if not team:
        open_pairs, open_beaten, defeated = s.open_pairs, s.open_beaten, s.defeated

    support = prop  # read by derived (its own name: the loop's `prop` stays a plain local)

    then = ix.layout.then  # per layer: what a new tag guards (see Layout.then)

    def derived(X: int, minus: int) -> None:
        """Effects of a new tag on the slots guarded by it (Δ -> ∂/∫, O -> P)."""
        ev = 2 * X + minus
        if dep[ev]:
            push(ev)
        k = then[X % L]
        if not k:
            return
        if k == 2:
            Y = X + 1  # ∂P / ∫P of the same literal
            if not minus:
                plus_shortcut[Y] = 1
                if proved_by[Y] < 0:
                    proved_by[Y] = proved_by[X]
                if status[Y] == 0:  # try_plus(Y) (its shortcut holds) and derived(Y, 0), inlined
                    status[Y] = 1
                    if dep[2 * Y]:
                        push(2 * Y)
            else:
                minus_guard[Y] = 1  # try_minus(Y) and derived(Y, 1), inlined: Y guards nothing
                if status[Y] == 0 and (minus_shortcut[Y] or live_supporters[Y] == 0 or attacker_won[Y]):
                    status[Y] = 2
                    if dep[2 * Y + 1]:
                        push(2 * Y + 1)
            return
        li = X // L  # Δ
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
            if support:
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
            if support:
                minus_guard[X + SD] = 1
                try_minus(X + SD)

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

    if prop or not team:  # the helpers of the other options (see _option_helpers)
        set_sup, kill, activate, closed, killS, decS, close, attacker_wins = _option_helpers(
            ix, s, try_plus, try_minus, derived)

    for X in refute:
        if status[X] == 0:
            status[X] = 2
            derived(X, 1)

    pop = stack.pop
    tail = s.tail
    arrs = None  # the arrays a macro writes (MACRO_ARRAYS), once one does
    while True:
        while stack:
            ev = pop()
            if ev < EVB:
                # body conditions satisfied by ev, and refuted by it (condition ev ^ 1)
                if c_rows is not None:
                    met, refuted = c_rows[ev]
                else:
                    a, b = c_off[ev], c_off[ev + 1]
                    met = c_data[a:b] if a != b else ()
                    a, b = c_off[ev ^ 1], c_off[(ev ^ 1) + 1]
                    refuted = c_data[a:b] if a != b else ()
                for i in met:
                    unmet[i] -= 1
                    if unmet[i] == 0 and not discarded[i]:
                        applicable[i] = 1
                        push(EVB + 4 * i)
                for i in refuted:
                    if not discarded[i] and not applicable[i]:
                        discarded[i] = 1
                        push(EVB + 4 * i + 1)
                if prop:  # support conditions
                    e2 = ev ^ 1
                    for i in s_data[s_off[ev]:s_off[ev + 1]]:
                        unmet_support[i] -= 1
                        if unmet_support[i] == 0 and not unsupported[i]:
                            supported[i] = 1
                            push(EVB + 4 * i + 2)
                    for i in s_data[s_off[e2]:s_off[e2 + 1]]:
                        if not unsupported[i] and not supported[i]:
                            unsupported[i] = 1
                            push(EVB + 4 * i + 3)
                continue
            k = ev - EVB
            i = k >> 2
            # instance i: its Δ slot (strict) or -1, its supported slot or -1, the pairs it beats
            # and its own attack pairs
            if i_rows is not None:
                Xd, X, beats, atts = i_rows[i]
            else:
                Xd, X = dsup[i], supslot[i]
                a, b = beat_off[i], beat_off[i + 1]
                beats = beat_data[a:b] if a != b else ()
                atts = range(att_off[i], att_off[i + 1])
            if prop and k & 2:  # supported / unsupported (ambiguity propagation): attacker i in / out
                if not k & 1:
                    if X >= 0 and open_support_attacks[i] == 0 and not support_defeated[i]:
                        set_sup(X + sup, i)
                    for p in atts:
                        if team:
                            if live_beaters[p] == 0:
                                attacker_wins(p)
                        else:
                            activate(p)
                    continue
                if X >= 0:
                    killS(i)
                for p in atts:
                    if team:
                        close(p)
                    else:
                        closed(p)
                continue
            if not k & 1:  # applicable
                if Xd >= 0:  # a strict rule's Δ instance
                    if status[Xd] == 0:
                        status[Xd] = 1
                        proved_by[Xd] = i
                        derived(Xd, 0)
                    continue
                if team:
                    if X >= 0 and not status[X]:  # set_sup + try_plus, inlined
                        if not supporter_applicable[X]:
                            supporter_applicable[X] = 1
                            proved_by[X] = i
                        if plus_shortcut[X] or (plus_guards_open[X] == 0 and open_attacks[X] == 0):
                            status[X] = 1  # derived(X, 0), inlined (see the discarded side)
                            if dep[2 * X]:
                                push(2 * X)
                            if then[X % L]:
                                Y = X + 1
                                plus_shortcut[Y] = 1
                                if proved_by[Y] < 0:
                                    proved_by[Y] = proved_by[X]
                                if status[Y] == 0:  # try_plus(Y), derived(Y, 0): as in derived
                                    status[Y] = 1
                                    if dep[2 * Y]:
                                        push(2 * Y)
                    for p in beats:  # close(p), inlined: i beats the attacker of p
                        Y = pX[p]
                        if not status[Y] and not attack_closed[p]:
                            attack_closed[p] = 1
                            open_attacks[Y] -= 1
                            if open_attacks[Y] == 0 and (plus_shortcut[Y] or (
                                    plus_guards_open[Y] == 0 and supporter_applicable[Y])):
                                status[Y] = 1
                                derived(Y, 0)
                    if not prop:  # attacker i in play: it wins where no beater is left
                        for p in atts:
                            Y = pX[p]
                            if live_beaters[p] == 0 and not status[Y] and not attacker_won[Y]:
                                attacker_won[Y] = 1  # attacker_wins(p) and try_minus(Y), inlined
                                if minus_guard[Y]:
                                    status[Y] = 2
                                    derived(Y, 1)
                        continue
                else:
                    if X >= 0 and not defeated[i] and open_pairs[X] == open_beaten[i]:
                        set_sup(X, i)
                    if not prop:
                        for p in atts:
                            activate(p)
                        continue
                # ambiguity propagation: i's superior attackers defeat the support of the rules
                # they attack (its own attacks are in play once it is supported, kind 2)
                for p in atts:
                    for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                        killS(r)
            else:  # discarded
                if Xd >= 0:
                    live_supporters[Xd] -= 1
                    try_minus(Xd)
                    continue
                if team:
                    if X >= 0 and not status[X]:  # try_minus(X), inlined
                        live_supporters[X] -= 1
                        if minus_guard[X] and (minus_shortcut[X] or live_supporters[X] == 0
                                               or attacker_won[X]):
                            status[X] = 2  # derived(X, 1), inlined: a supported slot
                            if dep[2 * X + 1]:  # guards no other than ∂P after ∂O
                                push(2 * X + 1)
                            if then[X % L]:
                                Y = X + 1
                                minus_guard[Y] = 1
                                if status[Y] == 0 and (minus_shortcut[Y] or live_supporters[Y] == 0
                                                       or attacker_won[Y]):
                                    status[Y] = 2
                                    if dep[2 * Y + 1]:
                                        push(2 * Y + 1)
                    for p in beats:  # one beater fewer for the pairs i beats
                        Y = pX[p]
                        if status[Y]:
                            continue
                        live_beaters[p] -= 1
                        if live_beaters[p] == 0 and active[pS[p]] and not attacker_won[Y]:
                            attacker_won[Y] = 1  # attacker_wins(p) and try_minus(Y), inlined
                            if minus_guard[Y]:
                                status[Y] = 2
                                derived(Y, 1)
                    if not prop:  # attacker i out: its pairs close
                        for p in atts:  # close(p), inlined
                            Y = pX[p]
                            if not status[Y] and not attack_closed[p]:
                                attack_closed[p] = 1
                                open_attacks[Y] -= 1
                                if open_attacks[Y] == 0 and (plus_shortcut[Y] or (
                                        plus_guards_open[Y] == 0 and supporter_applicable[Y])):
                                    status[Y] = 1
                                    derived(Y, 0)
                        continue
                else:
                    if X >= 0:
                        kill(i)
                    if not prop:
                        for p in atts:
                            closed(p)
                        continue
                # ambiguity propagation: one superior attacker fewer for the rules i attacks
                for p in atts:
                    for r in sig_data[sig_off[p]:sig_off[p + 1]]:
                        decS(r)

        if not tail:
            break
        # the baseline's queue, in turn: an event, or a macro replayed where its gates hold
        m = tail.pop()
        if m.__class__ is int:
            push(m)
            continue
        root, flagged, counted, writes = m
        for i in flagged:
            if discarded[i] or applicable[i]:
                break
        else:
            for i, u, d in counted:
                if unmet[i] != u or discarded[i] != d:
                    break
            else:
                if arrs is None:
                    arrs = (status, plus_shortcut, minus_shortcut, minus_guard,
                            supporter_applicable, attacker_won, live_supporters, open_attacks,
                            plus_guards_open, proved_by, unmet, applicable, discarded,
                            attack_closed, live_beaters)
                for k, Y, v in writes:
                    arrs[k][Y] = v
                continue
        if root.__class__ is int:  # a gate does not hold: the event runs
            push(root)
        else:  # or the members of a run of macros are taken one by one
            tail += root
    # derived, try_plus and try_minus hold each other through their cells: emptied, the three
    # (and the arrays they hold) are freed here, not left to the cycle collector
    derived = try_plus = try_minus = None  # type: ignore[assignment]


def _option_helpers(ix: Index, s: State, try_plus: Callable[[int], None],
                    try_minus: Callable[[int], None], derived: Callable[[int, int], None]) -> tuple:
    """The helpers of no team defeat and of ambiguity propagation, built only under those
    options and in their own frame, so that the loop's arrays stay plain locals of
    :func:`run` (a closure over them would make every access in the loop a cell lookup)."""
    status, proved_by, supporter_applicable = s.status, s.proved_by, s.supporter_applicable
    live_supporters, attacker_won, applicable = s.live_supporters, s.attacker_won, s.applicable
    attack_closed, open_attacks = s.attack_closed, s.open_attacks
    plus_shortcut, plus_guards_open = s.plus_shortcut, s.plus_guards_open
    open_pairs, open_beaten, defeated, survivors = s.open_pairs, s.open_beaten, s.defeated, s.survivors
    supported, open_support_attacks = s.supported, s.open_support_attacks
    support_defeated = s.support_defeated
    pX, supslot, sup = ix.pX, ix.supslot, ix.layout.sup
    if not ix.team:
        pb_off, pb_data, bc = ix.pb_off, ix.pb_data, ix.bc
        sp_off, sp_data, beats = ix.sp_off, ix.sp_data, ix.beats
        npairs = len(pX)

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
            X = supslot[r] + sup
            live_supporters[X] -= 1
            try_minus(X)

    def decS(r: int) -> None:
        open_support_attacks[r] -= 1
        if open_support_attacks[r] == 0 and supported[r] and not support_defeated[r]:
            set_sup(supslot[r] + sup, r)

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

    return set_sup, kill, activate, closed, killS, decS, close, attacker_wins
