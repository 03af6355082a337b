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
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from itertools import chain, compress, count, islice, repeat
from operator import add as _plus
from operator import attrgetter, is_, itemgetter, or_
from typing import Any, TypeVar

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason.conclusions import Semantics
from ddlc.reason.native.slots import (
    DF,
    D,
    buffers,
    counts,
    expand,
    group,
    identity,
    ints,
    layout,
    marked,
    offsets,
    pair_or,
    reaches_modal,
    zeros,
)
from ddlc.reason.native.slots import _arr as to_array
from ddlc.reason.native.slots import _numpy as bulk_numpy
from ddlc.reason.native.views import Keys


class Index:
    """The compiled theory (see the module docstring); its fields are read by the fixpoint,
    the unfounded-set pass and the baselines."""

    def __init__(self, theory: Theory, semantics: Semantics) -> None:  # noqa: C901
        self.theory = theory
        sem = semantics
        prop = sem.ambiguity == "propagation"
        team = sem.team_defeat
        ly = self.layout = layout(reaches_modal(theory), prop)
        L, OB, PE = ly.L, ly.OB, ly.PE
        self.L, self.prop, self.team = L, prop, team

        # atom ids in first-seen order (keys are matched to slots, so no sorting is needed)
        atoms: list[str] = []
        aid: defaultdict[str, int] = defaultdict(None)  # numbering() numbers a run in one pass

        def lid(lit: GLit) -> int:
            a = aid.get(lit.atom)
            if a is None:
                a = aid[lit.atom] = len(atoms)
                atoms.append(lit.atom)
            return 2 * a + lit.neg

        for x in theory.inputs:
            lid(GLit(x))
        # the theory's facts (a tree of 10^4 rules: 2 * 10^4) as machine integers
        facts = theory.facts
        fact_ids = numbering(aid, atoms, map(_ATOM, facts), lambda ids: array(
            "i", map(_plus, map((2).__mul__, ids), map(_NEG, facts))))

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

        # instances, flat: conditions, attacked slots, beaten slots (lists for a theory below
        # slots.LISTS rules, made arrays after the loop)
        new = buffers(len(theory.rules))
        inst_rule = new()
        dsup = new()  # Δ slot a strict instance supports, else -1
        supslot = new()  # ∂/O/P slot supported (non-defeaters), else -1
        cflat = new()
        ccount = new()
        aflat = new()  # attacked slots = attack pairs, numbered in order
        acount = new()
        bflat = new()
        bcount = new()
        # per rule named in a superiority: its instances, or the one instance of a rule of the
        # common case below (an int: one beaten slot, its supported one, and one attack pair)
        rule_insts: dict[str, int | list[int]] = {}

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

        sup_ids = set(chain.from_iterable(theory.superiority))
        DEFEASIBLE = Kind.DEFEASIBLE
        rules = theory.rules
        bulk = None if extra else _common(bulk_numpy(len(rules)), rules, aid, atoms, L, sup_ids,
                                          rule_insts)
        if bulk is not None:  # every rule is of the common case below: its arrays in bulk
            inst_rule, dsup, supslot, cflat, ccount, aflat, acount, bflat, bcount = bulk
            rules = ()
        L2, DF2 = 2 * L, 2 * DF
        # the common case's appends, bound once (eight per rule)
        put_rule, put_dsup, put_sup, put_cond = inst_rule.append, dsup.append, supslot.append, cflat.append
        put_ccount, put_att, put_acount = ccount.append, aflat.append, acount.append
        put_beat, put_bcount = bflat.append, bcount.append
        for ri, r in enumerate(rules):
            if r.mode is None and r.kind is DEFEASIBLE and not extra:
                # the common case, inlined: factual defeasible rule, complement only
                lt = r.head[0]
                a = aid.get(lt.atom)
                if a is None:
                    a = lid(lt) >> 1
                h = 2 * a + lt.neg
                body = r.body
                for b in body:
                    if b.modal is None:
                        lt = b.lit
                        a = aid.get(lt.atom)
                        if a is None:
                            a = lid(lt) >> 1
                        put_cond((2 * a + lt.neg) * L2 + DF2)  # (lit * L + DF) * 2: wants +
                    else:
                        put_cond(cond(b, False))
                ss = h * L + DF
                if r.id in sup_ids:
                    if r.id in rule_insts:  # a second rule of that id
                        _instances(rule_insts, r.id).append(len(inst_rule))
                    else:
                        rule_insts[r.id] = len(inst_rule)
                put_rule(ri)
                put_dsup(-1)
                put_sup(ss)
                put_ccount(len(body))
                put_att((h ^ 1) * L + DF)
                put_acount(1)
                put_beat(ss)
                put_bcount(1)
                continue
            mine = _instances(rule_insts, r.id) if r.id in sup_ids else []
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
        inst_rule, dsup, supslot, cflat, ccount, aflat, acount, bflat, bcount = map(
            ints, (inst_rule, dsup, supslot, cflat, ccount, aflat, acount, bflat, bcount))
        self.atoms = atoms
        nl = 2 * len(atoms)
        S = nl * L
        self.nl, self.S = nl, S
        ni = len(inst_rule)
        self.ni = ni
        self.inst_rule = inst_rule
        self.dsup = dsup
        self.supslot = supslot
        att_off = self.att_off = offsets(acount)
        b_off = offsets(bcount)
        pX = aflat
        npairs = len(pX)
        self.pX, self.pS = pX, expand(acount)

        # superiority over instances -> beaters of attack pairs
        beat_t, beat_p, sig_p, sig_r = new(), new(), new(), new()
        get = rule_insts.get
        for a, b in theory.superiority:
            ts, ws = get(a), get(b)
            if ts is None or ws is None:
                continue
            if ts.__class__ is int:
                if ws.__class__ is int and not prop:  # the common case: t beats s_'s one attack
                    p = att_off[ws]
                    if pX[p] == supslot[ts]:
                        beat_t.append(ts)
                        beat_p.append(p)
                    continue
                ts = [ts]
            if ws.__class__ is int:
                ws = [ws]
            for t in ts:
                for s_ in ws:
                    lo, hi = att_off[s_], att_off[s_ + 1]
                    for X in bflat[b_off[t]:b_off[t + 1]]:
                        for p in range(lo, hi):
                            if pX[p] == X:
                                beat_t.append(t)
                                beat_p.append(p)
                    if prop:  # attacker t superior to supporter s_ of the slot t attacks
                        ss = supslot[s_]
                        if ss >= 0:
                            for p in range(att_off[t], att_off[t + 1]):
                                if pX[p] == ss:
                                    sig_p.append(p)
                                    sig_r.append(s_)
        self.beat_off, self.beat_data = group(beat_t, beat_p, ni)
        self.livebeat0 = counts(beat_p, npairs)
        if prop:
            self.sig_off, self.sig_data = group(sig_p, sig_r, npairs)
            self.cntS0 = counts(sig_r, ni)

        # supporters per slot (a Δ supporter or a ∂/O/P supporter; -1: none)
        live_supporters = counts(dsup + supslot, S)

        # no team defeat, in space linear in the theory (no table per attack and supporter):
        # per attack pair the supporters of its slot that beat it (``pb``), per supporter the
        # number of pairs it beats (``bc``), per slot its supporters by ``bc``, most first
        if not team:
            own = [j for j in range(len(beat_t)) if supslot[beat_t[j]] == pX[beat_p[j]]]
            bt = ints(list(map(beat_t.__getitem__, own)))
            bp = ints(list(map(beat_p.__getitem__, own)))
            self.pb_off, self.pb_data = group(bp, bt, npairs)
            bc = self.bc = counts(bt, ni)
            rs = [i for i in range(ni) if supslot[i] >= 0]
            rs.sort(key=lambda i: (supslot[i], -bc[i], i))
            self.sp_off, self.sp_data = group(ints(list(map(supslot.__getitem__, rs))), rs, S)
            self.beats = {t * npairs + p for t, p in zip(bt, bp, strict=True)}
            self.open_pairs0 = counts(pX, S)

        # conditions -> instances
        owner = expand(ccount)
        self.c_off, self.c_data = group(cflat, owner, 2 * S)
        self.conds_off, self.conds_data = offsets(ccount), cflat
        self.cnt0 = ccount
        # an event matters to the loop only if some condition mentions its slot
        dep = marked(cflat, 2 * S)
        if prop:
            # support conditions (only ∂ instances): plain/modal wanted + -> its ∫ slot
            keep = [j for j in range(len(cflat)) if dsup[owner[j]] < 0]
            sc = array("i")
            proof, sup = ly.proof, ly.sup
            for j in keep:
                c = cflat[j]
                slot = c >> 1
                if not c & 1 and slot % L in proof:
                    c = (slot + sup) * 2
                sc.append(c)
            sown = ints(list(map(owner.__getitem__, keep)))
            self.s_off, self.s_data = group(sc, sown, 2 * S)
            self.scnt0 = counts(sown, ni)  # a strict (Δ) instance has no support condition
            dep = bytearray(map(or_, dep, marked(sc, 2 * S)))
        else:
            self.scnt0 = array("i")
        self.dep = pair_or(dep)

        # slot start values
        plus_guards_open = zeros(S)
        plus_guards_open[DF::L] = array("i", [1]) * nl
        for li, ex in extra.items():
            plus_guards_open[li * L + DF] += len(ex)
        minus_guard = bytearray(S)
        for lay in (OB, ly.SO):  # ∂O and ∫O have no guard (absent layers: -1)
            if lay >= 0:
                minus_guard[lay::L] = b"\x01" * nl
        for lay in ly.support:  # a support slot has the supporters of its proof slot
            live_supporters[lay::L] = live_supporters[lay - ly.sup::L]
        self.nlive0 = live_supporters
        self.gplus0 = plus_guards_open
        self.gminus0 = minus_guard
        self.open0 = counts(pX, S) if team else zeros(S)
        # the ∂ (and ∫) slots the first wave re-checks, and the first wave's plain loop
        self.theory_facts = fact_ids
        rule_labels = [r.label for r in theory.rules]
        self.labels = list(map(rule_labels.__getitem__, inst_rule))
        # what results read, fixed for this build (an amend builds a new one)
        self.keyspace = Keys(atoms, ly, nl, self.labels)
        #: the per-call counters (supporters, attacks, open guards, unmet conditions, beaters)
        #: start at most at 255 and never pass their start: the baselines keep them as bytes
        self.narrow = False
        if S + len(cflat) < SMALL:
            # a lawset: the arrays the fixpoint only reads as lists (a list item is read without
            # making an int object; an array('i') item above 256 makes one)
            for name in _READ:
                setattr(self, name, list(getattr(self, name)))
            self.narrow = max(max(a, default=0) for a in (
                self.nlive0, self.open0, self.gplus0, self.cnt0, self.livebeat0)) <= 255
        #: a theory of at most ROWS slot events some condition reads: per slot event, the
        #: instances whose condition it meets and those whose condition it refutes (the
        #: fixpoint's two CSR rows of the event, as tuples); None: read from the CSR
        self.c_rows: list[tuple[tuple[int, ...], tuple[int, ...]]] | None = None
        #: up to ROWS rule instances, per instance: its Δ slot (strict) or -1, its supported
        #: slot or -1, the attack pairs it beats and its own attack pairs (tuples); None: the CSR
        self.i_rows: list[tuple[int, int, tuple[int, ...], tuple[int, ...]]] | None = None
        if ni <= ROWS:
            bo, bd, ao = self.beat_off, self.beat_data, self.att_off
            self.i_rows = [(dsup[i], supslot[i], tuple(bd[bo[i]:bo[i + 1]]), tuple(range(ao[i], ao[i + 1])))
                           for i in range(ni)]
        if self.dep.count(1) <= ROWS:
            c_off, c_data = self.c_off, self.c_data
            rows = self.c_rows = [((), ())] * (2 * S)
            for ev in compress(range(2 * S), self.dep):
                rows[ev] = (tuple(c_data[c_off[ev]:c_off[ev + 1]]),
                            tuple(c_data[c_off[ev ^ 1]:c_off[(ev ^ 1) + 1]]))



