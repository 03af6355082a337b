"""The native engine: linear-time forward propagation of DDL proof conditions (no solver).

The theory is compiled once into flat integer arrays (``array('i')`` in CSR form); every
:meth:`NativeEngine.reason` call copies a pre-propagated start state and runs one worklist
loop over integer events.  There is no recursion, so a chain of 10^6 rules is fine.

Modules, as spindle-rust splits its reasoner: :mod:`.index` (the compiled theory),
:mod:`.state` (one call's counters and flags), :mod:`.baseline` (the prefix and the states calls
start from), :mod:`.fixpoint` (the one worklist loop, for every option), :mod:`.unfounded` (the
well-founded pass), :mod:`.views` (the result mappings), :mod:`.engine` (the public class);
:mod:`.slots` holds the slot layout and array helpers.

Model.  Every plain literal ``l`` has *slots*, one per proof tag family: ``Δ`` (definite),
``∂`` (defeasible), ``∂O`` (obligation), ``∂P`` (strong permission) and, under ambiguity
propagation, the support tags ``∫``, ``∫O``, ``∫P``.  A slot is undecided, ``+`` or ``-``.
Only the layers a theory can reach get slots (:class:`~ddlc.reason.native.slots.Layout`): a
theory without a mode or a modal body element has Δ and ∂ (and ∫), and its ``[O]``/``[P]``
keys read ``-d``, as the prefix would decide them.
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

Options: without team defeat one supporter must beat every attacker in play (kept linear:
per slot the attackers not yet out, per supporter those of them it beats); under
ambiguity propagation attackers are closed only when *unsupported* and win when *supported*
(support tags of Antoniou et al., TOCL 2001, in every layer); with ``well_founded`` an
unfounded-set pass runs whenever the worklist empties and gives ``-`` to the greatest
unfounded set of undecided slots (every layer, the support layers included).

Attackers per layer (§2.2): ∂q is attacked by every factual rule (defeaters included) for an
opponent of q; ∂O q by O-rules and O-defeaters for an opponent at its index and by every
P-rule for an opponent; ∂P q by O-rules and O-defeaters for an opponent only (permissions never
attack permissions).  Beaters of ∂P q are P-rules and O-rules for q.
"""

from ddlc.reason.native.engine import NativeEngine
from ddlc.reason.native.state import State
from ddlc.reason.native.views import LazyProved, LazyRules

__all__ = ["LazyProved", "LazyRules", "NativeEngine", "State"]
