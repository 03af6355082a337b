"""The legislated planner: world models, the RRT planner, agents, the legal layer, experiments.

``models`` predicts where candidate strokes push the cube (a fast analytic push model and the
MuJoCo physics as ground truth); ``rrt`` grows a tree over those predictions and picks a plan per
agent type; ``legal`` turns the lawset's conclusions into the per-edge violation flag, the goal
and the freeze; ``experiment`` runs episodes (baseline and rule-insertion) and logs them.
"""

from __future__ import annotations

from ddlc.harness.plan.agents import AGENTS, Agent, agent_named
from ddlc.harness.plan.models import AnalyticPushModel, Model, Prediction
from ddlc.harness.plan.rrt import Judge, Plan, PlannerConfig, plan

__all__ = [
    "AGENTS",
    "Agent",
    "AnalyticPushModel",
    "Judge",
    "Model",
    "Plan",
    "PlannerConfig",
    "Prediction",
    "agent_named",
    "plan",
]
