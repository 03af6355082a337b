"""The propagation state of one native reasoning call, and where calls start from."""

from __future__ import annotations

from array import array
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ddlc.reason.native.index import Index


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
    ``stack``: the worklist of events; ``tail``: the baseline's queued events, below it (run in
    turn once the stack is empty: an int is pushed, a :data:`Macro` replayed where its gates
    hold, see :meth:`Baselines.macros`).  A baseline of a narrow index (``Index.narrow``) holds
    the counters that never pass 255 as bytes.
    """

    status: bytearray
    plus_shortcut: bytearray
    minus_shortcut: bytearray
    minus_guard: bytearray
    supporter_applicable: bytearray
    attacker_won: bytearray
    live_supporters: array | bytearray
    open_attacks: array | bytearray
    plus_guards_open: array | bytearray
    proved_by: array
    unmet: array | bytearray
    applicable: bytearray
    discarded: bytearray
    unmet_support: array
    supported: bytearray
    unsupported: bytearray
    attack_closed: bytearray
    live_beaters: array | bytearray
    open_pairs: array
    open_beaten: array
    defeated: bytearray
    survivors: dict[int, list[int]]
    open_support_attacks: array
    support_defeated: bytearray
    stack: list[int]
    tail: list[int | Macro]

    def copy(self) -> State:
        """An independent copy with an empty stack and tail (written out, as it runs in every call).
        The arrays of the options not in use are empty and never written: they are shared."""
        return State(
            self.status[:], self.plus_shortcut[:], self.minus_shortcut[:], self.minus_guard[:],
            self.supporter_applicable[:], self.attacker_won[:], self.live_supporters[:],
            self.open_attacks[:], self.plus_guards_open[:], self.proved_by[:], self.unmet[:],
            self.applicable[:], self.discarded[:],
            self.unmet_support[:] if self.unmet_support else self.unmet_support,
            self.supported[:] if self.supported else self.supported,
            self.unsupported[:] if self.unsupported else self.unsupported,
            self.attack_closed[:], self.live_beaters[:],
            self.open_pairs[:] if self.open_pairs else self.open_pairs,
            self.open_beaten[:] if self.open_beaten else self.open_beaten,
            self.defeated[:] if self.defeated else self.defeated,
            {X: v[:] for X, v in self.survivors.items()} if self.survivors else {},
            self.open_support_attacks[:] if self.open_support_attacks else self.open_support_attacks,
            self.support_defeated[:] if self.support_defeated else self.support_defeated, [], [])


def fresh_state(ix: Index) -> State:
    """The state before any propagation: every counter at its start value."""
    S, ni, prop, team = ix.S, ix.ni, ix.prop, ix.team
    return State(
        status=bytearray(S),
        plus_shortcut=bytearray(S),
        minus_shortcut=bytearray(S),
        minus_guard=bytearray(ix.gminus0),
        supporter_applicable=bytearray(S),
        attacker_won=bytearray(S),
        live_supporters=array("i", ix.nlive0),
        open_attacks=array("i", ix.open0),
        plus_guards_open=array("i", ix.gplus0),
        proved_by=array("i", [-1]) * S,
        unmet=array("i", ix.cnt0),
        applicable=bytearray(ni),
        discarded=bytearray(ni),
        # the arrays of the other options stay empty (never read under these options)
        unmet_support=array("i", ix.scnt0) if prop else array("i"),
        supported=bytearray(ni if prop else 0),
        unsupported=bytearray(ni if prop else 0),
        attack_closed=bytearray(len(ix.pX)),
        live_beaters=array("i", ix.livebeat0),
        open_pairs=array("i", ix.open_pairs0) if not team else array("i"),
        open_beaten=array("i", ix.bc) if not team else array("i"),
        defeated=bytearray(0 if team else ni),
        survivors={},
        open_support_attacks=array("i", ix.cntS0) if prop else array("i"),
        support_defeated=bytearray(ni if prop else 0),
        stack=[],
        tail=[],
    )


#: writes as :func:`write_runs` makes them
Writes = tuple[tuple[int, Any, Any], ...]
#: the writes one cascade of the baseline's queue makes, replayed where its gates hold: its
#: root event (or, for a run of them over disjoint cells, its member macros), its gates
#: (instances still neither applicable nor discarded; instances with the baseline's ``unmet``
#: and ``discarded``) and its writes (index in :data:`MACRO_ARRAYS`, position, value:
#: :func:`write_runs`); see :meth:`Baselines.macros` and :meth:`Baselines.tail`
Macro = tuple[Any, tuple[int, ...], tuple[tuple[int, int, int], ...], Writes]
#: the arrays a macro writes (those of team defeat without ambiguity propagation)
MACRO_ARRAYS = ("status", "plus_shortcut", "minus_shortcut", "minus_guard",
                "supporter_applicable", "attacker_won", "live_supporters", "open_attacks",
                "plus_guards_open", "proved_by", "unmet", "applicable", "discarded",
                "attack_closed", "live_beaters")

def write_runs(cells: Iterable[tuple[int, int]], arrays: Sequence[Any]) -> Writes:
    """The ``cells`` (array index, position) as runs of consecutive positions in one array,
    each with its value in ``arrays``: (array index, position, value) for a run of one,
    (array index, slice, values) for a longer one, written ``arrays[k][at] = v`` (the values
    a slice of the array itself: a bytearray takes a bytearray's faster than bytes')."""
    spans: list[list[int]] = []
    for k, Y in sorted(set(cells)):
        if spans and spans[-1][0] == k and spans[-1][2] == Y:
            spans[-1][2] = Y + 1
        else:
            spans.append([k, Y, Y + 1])
    return tuple((k, lo, arrays[k][lo]) if hi == lo + 1 else (k, slice(lo, hi), arrays[k][lo:hi])
                 for k, lo, hi in spans)


#: the counters of a state a baseline of a narrow index (``Index.narrow``) keeps as bytes
NARROW = ("live_supporters", "open_attacks", "plus_guards_open", "unmet", "live_beaters")


class Baseline:
    """Where every call starts: the state (prefix + first wave, not yet propagated), the
    slots decided before the first wave (final in every call), the slot events that matter
    from there on, and what making a literal a fact changes (per literal, built on first use,
    see :meth:`Baselines.patch`)."""

    __slots__ = ("state", "fixed", "dep", "patches", "named", "effects", "queue", "plain",
                 "cells", "tails", "sealed")

    def __init__(self, state: State, fixed: bytearray, dep: bytearray, narrow: bool = False) -> None:
        if narrow:  # the counters as bytes (Index.narrow): an item written is not parsed
            for name in NARROW:
                setattr(state, name, bytearray(getattr(state, name).tolist()))
        self.state, self.fixed, self.dep = state, fixed, dep
        self.patches: dict[int, tuple] = {}
        #: per literal, its own slots the state says a rule proved (see Baselines.named)
        self.named: dict[int, tuple[int, ...]] = {}
        #: per literal, the correction it makes as the only fact over its atoms: the atoms it
        #: touches, its writes (write_runs over the arrays of Baselines.make_facts), its Δ event
        #: (none or one), the baseline's events it drops and the events of its affected slots
        self.effects: dict[int, tuple] = {}
        #: the state's queued events as a call's tail takes them (position for position: an
        #: event, or the macro that replays its cascade)
        self.queue: list[int | Macro] = list(state.stack)
        #: the literals seen that a call makes facts by make_facts alone (not closed by the
        #: declared inputs, not a fact of the state, none of their own slots named by a rule)
        self.plain: set[int] = set()
        #: per root of a macro gated by its root's instances alone, the cells its cascade reads
        #: (slots, and S + instance): see Baselines.tail
        self.cells: dict[int, frozenset[int]] = {}
        #: a call's tail per set of queue positions it drops (Baselines.tail)
        self.tails: dict[tuple[int, ...], list[int | Macro]] = {}
        #: whether the queue holds a macro: then a call takes it as its tail (Baselines.worklist)
        self.sealed = False