#: slots plus body conditions below which the index keeps the arrays the fixpoint reads as lists
#: and may narrow the counters (a lawset: each item is read in every decision; in a larger
#: theory, reasoned once, making the int objects costs more than reading them saves)
SMALL = 1 << 12
#: slot events (read by some condition) and rule instances up to which the index keeps their
#: rows as tuples (a lawset's; the ones of a larger theory cost more to build than they save)
ROWS = 1 << 10
#: the index arrays :func:`~ddlc.reason.native.fixpoint.run` reads per event
_READ = ("c_off", "c_data", "dsup", "supslot", "beat_off", "beat_data", "att_off", "pX", "pS")
T = TypeVar("T")
_MODE, _KIND, _BODY, _HEAD, _LIT, _ATOM, _NEG, _ID = map(
    attrgetter, ("mode", "kind", "body", "head", "lit", "atom", "neg", "id"))


def numbering(aid: defaultdict[str, int], atoms: list[str], names: Iterable[str],
              consume: Callable[[Iterator[int]], T]) -> T:
    """``consume`` of the atom id of each name, a name not in ``aid`` numbered next and
    appended to ``atoms``: the first-seen numbering of a loop over ``names`` in one pass in C
    (one lookup per name in the table of 2.4 M atoms at 10^6 rules, where each costs cache
    misses; no list of ids)."""
    n = len(atoms)
    aid.default_factory = count(n).__next__
    try:
        out = consume(map(aid.__getitem__, names))
    finally:
        aid.default_factory = None
    if len(aid) > n:
        atoms.extend(islice(aid, n, None))
    return out


