"""The well-founded pass of the native engine: the greatest unfounded set of a fixpoint."""

from __future__ import annotations

from array import array
from operator import or_
from typing import TYPE_CHECKING

from ddlc.reason.native.slots import DF, D, where_zero
from ddlc.reason.native.state import State

if TYPE_CHECKING:
    from ddlc.reason.native.index import Index


def unfounded(ix: Index, s: State) -> list[int]:  # noqa: C901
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
    L, S, ni, team, prop = ix.L, ix.S, ix.ni, ix.team, ix.prop
    OB, SD, SO, sup = ix.layout.OB, ix.layout.SD, ix.layout.SO, ix.layout.sup  # -1: left out
    status = s.status
    discarded = s.discarded
    minus_shortcut = s.minus_shortcut
    attack_closed = s.attack_closed
    conds_off, conds_data = ix.conds_off, ix.conds_data
    c_off, c_data = ix.c_off, ix.c_data
    dsup, supslot = ix.dsup, ix.supslot
    beat_off, beat_data = ix.beat_off, ix.beat_data
    att_off, pX, pS = ix.att_off, ix.pX, ix.pS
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
        s_off, s_data = ix.s_off, ix.s_data
        unsupported = s.unsupported
        fcntS = array("i", [0]) * ni  # positive support conditions not yet + or possible
        bodyS_ok = bytearray(ni)
        usup = bytearray(ni)  # supported under U
        for i in range(ni):
            if dsup[i] >= 0 or unsupported[i]:
                continue
            n = 0
            for c in conds_data[conds_off[i]:conds_off[i + 1]]:
                if not (c & 1) and status[(c >> 1) + sup] != 1:
                    n += 1
            fcntS[i] = n
            if n == 0:
                usup[i] = 1
        # per supporter: the attackers superior to it that are applicable under U
        sig_off, sig_data = ix.sig_off, ix.sig_data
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
        pb_off, pb_data, bc = ix.pb_off, ix.pb_data, ix.bc
        sp_off, sp_data = ix.sp_off, ix.sp_data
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
                    found(supslot[r] + sup)

    for i in range(ni):
        if not discarded[i] and fcnt[i] == 0:
            possible(i)
        if prop and dsup[i] < 0 and not unsupported[i] and fcntS[i] == 0:
            bodyS_ok[i] = 1
            if supslot[i] >= 0 and sigcnt[i] == 0:
                found(supslot[i] + sup)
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
                        found(supslot[i] + sup)
            for i in s_data[s_off[ev + 1]:s_off[ev + 2]]:
                if usup[i]:
                    usup[i] = 0
                    inactive(i)
    return where_zero(bytes(map(or_, status, founded)))
