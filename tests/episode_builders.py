"""Build synthetic ``ddlc.episode/2`` episodes in tests, with hand-chosen poses and facts."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ddlc.episodes import Conclusion, Episode, Event, LawsetRef, Outcome, PlannerInterp, RunSpec, Step, Task

XY = tuple[float, float]
ZERO_SHA = "0" * 64


def paper_ref() -> LawsetRef:
    """The shipped paper lawset as the planner logs it (tests run from the repository root)."""
    from ddlc import load_lawset
    from ddlc.episodes import lawset_ref

    return lawset_ref(load_lawset("lawsets/paper.ddl"))


def r11_ref(step: int) -> LawsetRef:
    """R11, inserted at run time at decision ``step``."""
    from ddlc import load_lawset
    from ddlc.episodes import lawset_ref

    return lawset_ref(load_lawset("lawsets/paper-r11.ddl"), step=step)


def step(
    t: int,
    before: XY,
    after: XY,
    *,
    sign: str = "white",
    facts: Sequence[str] | None = None,
    in_cell: int | None = None,
    conclusions: Sequence[tuple[str, str | None]] = (),
    trace: Sequence[XY] | None = None,
    predicted: XY | None = None,
    frozen: bool = False,
    events: Sequence[dict[str, Any]] = (),
    reasoning_ms: float | None = 1.0,
) -> Step:
    """One decision: ``facts`` default to ``cube``, the sign and ``in_cell(in_cell)``."""
    if facts is None:
        facts = ["cube", f"sign({sign})"] + ([f"in_cell({in_cell})"] if in_cell is not None else [])
    action = None if frozen else (before[0], before[1], after[0] - before[0], after[1] - before[1])
    return Step(
        t=t,
        xy_before=before,
        xy_after=after,
        sign=sign,
        facts=tuple(facts),
        conclusions=tuple(Conclusion(lit, rule) for lit, rule in conclusions),
        frozen=frozen,
        action=action,
        trace=None if trace is None else tuple(trace),
        predicted_xy=predicted,
        events=tuple(
            Event(e["type"], tuple((k, v) for k, v in e.items() if k != "type")) for e in events
        ),
        reasoning_ms=reasoning_ms,
        planning_ms=10.0,
    )


def episode(
    steps: Sequence[Step],
    *,
    id: str = "ep0",
    agent: str = "social",
    experiment: str = "exp1",
    start_cell: int = 0,
    goal_cell: int = 8,
    goal_xy: XY = (0.13, 0.13),
    lawset: LawsetRef | None = None,
    amendments: Sequence[LawsetRef] = (),
    interpretation: str = "center-full-path",
    cushion: float = 0.0,
    seed: int = 0,
    run: RunSpec | None = None,
) -> Episode:
    """An episode of ``steps``; its run is ``run`` or one of ``agent`` and ``experiment``
    enforcing ``interpretation`` with ``cushion``."""
    final = steps[-1].xy_after if steps else (0.0, 0.0)
    if run is None:
        run = RunSpec(agent, experiment, interpretation=interpretation, cushion=cushion)
    return Episode(
        id=id,
        run=run,
        task=Task(start_cell, goal_cell, goal_xy),
        seed=seed,
        lawset=lawset if lawset is not None else LawsetRef("lawsets/paper.ddl", ZERO_SHA),
        interpretation=PlannerInterp(interpretation, cushion),
        steps=tuple(steps),
        outcome=Outcome(final, len(steps)),
        amendments=tuple(amendments),
    )