def _common(np: Any, rules: tuple[GRule, ...], aid: defaultdict[str, int], atoms: list[str], L: int,
            sup_ids: set[str], rule_insts: dict[str, int | list[int]]) -> tuple[array, ...] | None:
    """The instance arrays of ``Index`` where every rule is of its loop's common case (factual,
    defeasible, plain body, no declared conflict), built in bulk: the same arrays, atoms
    numbered in the same first-seen order (a rule's head, then its body); None where some
    rule is not.  With numpy (``np``) no Python frame per rule; without, one lean loop."""
    got = _common_loop(rules, aid, atoms, L) if np is None else _common_numpy(np, rules, aid, atoms, L)
    if got is not None:
        for i in compress(range(len(rules)), map(sup_ids.__contains__, map(_ID, rules))):
            rid = rules[i].id
            if rid in rule_insts:  # a second rule of that id
                _instances(rule_insts, rid).append(i)
            else:
                rule_insts[rid] = i
    return got


def _common_loop(rules: tuple[GRule, ...], aid: defaultdict[str, int], atoms: list[str],
                 L: int) -> tuple[array, ...] | None:
    """:func:`_common` without numpy: one loop that numbers the atoms and collects the four
    arrays that differ per rule (the other five, an instance per rule with no Δ slot, one
    attack and one beaten slot, its supported one, are made whole); None, the atoms it
    numbered taken back, at the first rule off the common case."""
    new = buffers(len(rules))  # (lists below slots.LISTS rules, as in Index)
    supported, conds, ncond, attacked = new(), new(), new(), new()
    L2, DF2 = 2 * L, 2 * DF
    get = aid.get
    known = len(atoms)
    DEFEASIBLE = Kind.DEFEASIBLE  # noqa: N806
    for r in rules:
        if r.mode is not None or r.kind is not DEFEASIBLE:
            break
        lt = r.head[0]
        a = get(lt.atom)
        if a is None:
            a = aid[lt.atom] = len(atoms)
            atoms.append(lt.atom)
        h = 2 * a + lt.neg
        body = r.body
        for b in body:
            if b.modal is not None:
                break
            lt = b.lit
            a = get(lt.atom)
            if a is None:
                a = aid[lt.atom] = len(atoms)
                atoms.append(lt.atom)
            conds.append((2 * a + lt.neg) * L2 + DF2)  # (lit * L + DF) * 2: wants +
        else:
            supported.append(h * L + DF)
            ncond.append(len(body))
            attacked.append((h ^ 1) * L + DF)
            continue
        break
    else:
        n = len(rules)
        ss = ints(supported)
        ones = array("i", [1]) * n
        return (identity(n), array("i", [-1]) * n, ss, ints(conds), ints(ncond), ints(attacked), ones,
                ss[:], ones[:])
    for atom in atoms[known:]:  # off the common case: the loop in Index numbers them
        del aid[atom]
    del atoms[known:]
    return None


