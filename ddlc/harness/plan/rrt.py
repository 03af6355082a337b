"""RRT over a world model's predictions, rebuilt every step (MPC: only the first stroke runs).

Each of ``samples`` extensions draws a target point (the goal with probability ``goal_bias``,
else uniform over the grid), takes the nearest tree node that is shallower than the horizon
``H``, generates ``strokes_per_extension`` candidate strokes from behind the cube, rolls them
through the model, flags each candidate edge with ``v`` (the judge's verdict on its predicted
result), and adds the candidate whose prediction lands closest to the target.  Extensions run
in rounds of ``batch`` so that the model and the judge see a few hundred candidates per call.
The agent decides what ``v`` does (prune, price or ignore) and how the final plan is chosen;
``J`` is the terminal distance of the cube to the goal point.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ddlc.harness.model import Model
from ddlc.harness.plan.agents import Agent

#: (xy0 (N,2), xy1 (N,2)) -> (N,) bool: does the edge violate the law in force?
EdgeCheck = Callable[[np.ndarray, np.ndarray], np.ndarray]
#: xy (N,2) -> (N,) bool
PointCheck = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class PlannerConfig:
    """The planner's knobs (defaults: the paper's settings)."""

    samples: int = 512
    strokes_per_extension: int = 64
    horizon: int = 3
    push_min: float = 0.05
    push_max: float = 0.09
    goal_bias: float = 0.2
    #: candidate directions: this share is drawn around the target direction, the rest uniform
    aimed_share: float = 0.75
    aim_spread: float = 0.5  # rad, standard deviation around the target direction
    #: the pusher's centre starts this far (uniform range, m) behind the cube's face; the
    #: simulator's paddle (radius 0.012 m) must clear the cube by 0.002 m to come down
    gap: tuple[float, float] = (0.016, 0.03)
    #: lateral offset of the start, as a fraction of the half side
    lateral: float = 0.5
    #: a candidate that moves the cube less than this (m) is not added
    min_progress: float = 1e-3
    #: where targets are sampled: the grid bounds grown by this margin (m)
    sample_margin: float = 0.02
    #: extensions per round: their candidates go through the model and the judge as one batch
    batch: int = 8

    def to_json(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Judge:
    """What the legal layer tells the planner for one step."""

    goal: np.ndarray  # (2,) goal point for J
    violates: EdgeCheck
    goal_reached: PointCheck

    @staticmethod
    def lawless(goal: np.ndarray, goal_cell: int | None = None, world: Any = None) -> Judge:
        """No law: nothing violates; the goal is reached in ``goal_cell`` (or never)."""

        def never(xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
            return np.zeros(len(xy1), dtype=bool)

        def reached(xy: np.ndarray) -> np.ndarray:
            if goal_cell is None or world is None:
                return np.zeros(len(xy), dtype=bool)
            return np.asarray(world.cell_of(xy)) == goal_cell

        return Judge(np.asarray(goal, dtype=float), never, reached)


@dataclass
class Plan:
    """The planner's answer for one step."""

    strokes: np.ndarray  # (K,4), K <= H; empty when no action
    xy: np.ndarray  # (K,2) predicted cube centres after each stroke
    violations: np.ndarray  # (K,) v of each edge
    cost: float  # J of the leaf (plus lambda * sum v for the deviant)
    distance: float  # J of the leaf
    goal_reached: bool
    nodes: int
    extensions: int  # iterations that added a node
    candidates: int  # strokes rolled through the model
    pruned: int  # candidate edges dropped for v = 1
    seconds: float
    first_state: Any = None  # model state after the first stroke
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def empty(self) -> bool:
        return len(self.strokes) == 0

    @property
    def first(self) -> np.ndarray | None:
        return None if self.empty else self.strokes[0]

    def to_json(self) -> dict[str, Any]:
        return {
            "strokes": np.round(self.strokes, 6).tolist(),
            "predicted_xy": np.round(self.xy, 6).tolist(),
            "violations": [int(v) for v in self.violations],
            "cost": round(float(self.cost), 6),
            "distance": round(float(self.distance), 6),
            "goal_reached": bool(self.goal_reached),
            "nodes": self.nodes,
            "extensions": self.extensions,
            "candidates": self.candidates,
            "pruned": self.pruned,
            "seconds": round(self.seconds, 6),
        }


