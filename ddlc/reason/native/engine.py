"""The native engine: the public class over the index, the baselines, the fixpoint, the
well-founded pass and the result views (see the package docstring).

:meth:`NativeEngine.reason_texts` is the planner's entry: facts as text, a few at a time, the
same ones over and over.  Under the default semantics it splits a call's facts in two.  A fact
is *local* when its atom's plain slots (Δ and ∂ of both literals) are read by no body condition
live in the baseline, supported or attacked by no rule, and in no declared conflict: such a
fact decides its own atom's plain slots and nothing else, and sends no event.  The other facts,
the *relevant* ones, are reasoned as :meth:`NativeEngine.reason` reasons them, and that final
state is kept by their literal ids in order; the local facts' slots are then written as the
fact alone sets them.  The result is the call's, tag for tag and rule for rule
(``tests/test_fact_path.py`` checks it against :meth:`NativeEngine.reason` on random fact sets,
rules inserted included).
"""

from __future__ import annotations

from array import array
from collections.abc import Iterable, Sequence

from ddlc.lang.facts import literal
from ddlc.lang.theory import GLit, Theory
from ddlc.reason.conclusions import Conclusions, Semantics, unknown_fact_tags
from ddlc.reason.native.baseline import Baselines
from ddlc.reason.native.fixpoint import run
from ddlc.reason.native.index import Index
from ddlc.reason.native.slots import DF, D
from ddlc.reason.native.state import State
from ddlc.reason.native.unfounded import unfounded
from ddlc.reason.native.views import Final, LazyProved, LazyRules


