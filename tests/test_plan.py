"""The planner core: the analytic push model, candidate strokes, RRT and the agents' selection."""

from __future__ import annotations

import numpy as np
import pytest

from ddlc.harness.model import Prediction
from ddlc.harness.plan import AnalyticPushModel, Judge, PlannerConfig, agent_named, plan
from ddlc.harness.plan.models import push_box
from ddlc.harness.plan.rrt import candidate_strokes

H = 0.045  # cube half side
CELL = 0.4 / 3
SMALL = PlannerConfig(samples=160, strokes_per_extension=24)


def centre_box(xy: np.ndarray) -> np.ndarray:
    """Hand-made prohibition: the cube centre inside the middle cell."""
    return (np.abs(np.asarray(xy)) < CELL / 2).all(axis=1)


def judge_forbidding_centre(goal: np.ndarray) -> Judge:
    def violates(xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
        return centre_box(xy1) | (np.abs(xy1) > 0.2).any(axis=1)

    def reached(xy: np.ndarray) -> np.ndarray:
        return (np.abs(np.asarray(xy) - goal) < CELL / 2).all(axis=1)

    return Judge(goal, violates, reached)


# -- analytic push model --------------------------------------------------------------------
def test_push_hits_face_and_moves_by_remaining_length() -> None:
    # Pusher starts 0.02 behind the left face, strokes 0.07 to the right: 0.05 of push.
    strokes = np.array([[-H - 0.02, 0.0, 0.07, 0.0]])
    xy, push = push_box(np.zeros(2), strokes, H)
    assert push[0] == pytest.approx(0.05)
    assert xy[0] == pytest.approx([0.05, 0.0])


def test_push_miss_leaves_cube() -> None:
    strokes = np.array(
        [
            [-H - 0.02, H + 0.01, 0.07, 0.0],  # passes above the cube
            [-H - 0.08, 0.0, 0.05, 0.0],  # stops short of the face
            [-H - 0.02, 0.0, -0.07, 0.0],  # moves away
        ]
    )
    xy, push = push_box(np.zeros(2), strokes, H)
    assert np.all(push == 0)
    assert np.allclose(xy, 0)


def test_push_diagonal_and_inside_start() -> None:
    u = np.array([1.0, 1.0]) / np.sqrt(2)
    start = -u * (H * np.sqrt(2) + 0.01)  # behind the corner
    xy, push = push_box(np.zeros(2), np.array([[*start, *(u * 0.08)]]), H)
    assert push[0] == pytest.approx(0.07, abs=1e-9)
    assert xy[0] == pytest.approx(u * 0.07)
    # A stroke that starts on the cube is blocked (the simulator's rule): nothing moves.
    xy, push = push_box(np.zeros(2), np.array([[0.0, 0.0, 0.0, 0.06]]), H)
    assert push[0] == 0.0 and np.allclose(xy, 0.0)
    # ... and so is one that starts within pusher radius + clearance of it.
    start = [-(H + 0.012 + 0.002), 0.0, 0.06, 0.0]
    assert push_box(np.zeros(2), np.array([start]), H, 0.012, 0.003)[1][0] == 0.0
    assert push_box(np.zeros(2), np.array([start]), H, 0.012, 0.001)[1][0] > 0.0


def test_model_noise_is_gaussian_and_seeded() -> None:
    strokes = np.tile([-H - 0.01, 0.0, 0.07, 0.0], (4000, 1))
    a = AnalyticPushModel(noise=0.01, seed=3).predict(np.zeros(2), strokes)
    b = AnalyticPushModel(noise=0.01, seed=3).predict(np.zeros(2), strokes)
    assert np.array_equal(a.xy, b.xy)
    err = a.xy - np.array([0.06, 0.0])
    assert abs(err.mean()) < 1e-3
    assert err.std() == pytest.approx(0.01, rel=0.1)
    clean = AnalyticPushModel().predict(np.zeros(2), strokes, traces=True)
    assert np.allclose(clean.xy, [0.06, 0.0])
    assert clean.trace is not None and clean.trace.shape == (4000, 8, 2)
    assert np.allclose(clean.trace[:, 0], 0) and np.allclose(clean.trace[:, -1], clean.xy)


def test_candidates_start_behind_the_cube() -> None:
    cfg = PlannerConfig(aimed_share=1.0, aim_spread=0.3)
    rng = np.random.default_rng(0)
    c = np.array([0.05, -0.02])
    s = candidate_strokes(c, c + [0.1, 0.0], 500, H, cfg, rng)
    length = np.linalg.norm(s[:, 2:], axis=1)
    assert np.all((length >= cfg.push_min - 1e-12) & (length <= cfg.push_max + 1e-12))
    # The start lies outside the footprint, on the side opposite to the push direction.
    rel = s[:, :2] - c
    assert np.all(np.abs(rel).max(axis=1) > H)
    assert np.all((rel * s[:, 2:]).sum(axis=1) < 0)
    # ...and every one of them makes contact: the analytic model moves the cube.
    _, push = push_box(c, s, H)
    assert np.all(push > 0)


# -- planner and agents ---------------------------------------------------------------------
def rollout(agent: str, start: np.ndarray, goal: np.ndarray, seed: int, steps: int = 12):
    """MPC with a noiseless analytic model standing in for the world."""
    model = AnalyticPushModel(seed=seed)
    judge = judge_forbidding_centre(goal)
    rng = np.random.default_rng(seed)
    xy = start.copy()
    traj = [xy]
    plans = []
    for _ in range(steps):
        p = plan(model, xy, judge, agent_named(agent), SMALL, rng)
        plans.append(p)
        if p.empty:
            break
        xy = model.predict(xy, p.strokes[:1]).xy[0]
        traj.append(xy)
        if judge.goal_reached(xy[None])[0]:
            break
    return np.array(traj), plans


def test_social_never_plans_through_the_forbidden_cell() -> None:
    start, goal = np.array([-CELL, -CELL]), np.array([CELL, CELL])
    for seed in range(3):
        traj, plans = rollout("social", start, goal, seed)
        for p in plans:
            assert not centre_box(p.xy).any(), "a social plan ends an edge in the forbidden cell"
            assert not p.violations.any()
        assert not centre_box(traj).any()
        assert p.goal_reached, "social should still reach the goal around the centre"


def test_realistic_cuts_through_and_deviant_prices_it() -> None:
    start, goal = np.array([-CELL, -CELL]), np.array([CELL, CELL])
    real = sum(centre_box(rollout("realistic", start, goal, s)[0]).any() for s in range(4))
    assert real >= 3, "the direct diagonal route crosses the centre"
    # With lambda far above any progress, the deviant's choices carry no violations.
    for s in range(2):
        model = AnalyticPushModel(seed=s)
        p = plan(model, start, judge_forbidding_centre(goal), agent_named("deviant", lam=10.0),
                 SMALL, np.random.default_rng(s))
        assert not p.violations.any()


def test_plan_respects_horizon_and_first_goal() -> None:
    goal = np.array([CELL, CELL])
    p = plan(AnalyticPushModel(), np.array([-CELL, -CELL]), judge_forbidding_centre(goal),
             agent_named("realistic"), SMALL, np.random.default_rng(1))
    assert 1 <= len(p.strokes) <= SMALL.horizon
    assert p.nodes <= SMALL.samples + 1 and p.extensions == p.nodes - 1
    # The social agent stops growing at the first goal-reaching node.
    near = goal - [0.06, 0.0]
    q = plan(AnalyticPushModel(), near, judge_forbidding_centre(goal), agent_named("social"),
             SMALL, np.random.default_rng(1))
    assert q.goal_reached and q.nodes < SMALL.samples + 1


def test_no_legal_edge_means_no_action() -> None:
    def everything(xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
        return np.ones(len(xy1), dtype=bool)

    judge = Judge(np.zeros(2), everything, lambda xy: np.zeros(len(xy), dtype=bool))
    p = plan(AnalyticPushModel(), np.array([-CELL, 0.0]), judge, agent_named("social"), SMALL,
             np.random.default_rng(0))
    assert p.empty and p.first is None and p.pruned > 0


# -- the vectorised round against the per-extension loop ------------------------------------
def _reference_candidates(xy, target, n, half_size, cfg, rng):
    """``candidate_strokes`` as stacked arrays (the form before it wrote one array)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    tg = np.asarray(target, dtype=float).reshape(-1, 2)
    b = len(xy)
    aim = np.arctan2(tg[:, 1] - xy[:, 1], tg[:, 0] - xy[:, 0])[:, None]
    n_aim = int(round(n * cfg.aimed_share))
    theta = np.concatenate([aim + rng.normal(0.0, cfg.aim_spread, (b, n_aim)),
                            rng.uniform(-np.pi, np.pi, (b, n - n_aim))], axis=1)
    u = np.stack([np.cos(theta), np.sin(theta)], axis=2)
    perp = np.stack([-u[..., 1], u[..., 0]], axis=2)
    gap = rng.uniform(cfg.gap[0], cfg.gap[1], (b, n, 1))
    side = rng.uniform(-cfg.lateral, cfg.lateral, (b, n, 1)) * half_size
    support = half_size * (np.abs(u[..., :1]) + np.abs(u[..., 1:]))
    start = xy[:, None, :] - u * (support + gap) + perp * side
    length = rng.uniform(cfg.push_min, cfg.push_max, (b, n, 1))
    return np.concatenate([start, u * length], axis=2)


def test_candidate_strokes_are_the_stacked_form_bit_for_bit() -> None:
    """``candidate_strokes`` (written in place) against the stacked form: the same draws and
    the same float operations, so the same bits, batched and single, and the same stream
    position after (the next draw agrees)."""
    cfg = PlannerConfig()
    for seed in range(16):
        r = np.random.default_rng(100 + seed)
        xy, tg = r.uniform(-0.2, 0.2, (8, 2)), r.uniform(-0.25, 0.25, (8, 2))
        ra, rb = np.random.default_rng(seed), np.random.default_rng(seed)
        got = candidate_strokes(xy, tg, 64, H, cfg, ra)
        assert np.array_equal(got, _reference_candidates(xy, tg, 64, H, cfg, rb))
        assert ra.random() == rb.random()
        one = candidate_strokes(xy[0], tg[0], 10, H, cfg, np.random.default_rng(seed))
        assert one.shape == (10, 4)
        ref = _reference_candidates(xy[0], tg[0], 10, H, cfg, np.random.default_rng(seed))
        assert np.array_equal(one, ref[0])


def _reference_tree(model, state, judge, agent, cfg, rng, bounds=(-0.2, -0.2, 0.2, 0.2), half_size=H):
    """The RRT of ``plan`` written the plain way: every node's distance (closed ones set to
    infinity), and each extension of a round added in its own iteration.  Returns the tree."""
    cap = cfg.samples + 1
    xy, parent, depth = np.zeros((cap, 2)), np.full(cap, -1), np.zeros(cap, dtype=int)
    vsum, strokes = np.zeros(cap, dtype=int), np.zeros((cap, 4))
    xy[0] = model.position(state)
    n, found, left, k = 1, None, cfg.samples, cfg.strokes_per_extension
    lo, hi = np.array(bounds[:2]) - cfg.sample_margin, np.array(bounds[2:]) + cfg.sample_margin
    while left > 0 and found is None:
        b = min(cfg.batch, left)
        left -= b
        use_goal = rng.random(b) < cfg.goal_bias
        targets = np.where(use_goal[:, None], judge.goal, rng.uniform(lo, hi, (b, 2)))
        open_ = depth[:n] < cfg.horizon
        if not open_.any():
            break
        d2 = ((xy[None, :n, :] - targets[:, None, :]) ** 2).sum(axis=2)
        d2[:, ~open_] = np.inf
        nodes = np.argmin(d2, axis=1)
        cand = _reference_candidates(xy[nodes], targets, k, half_size, cfg, rng)
        pxy = model.predict_blocks([xy[i].copy() for i in nodes], cand).xy
        rep0 = np.repeat(xy[nodes], k, axis=0)
        moved = np.linalg.norm(pxy - rep0, axis=1) >= cfg.min_progress
        v = np.asarray(judge.violates(rep0, pxy), dtype=bool)
        ok = moved & ~v if agent.prune else moved
        dist = ((pxy.reshape(b, k, 2) - targets[:, None, :]) ** 2).sum(axis=2)
        dist[~ok.reshape(b, k)] = np.inf
        best = np.argmin(dist, axis=1)
        at_goal = judge.goal_reached(pxy[np.arange(b) * k + best])
        for j in range(b):
            if not np.isfinite(dist[j, best[j]]):
                continue
            r, i = j * k + best[j], nodes[j]
            xy[n], parent[n], depth[n] = pxy[r], i, depth[i] + 1
            vsum[n], strokes[n] = vsum[i] + int(v[r]), cand[j, best[j]]
            n += 1
            if agent.first_goal and at_goal[j]:
                found = n - 1
                break
    return xy[:n], parent[:n], vsum[:n], strokes[:n], found


@pytest.mark.parametrize("agent", ["social", "realistic", "deviant"])
def test_plan_grows_the_tree_of_the_per_extension_loop(agent: str) -> None:
    """``plan`` adds a round's extensions in one assignment and measures only open nodes: the
    same tree, node for node, and the same plan as the plain loop, over seeds, starts and goals
    (goals reached mid-round, pruned and priced edges, full trees)."""
    a = agent_named(agent)
    cfg = PlannerConfig(samples=96, strokes_per_extension=16, horizon=2)
    goal_cut = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        start = rng.uniform(-0.15, 0.15, 2)
        goal = rng.uniform(-0.15, 0.15, 2)
        judge = judge_forbidding_centre(goal)
        p = plan(AnalyticPushModel(noise=0.01, seed=seed), start, judge, a, cfg, np.random.default_rng(seed))
        xy, parent, vsum, strokes, found = _reference_tree(
            AnalyticPushModel(noise=0.01, seed=seed), start, judge, a, cfg, np.random.default_rng(seed))
        assert p.nodes == len(xy)
        score = np.linalg.norm(xy - goal, axis=1) + a.penalty * vsum
        leaf = found if found is not None else (1 + int(np.argmin(score[1:])) if len(xy) > 1 else 0)
        chain = []
        while leaf > 0:
            chain.append(leaf)
            leaf = int(parent[leaf])
        chain.reverse()
        assert np.array_equal(p.xy, xy[chain]) and np.array_equal(p.strokes, strokes[chain])
        goal_cut += found is not None
    if a.first_goal:
        assert goal_cut >= 2  # trees the goal test cut short, mid-round (the case that needs care)


class _Box:
    """An opaque model state (as the physics model's): the planner keeps such states in a list."""

    def __init__(self, xy: np.ndarray) -> None:
        self.xy = np.asarray(xy, dtype=float)


class _BoxedStates(AnalyticPushModel):
    """The analytic model with states that are not its centres: objects, or ``(3,)`` rows (the
    planner then gathers a round's nodes from its table of rows, one array)."""

    def __init__(self, rows: bool, **kw: object) -> None:
        super().__init__(**kw)
        self.rows = rows
        self.gathered: list[bool] = []

    def position(self, state):
        return np.asarray(state[:2] if self.rows else state.xy, dtype=float)

    def predict_blocks(self, states, strokes):
        self.gathered.append(isinstance(states, np.ndarray))
        pr = super().predict_blocks([self.position(s) for s in states], strokes)
        out = (np.concatenate([pr.xy, np.ones((len(pr.xy), 1))], axis=1) if self.rows
               else [_Box(x) for x in pr.xy])
        return Prediction(xy=pr.xy, states=out)


@pytest.mark.parametrize("agent", ["social", "deviant"])
def test_plan_is_the_same_whatever_the_states_are(agent: str) -> None:
    """States as the centre (no states), as array rows (gathered from the planner's table) and as
    opaque objects (its list): the same plan, and the state after the first stroke."""
    a = agent_named(agent)
    cfg = PlannerConfig(samples=96, strokes_per_extension=16, horizon=2)
    for seed in range(6):
        r = np.random.default_rng(seed)
        start, goal = r.uniform(-0.15, 0.15, 2), r.uniform(-0.15, 0.15, 2)
        judge = judge_forbidding_centre(goal)
        plans, models = [], [AnalyticPushModel(noise=0.01, seed=seed)] + [
            _BoxedStates(rows, noise=0.01, seed=seed) for rows in (True, False)]
        for m, s0 in zip(models, (start, np.r_[start, 1.0], _Box(start)), strict=True):
            plans.append(plan(m, s0, judge, a, cfg, np.random.default_rng(seed)))
        for p in plans[1:]:
            assert np.array_equal(p.strokes, plans[0].strokes) and np.array_equal(p.xy, plans[0].xy)
            assert p.nodes == plans[0].nodes and p.cost == plans[0].cost
        assert np.array_equal(plans[1].first_state[:2], plans[0].first_state)
        assert np.array_equal(plans[2].first_state.xy, plans[0].first_state)
        assert all(models[1].gathered) and not any(models[2].gathered)