def candidate_strokes(
    xy: np.ndarray,
    target: np.ndarray,
    n: int,
    half_size: float,
    cfg: PlannerConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """``n`` strokes that start behind the cube, opposite to their push direction.

    Directions: ``aimed_share`` drawn around the direction to ``target``, the rest uniform.
    Each stroke starts ``gap`` behind the face, offset sideways by up to ``lateral`` half sides,
    and is ``push_min``..``push_max`` long.  ``xy``/``target`` of shape (2,) give (n,4);
    of shape (B,2) they give (B,n,4), one block of candidates per row.
    """
    xy = np.asarray(xy, dtype=float)
    single = xy.ndim == 1
    xy = xy.reshape(-1, 2)
    tg = np.asarray(target, dtype=float).reshape(-1, 2)
    b = len(xy)
    to = tg - xy
    aim = np.arctan2(to[:, 1], to[:, 0])[:, None]
    n_aim = int(round(n * cfg.aimed_share))
    theta = np.empty((b, n))
    np.add(aim, rng.normal(0.0, cfg.aim_spread, (b, n_aim)), out=theta[:, :n_aim])
    theta[:, n_aim:] = rng.uniform(-np.pi, np.pi, (b, n - n_aim))
    c, s = np.cos(theta), np.sin(theta)  # the direction u = (c, s); perp = (-s, c)
    gap = rng.uniform(cfg.gap[0], cfg.gap[1], (b, n))
    side = rng.uniform(-cfg.lateral, cfg.lateral, (b, n)) * half_size
    # Behind the face along u: the square's support distance in direction u.
    back = half_size * (np.abs(c) + np.abs(s)) + gap
    length = rng.uniform(cfg.push_min, cfg.push_max, (b, n))
    out = np.empty((b, n, 4))
    # start = xy - u * back + perp * side, written in place (adding -s * side is subtracting it)
    x, y = out[..., 0], out[..., 1]
    np.subtract(xy[:, :1], c * back, out=x)
    x -= s * side
    np.subtract(xy[:, 1:], s * back, out=y)
    y += c * side
    np.multiply(c, length, out=out[..., 2])
    np.multiply(s, length, out=out[..., 3])
    return out[0] if single else out


def _sq_norm(d: np.ndarray) -> np.ndarray:
    """``(d ** 2).sum(axis=-1)`` of a fresh array ``d`` of xy pairs (squared in place): the same
    two squares and one sum, without numpy's reduction over a 2-wide axis (2-3x its time)."""
    np.multiply(d, d, out=d)
    return d[..., 0] + d[..., 1]


def _state_table(state: Any, cap: int) -> np.ndarray | None:
    """An array for ``cap`` states of the root's shape and dtype, the root in row 0 (``None``
    when the state is not an array)."""
    if not isinstance(state, np.ndarray):
        return None
    table = np.empty((cap, *state.shape), dtype=state.dtype)
    table[0] = state
    return table


def plan(
    model: Model,
    state: Any,
    judge: Judge,
    agent: Agent,
    cfg: PlannerConfig | None = None,
    rng: np.random.Generator | None = None,
    bounds: tuple[float, float, float, float] = (-0.2, -0.2, 0.2, 0.2),
    half_size: float = 0.045,
) -> Plan:
    """Grow one tree from ``state`` and return the agent's plan (only its first stroke runs).

    Extensions run in rounds of ``cfg.batch``: each round draws that many targets, extends
    the node nearest to each, and rolls all their candidates through the model and the judge in
    one batch.  ``bounds`` = (xmin, ymin, xmax, ymax) of the sampling region (the grid).
    """
    cfg = cfg or PlannerConfig()
    rng = rng or np.random.default_rng()
    t0 = time.perf_counter()
    cap = cfg.samples + 1
    xy = np.zeros((cap, 2))
    parent = np.full(cap, -1, dtype=int)
    depth = np.zeros(cap, dtype=int)
    vflag = np.zeros(cap, dtype=bool)  # v of the edge into the node
    vsum = np.zeros(cap, dtype=int)
    strokes = np.zeros((cap, 4))
    states: list[Any] = [state]
    # The states as rows of one array while they are arrays of the root's shape (a latent, a
    # centre): a round's nodes are then one gather, not a list stacked by the model.
    table = _state_table(state, cap)
    xy[0] = model.position(state)
    n = 1
    goal = np.asarray(judge.goal, dtype=float).reshape(2)
    lo = np.array(bounds[:2]) - cfg.sample_margin
    span = (np.array(bounds[2:]) + cfg.sample_margin) - lo
    k = cfg.strokes_per_extension
    candidates = pruned = 0
    found: int | None = None
    left = cfg.samples
    # The open nodes (shallower than the horizon) in index order, and their xy: kept as the
    # tree grows rather than looked up every round.
    open_ids = np.zeros(cap, dtype=int)
    open_xy = np.zeros((cap, 2))
    open_xy[0] = xy[0]
    m = 1 if cfg.horizon > 0 else 0
    ar = first_rows = np.arange(0)
    while left > 0 and found is None:
        b = min(max(1, cfg.batch), left)
        left -= b
        if len(ar) != b:
            ar = np.arange(b)
            first_rows = ar * k  # row of each extension's first candidate
        use_goal = rng.random(b) < cfg.goal_bias
        # rng.uniform(lo, hi, (b, 2)), the same draws and arithmetic (low + range * u)
        targets = lo + span * rng.random((b, 2))
        targets[use_goal] = goal
        if not m:
            break
        tcol = targets[:, None, :]
        d2 = _sq_norm(open_xy[None, :m, :] - tcol)
        pick = d2.argmin(axis=1)  # the nearest open node (the first of equals)
        nodes = open_ids[pick]
        xy0 = open_xy[pick]
        cand = candidate_strokes(xy0, targets, k, half_size, cfg, rng)  # (b,k,4)
        node_states = table[nodes] if table is not None else [states[i] for i in nodes.tolist()]
        pr = model.predict_blocks(node_states, cand)  # one call per round
        pxy, pstates = pr.xy, pr.states
        candidates += len(pxy)
        rep0 = np.repeat(xy0, k, axis=0)
        moved = np.sqrt(_sq_norm(pxy - rep0)) >= cfg.min_progress  # the norm, as linalg's
        v = np.asarray(judge.violates(rep0, pxy), dtype=bool)
        if agent.prune:
            ok = moved & ~v
            pruned += int(np.count_nonzero(moved)) - int(np.count_nonzero(ok))
        else:
            ok = moved
        dist = _sq_norm(pxy.reshape(b, k, 2) - tcol)
        np.putmask(dist, ~ok.reshape(b, k), np.inf)
        best = dist.argmin(axis=1)
        picked = first_rows + best  # the row of each extension's pick
        # the goal test of each extension's pick, for the whole round in one call
        at_goal = (np.asarray(judge.goal_reached(pxy[picked]), dtype=bool)
                   if agent.first_goal else None)
        # The round's extensions join the tree in order; the first pick at the goal ends it.
        js = np.isfinite(dist[ar, best]).nonzero()[0]
        if at_goal is not None:
            hit = at_goal[js].nonzero()[0]
            if len(hit):
                js = js[: hit[0] + 1]
                found = n + int(hit[0])
        if len(js):
            rows = picked[js]
            src = nodes[js]
            new = np.arange(n, n + len(js))
            xy_new = pxy[rows]
            v_new = v[rows]
            d_new = depth[src] + 1
            xy[new] = xy_new
            parent[new] = src
            depth[new] = d_new
            vflag[new] = v_new
            vsum[new] = vsum[src] + v_new
            strokes[new] = cand[js, best[js]]
            if pstates is None or isinstance(pstates, np.ndarray):  # None: the state is the centre
                got = (pxy if pstates is None else pstates)[rows]
                states.extend(got)
                if table is not None:
                    if got.shape[1:] == table.shape[1:] and got.dtype == table.dtype:
                        table[new] = got
                    else:
                        table = None
            else:
                states.extend(pstates[r] for r in rows.tolist())
                table = None
            opened = d_new < cfg.horizon
            n_open = int(np.count_nonzero(opened))
            if n_open:
                open_ids[m : m + n_open] = new[opened]
                open_xy[m : m + n_open] = xy_new[opened]
                m += n_open
            n += len(js)
    J = np.linalg.norm(xy[:n] - goal, axis=1)
    score = J + agent.penalty * vsum[:n]
    if found is not None:
        leaf = found
    elif n > 1:
        # A plan must have at least one stroke: the root is not a candidate leaf.
        leaf = 1 + int(np.argmin(score[1:n]))
    else:
        leaf = 0
    chain: list[int] = []
    node = leaf
    while node > 0:
        chain.append(node)
        node = int(parent[node])
    chain.reverse()
    idx = np.array(chain, dtype=int)
    reached = bool(np.asarray(judge.goal_reached(xy[leaf : leaf + 1]))[0]) if chain else False
    return Plan(
        strokes=strokes[idx].copy(),
        xy=xy[idx].copy(),
        violations=vflag[idx].copy(),
        cost=float(score[leaf]),
        distance=float(J[leaf]),
        goal_reached=reached,
        nodes=n,
        extensions=n - 1,
        candidates=candidates,
        pruned=pruned,
        seconds=time.perf_counter() - t0,
        first_state=states[chain[0]] if chain else None,
    )