def _common_numpy(np: Any, rules: tuple[GRule, ...], aid: defaultdict[str, int], atoms: list[str],
                  L: int) -> tuple[array, ...] | None:
    """:func:`_common` with numpy."""
    if any(map(_MODE, rules)) or not all(map(is_, map(_KIND, rules), repeat(Kind.DEFEASIBLE))):
        return None
    bodies = list(map(_BODY, rules))
    elems = list(chain.from_iterable(bodies))
    if any(map(attrgetter("modal"), elems)):
        return None
    n, m = len(rules), len(elems)
    ccount = np.fromiter(map(len, bodies), dtype=np.int64, count=n)
    del bodies
    # each rule's head, then its body's literals: the order the loop meets them in
    at_head = np.arange(n, dtype=np.int64)
    at_head[1:] += np.cumsum(ccount)[:-1]
    seq = np.empty(n + m, dtype=object)
    seq[at_head] = list(map(itemgetter(0), map(_HEAD, rules)))
    in_body = np.ones(n + m, dtype=bool)
    in_body[at_head] = False
    seq[in_body] = list(map(_LIT, elems))
    del elems
    lit = 2 * numbering(aid, atoms, map(_ATOM, seq),
                        lambda ids: np.fromiter(ids, dtype=np.int64, count=n + m))
    lit += np.fromiter(map(_NEG, seq), dtype=np.int64, count=n + m)
    del seq
    head = lit[at_head]
    ss = to_array(np, head * L + DF)
    ones = array("i", [1]) * n
    return (array("i", range(n)), array("i", [-1]) * n, ss, to_array(np, (lit[in_body] * L + DF) * 2),
            to_array(np, ccount), to_array(np, (head ^ 1) * L + DF), ones, ss[:], ones[:])


def _instances(insts: dict[str, int | list[int]], rid: str) -> list[int]:
    """The instance list of rule ``rid`` in ``insts`` (an int entry made a list)."""
    v = insts.get(rid)
    if isinstance(v, list):
        return v
    out: list[int] = [] if v is None else [v]
    insts[rid] = out
    return out