class NativeEngine:
    """Forward-chaining DDL engine over a ground theory (see the package docstring)."""

    name = "native"

    def __init__(self, theory: Theory, semantics: Semantics | None = None) -> None:
        self.semantics = semantics or Semantics()
        self._load(theory)

    def _load(self, theory: Theory) -> None:
        self.theory = theory
        self._ix = Index(theory, self.semantics)
        self._bases = Baselines(self._ix)  # outside Index's frame: its temporaries are freed
        # reason_texts: fact text -> (literal id, its local effect or None when relevant), or
        # None for a fact it leaves to reason(); final (status, proved_by) by relevant ids
        self._recs: dict[str, tuple[int, Effect | None] | None] = {}
        self._finals: dict[tuple[int, ...], tuple[bytes, array]] = {}
        self._ruled: bytearray | None = None
        #: fixpoints reason_texts has run (the other calls found theirs kept)
        self.fixpoints = 0
        #: the semantics the split is shown for (blocking, team defeat, not well-founded)
        self.fact_path = self.semantics == Semantics()

    # ------------------------------------------------------------------ public API
    def amend(self, theory: Theory) -> None:
        """Insert the rules, superiority and conflicts of ``theory`` (the index is rebuilt)."""
        self._load(self.theory.merged(theory))

    def reason(self, facts: Iterable[GLit] = ()) -> Conclusions:
        """Conclusions of the theory plus ``facts``."""
        s, unknown = self._run(facts)
        return self._conclusions(s, unknown)

    def reason_texts(self, texts: Sequence[str]) -> Conclusions:
        """``reason([literal(t) for t in texts])`` through the relevant / local split of the
        module docstring: the same conclusions; a call whose relevant facts were seen before
        costs the lookups, two array copies and the local writes, not a fixpoint."""
        split = self.split(texts)
        if split is None:
            return self.reason([literal(t) for t in texts])
        key, loc = split
        final = self._finals.get(key)
        if final is None:
            status, proved_by = self._final(key)
        else:
            status, proved_by = bytearray(final[0]), final[1][:]
        for eff in loc:
            for X, st, pb in eff:
                status[X] = st
                proved_by[X] = pb
        return self._result(status, proved_by, [])

    def split(self, texts: Sequence[str]) -> tuple[tuple[int, ...], list[Effect]] | None:
        """The relevant facts of a :meth:`reason_texts` call (literal ids, in order: the key of
        its fixpoint) and the local facts' writes; None where the call goes to :meth:`reason`
        (other semantics, a fact over an atom the theory lacks or that the declared inputs
        close, both literals of a local atom)."""
        if not self.fact_path:
            return None
        recs = self._recs
        if not recs:
            self._prepare()
        rel: list[int] = []
        loc: list[tuple[int, Effect]] = []
        for t in texts:
            r = recs.get(t, False)
            if r is False:
                r = self._record(t)
            if r is None:
                return None
            if r[1] is None:
                if r[0] not in rel:
                    rel.append(r[0])
            else:
                loc.append(r)  # type: ignore[arg-type]
        if len({li >> 1 for li, _ in loc}) < len({li for li, _ in loc}):
            return None  # a and ~a interact: a local effect is one literal's alone
        return tuple(rel), [eff for _, eff in loc]

    def _prepare(self) -> None:
        """The records of the declared inputs' literals, made at the first call (a few ms on the
        paper lawset), so that a decision does not pay for a literal new to it."""
        inputs = self.theory.inputs
        if len(inputs) <= _PREPARED:
            for x in inputs:
                self._record(x)
                self._record("~" + x)

    def _record(self, text: str) -> tuple[int, Effect | None] | None:
        """What :meth:`reason_texts` keeps for one fact text (see ``_recs``); a bad text raises
        the :class:`DdlcError` of :func:`literal`."""
        ix, bases = self._ix, self._bases
        f = literal(text)
        if len(self._recs) >= _RECS:
            self._recs.clear()
        a = ix.keyspace.aid().get(f.atom)
        li = -1 if a is None else 2 * a + f.neg
        if li < 0 or bases.closed[li]:  # an atom the theory lacks; a literal the inputs close
            self._recs[text] = None
            return None
        rec: tuple[int, Effect | None] = (li, self._effect(li))
        self._recs[text] = rec
        return rec

    def _effect(self, li: int) -> Effect | None:
        """The slots a local fact ``li`` decides (its atom's plain slots: slot, status, rule)
        as the fact alone sets them, or None when the fact is relevant."""
        ix, bases = self._ix, self._bases
        L, a0 = ix.L, li & -2
        plain = (a0 * L + D, a0 * L + DF, (a0 + 1) * L + D, (a0 + 1) * L + DF)
        if self._ruled is None:
            ruled = self._ruled = bytearray(ix.S)  # slots some rule instance decides
            for X in (*ix.dsup, *ix.supslot, *ix.pX):
                if X >= 0:
                    ruled[X] = 1
        dep, base = bases.baseline.dep, bases.baseline.state
        if (a0 in ix.opp_extra or a0 + 1 in ix.opp_extra or base.status[a0 * L + D] == 1
                or base.status[(a0 + 1) * L + D] == 1
                or any(self._ruled[X] or dep[2 * X] or dep[2 * X + 1] for X in plain)):
            return None
        s, _ = bases.start_ids([li])
        if s.tail + s.stack != bases.tail(bases.baseline, ()):  # it sent an event after all:
            return None  # leave it to the fixpoint
        # final already: the fixpoint writes no slot of an atom it is not told of
        return tuple((X, s.status[X], s.proved_by[X]) for X in plain)

    def _final(self, key: tuple[int, ...]) -> tuple[bytearray, array]:
        """The final (status, proved_by) of ``reason`` on the literals ``key``; a copy is kept."""
        s, dep = self._bases.start_ids(list(key))
        self._fixpoint(s, dep)
        self.fixpoints += 1
        if len(self._finals) >= max(1, _FINAL_BYTES // (5 * self._ix.S + 1)):
            self._finals.clear()
        self._finals[key] = (bytes(s.status), s.proved_by[:])
        return s.status, s.proved_by

    def keys(self) -> list[str]:
        """``conclusions.all_keys(theory)``, computed once."""
        return self._ix.keyspace.keys()

    # ------------------------------------------------------------------ one call
    def _run(self, facts: Iterable[GLit]) -> tuple[State, list[GLit]]:
        """The baseline corrected for ``facts``, run to its fixpoint (and, well-founded, the
        unfounded slots refuted until none is left).  Cost: O(|facts|) plus propagation."""
        s, dep, unknown = self._bases.start_state(facts)
        self._fixpoint(s, dep)
        return s, unknown

    def _fixpoint(self, s: State, dep: bytearray) -> None:
        ix = self._ix
        run(ix, s, (), dep)
        if self.semantics.well_founded:
            while True:
                refute = unfounded(ix, s)
                if not refute:
                    break
                run(ix, s, refute, dep)

    def _conclusions(self, s: State, unknown: list[GLit]) -> Conclusions:
        """A :class:`Conclusions` over the final slot states (the rest of the state is freed)."""
        return self._result(s.status, s.proved_by, unknown)

    def _result(self, status: bytearray, proved_by: array, unknown: list[GLit]) -> Conclusions:
        result = Final(self._ix.keyspace, status, proved_by)
        extra = unknown_fact_tags(unknown) if unknown else {}
        return Conclusions(self.name, self.semantics, self.theory, LazyProved(result, extra),
                           LazyRules(result), _explain)


#: one local fact's writes: (slot, status, rule instance or -1) per plain slot of its atom
Effect = tuple[tuple[int, int, int], ...]
#: fact texts kept by one engine, and the bytes of final states it keeps (then emptied)
_RECS = 1 << 16
#: declared inputs up to which the first call makes their records
_PREPARED = 4096
_FINAL_BYTES = 16 << 20


def _explain(concl: Conclusions, key: str) -> object:
    """``Conclusions.explain`` of the native engine (the explainer imported on first use)."""
    from ddlc.reason.explain import explain

    return explain(concl, key)
