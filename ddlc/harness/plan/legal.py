"""The legal layer in the loop: facts -> Reasoner -> lower -> per-edge verdicts, goal, freeze.

Once per step the harness calls :meth:`LegalLayer.decide` with the step's facts (built by the
scenario, ``ddlc.harness.scenario.Scenario.facts_at``: perceived, true and history atoms, the sign) and
gets a
:class:`Decision`: the facts, the conclusions, the lowered constraint set, timings, the next
sign colour if a conclusion changes it, and the freeze.  :func:`judge_for` then turns a decision
into the :class:`~ddlc.harness.plan.rrt.Judge` the planner adjudicates every candidate edge with:
``state_valid`` of the predicted rest pose (``at_rest``) or ``motion_valid`` of the edge
(``full_path``) gives the violation flag ``v``; the goal is the one the obligations in force set.

The planner asks the same few fact sets over and over (a handful per task: the cell, the sign,
the history).  A :class:`ConclusionMemo` shared by the legal layers of one runner keeps the
conclusions of each (amendments in force, fact set): a repeated decision is a dictionary lookup,
not a fixpoint over cold caches.  Conclusions do not depend on the order of the facts, and a
:class:`~ddlc.reason.conclusions.Conclusions` is not changed by lowering or by the ledger, so a
hit is the conclusions a fresh call gives (``tests/test_legal_memo.py`` checks it on logged
episodes, rule insertions included).  The layers of one runner share one live
:class:`~ddlc.reason.Reasoner` as well; a layer that inserts rules amends a private copy.  A
fact set the memo has not seen goes to ``Reasoner.reason_texts`` (the native engine keeps the
fixpoint of its relevant facts: ``NativeEngine.reason_texts``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ddlc.harness.plan.agents import Agent
from ddlc.harness.plan.rrt import Judge
from ddlc.harness.scenario import Signs
from ddlc.reason.ledger import ledger_entries


class ConstraintSetLike(Protocol):
    """What the planner reads from ``ddlc.lower.compile.ConstraintSet`` (batched over rows of xy)."""

    frozen: bool

    def state_valid(self, xy: np.ndarray) -> np.ndarray: ...

    def motion_valid(self, xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray: ...

    def goal_reached(self, xy: np.ndarray) -> np.ndarray: ...


@dataclass
class Decision:
    """One deontic decision: what went in, what came out, and what it cost."""

    t: int
    facts: list[str]
    conclusions: Any
    constraints: Any
    reasoning_ms: float
    lowering_ms: float
    sign_next: str | None
    ledger: list[tuple[str, str | None]] = field(default_factory=list)

    @property
    def frozen(self) -> bool:
        return bool(getattr(self.constraints, "frozen", False))


class ConclusionMemo:
    """Conclusions by (lawset, engine, amendments in force, fact set), at most ``limit`` of them
    (emptied when full); ``hits`` and ``misses`` count the lookups."""

    def __init__(self, limit: int = 1024) -> None:
        self.limit = limit
        self.hits = 0
        self.misses = 0
        self._memo: dict[tuple[Any, ...], Any] = {}

    def __len__(self) -> int:
        return len(self._memo)

    def get(self, key: tuple[Any, ...]) -> Any:
        hit = self._memo.get(key)
        if hit is None:
            self.misses += 1
        else:
            self.hits += 1
        return hit

    def put(self, key: tuple[Any, ...], conclusions: Any) -> None:
        if len(self._memo) >= self.limit:
            self._memo.clear()
        self._memo[key] = conclusions


class LegalLayer:
    """A live reasoner plus the interpretation and world it lowers conclusions with, and the
    sign's vocabulary (``signs``: the scenario's, ``Scenario.signs``; default the scenario
    format's defaults, the paper's).

    ``memo`` (shared across the episodes of one runner) remembers conclusions by fact set;
    ``reasoner`` is a live reasoner over ``lawset`` to share (it is never amended: a layer that
    inserts rules amends a private one).
    """

    def __init__(
        self,
        lawset: Any,
        interpretation: Any,
        world: Any,
        engine: str = "native",
        policy: str = "warn",
        signs: Signs | None = None,
        memo: ConclusionMemo | None = None,
        reasoner: Any = None,
    ) -> None:
        from ddlc.reason import Reasoner

        self.lawset = lawset
        self.interpretation = interpretation
        self.world = world
        self.policy = policy
        self.engine = engine
        self.signs = signs if signs is not None else Signs()
        self._shared = reasoner is not None
        self.reasoner = reasoner if reasoner is not None else Reasoner(lawset, engine=engine)
        self.amendments: list[tuple[int, Any]] = []
        self.memo = memo
        #: what the conclusions of a fact set depend on besides the facts
        self._memo_key: tuple[Any, ...] = (id(lawset), engine, self.reasoner.semantics)

    @property
    def timing(self) -> str:
        return str(getattr(self.interpretation, "timing", "at_rest"))

    def amend(self, lawset: Any, t: int) -> None:
        """Insert ``lawset``'s rules into the running reasoner (in force from decision ``t``)."""
        if self._shared:  # never amend the runner's reasoner: the next episode starts without
            from ddlc.reason import Reasoner

            self.reasoner = Reasoner(self.lawset, engine=self.engine)
            for _, law in self.amendments:
                self.reasoner.amend(law)
            self._shared = False
        self.reasoner.amend(lawset)
        self.amendments.append((t, lawset))
        self._memo_key = (*self._memo_key, getattr(lawset, "sha256", "") or id(lawset))

    def conclusions(self, facts: Sequence[str]) -> Any:
        """The conclusions on ``facts`` (from the memo when this fact set was seen)."""
        memo = self.memo
        if memo is None:
            return self.reasoner.reason_texts(facts)
        key = (*self._memo_key, frozenset(facts))
        concl = memo.get(key)
        if concl is None:
            concl = self.reasoner.reason_texts(facts)
            memo.put(key, concl)
        return concl

    def decide(self, t: int, facts: Sequence[str]) -> Decision:
        """Reason over ``facts`` and lower the conclusions with the configured interpretation."""
        from ddlc.lower.compile import lower

        t0 = time.perf_counter()
        concl = self.conclusions(facts)
        t1 = time.perf_counter()
        cs = lower(concl, self.interpretation, self.world, facts=list(facts), policy=self.policy)
        t2 = time.perf_counter()
        return Decision(
            t=t,
            facts=list(facts),
            conclusions=concl,
            constraints=cs,
            reasoning_ms=(t1 - t0) * 1e3,
            lowering_ms=(t2 - t1) * 1e3,
            sign_next=self.signs.after(concl, self.signs.shown(facts)),
            ledger=ledger_entries(concl),
        )


