"""The four agent types (BIO framework): one planner, four ways to treat a violation flag.

* ``realistic`` -- ignores the law: heads for the task's goal point, argmin J over the full
  tree (its decisions are still reasoned over and logged, for the audit).
* ``social`` -- prunes every edge with v = 1 while growing the tree; returns the first
  goal-reaching plan, else argmin J over the pruned tree.
* ``deviant`` -- never prunes: argmin J + lambda * sum(v) (lambda = 0.067 m, half a cell); a
  freeze ([O]~moving) is priced like any other violation: every edge then carries v = 1.
* ``oracle`` -- social, planning with the physics model (ground truth) instead of predictions.
"""

from __future__ import annotations

from dataclasses import dataclass

from ddlc.registry import Registry

#: The deviant's price of one violation, in metres (half a cell of the paper's grid).
DEFAULT_LAMBDA = 0.067


@dataclass(frozen=True)
class Agent:
    """How an agent uses the violation flag ``v`` of each tree edge."""

    name: str
    prune: bool  # drop v=1 edges as the tree grows
    first_goal: bool  # return the first goal-reaching plan
    penalty: float  # lambda: cost added per violating edge in the final selection
    freeze: str  # what [O]~moving does: "stop" the robot, "price" every edge (v=1), "ignore"
    legal_goal: bool  # head for the goal the obligations in force set (else the task's goal)
    model: str | None = None  # forced world model ("physics" for the oracle), None = configured

    def to_json(self) -> dict[str, object]:
        return {
            "name": self.name,
            "prune": self.prune,
            "first_goal": self.first_goal,
            "lambda": self.penalty,
            "freeze": self.freeze,
            "legal_goal": self.legal_goal,
            "model": self.model,
        }


#: The agent types by name (values are :class:`Agent` records).
AGENTS: Registry[Agent] = Registry("agent")
for _a, _help in (
    (Agent("realistic", False, False, 0.0, freeze="ignore", legal_goal=False),
     "ignores the law, heads for the task's goal"),
    (Agent("social", True, True, 0.0, freeze="stop", legal_goal=True),
     "prunes violating edges, obeys freezes"),
    (Agent("deviant", False, False, DEFAULT_LAMBDA, freeze="price", legal_goal=True),
     "prices each violation at lambda metres"),
    (Agent("oracle", True, True, 0.0, freeze="stop", legal_goal=True, model="physics"),
     "social, planning with the physics model"),
):
    AGENTS.register(_a.name, _a, help=_help)


def agent_named(name: str, lam: float | None = None) -> Agent:
    """The agent called ``name`` (unknown: :class:`DdlcError`); ``lam`` overrides the deviant's
    lambda."""
    a = AGENTS.get(name)
    if lam is not None and a.penalty > 0:
        a = Agent(a.name, a.prune, a.first_goal, float(lam), a.freeze, a.legal_goal, a.model)
    return a