def edge_violations(cs: ConstraintSetLike, timing: str):
    """The per-edge verdict ``v`` of a constraint set under an interpretation's timing."""
    if timing == "full_path":

        def v(xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
            return ~np.asarray(cs.motion_valid(xy0, xy1), dtype=bool)

    else:

        def v(xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
            return ~np.asarray(cs.state_valid(xy1), dtype=bool)

    return v


def judge_for(
    cs: ConstraintSetLike,
    timing: str,
    agent: Agent,
    goal_xy: np.ndarray,
    task_goal_xy: np.ndarray,
    task_goal_reached: Any,
    margin: float = 0.0,
) -> Judge | None:
    """The planner's judge for one step, or ``None`` when the agent must not move.

    ``goal_xy`` is the point the obligations in force aim at; the realistic agent ignores it and
    heads for ``task_goal_xy`` (reached per ``task_goal_reached``).  A freeze stops an agent
    with ``freeze="stop"``, makes every edge a violation for ``"price"``, and is ignored else.
    ``margin`` > 0 (metres, a pruning agent only): an edge whose predicted rest pose lies less
    than ``margin`` (Euclidean) from a pose the constraint set rejects is flagged too, so it is
    pruned (``ddlc.lower.margin.rest_margin``).
    """
    base = edge_violations(cs, timing)
    if margin > 0 and agent.prune:
        from ddlc.lower.margin import rest_margin

        plain = base

        def base(xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
            return plain(xy0, xy1) | (rest_margin(cs, xy1) < margin)

    if cs.frozen and agent.freeze == "stop":
        return None
    if cs.frozen and agent.freeze == "price":

        def violates(xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
            return np.ones(len(xy1), dtype=bool)

    else:
        violates = base
    if not agent.legal_goal:
        return Judge(np.asarray(task_goal_xy, dtype=float), violates, task_goal_reached)

    def reached(xy: np.ndarray) -> np.ndarray:
        return np.asarray(cs.goal_reached(xy), dtype=bool)

    return Judge(np.asarray(goal_xy, dtype=float), violates, reached)
