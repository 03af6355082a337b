"""Margin-aware pruning (issue 22, item 4): the rest margin against dense sampling, the judge,
and the run identity."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import ddlc
from ddlc.errors import DdlcError
from ddlc.harness.plan.agents import agent_named
from ddlc.harness.plan.legal import LegalLayer, judge_for
from ddlc.lower.interpret import load_interpretation
from ddlc.lower.margin import box_distances, rest_margin
from ddlc.lower.world_file import load_world

ROOT = Path(__file__).resolve().parents[1]
WORLD = load_world()
LAW = ddlc.load_lawset("lawsets/paper.ddl")


def _facts(sign: str, cell: int = 0) -> list[str]:
    return ["cube", "goal_cell(8)", f"in_cell({cell})", f"occupies({cell})", f"sign({sign})",
            "start_cell(0)", f"visited({cell})"]


def _cs(interp: str, sign: str = "white", cushion: float | None = None):
    layer = LegalLayer(LAW, load_interpretation(interp, cushion=cushion), WORLD)
    return layer.decide(0, _facts(sign)).constraints


def _clear(cs, xy: np.ndarray) -> np.ndarray:
    """The obstacle part of ``cs.state_valid``: the rest pose enters no forbidden region."""
    return ~np.any([o.cspace.contains_interior(xy) for o in cs.obstacles], axis=0) if cs.obstacles else (
        np.ones(len(xy), dtype=bool))


def _poses(n: int, seed: int = 0) -> np.ndarray:
    x0, y0, x1, y1 = WORLD.bounds
    return np.random.default_rng(seed).uniform([x0 - 0.02, y0 - 0.02], [x1 + 0.02, y1 + 0.02], (n, 2))


@pytest.mark.parametrize(("interp", "sign", "cushion"), [
    ("footprint-at-rest", "white", None), ("footprint-at-rest", "white", 0.02),
    ("center-at-rest", "white", None), ("footprint-at-rest", "green", None),
])
def test_rest_margin_against_dense_rings(interp, sign, cushion):
    """No pose inside an obstacle lies nearer than the margin, and one lies just beyond it."""
    cs = _cs(interp, sign, cushion)
    p = _poses(300)
    m = rest_margin(cs, p)
    clear = _clear(cs, p)
    assert np.all(m[~clear] == 0) and np.all(m >= 0)
    if not cs.obstacles:  # a green sign licenses the centre: nothing to keep away from
        assert np.isinf(m).all()
        return
    a = np.linspace(0.0, 2 * math.pi, 4096, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a)], axis=1)
    checked = 0
    for pi, mi in zip(p[clear], m[clear], strict=True):
        assert 0 < mi < 1
        for r in np.linspace(0.0, mi * (1 - 1e-6), 12):
            assert _clear(cs, pi + r * ring).all()
        assert not _clear(cs, pi + (mi + 1e-3) * ring).all()  # a corner: a thin arc
        checked += 1
    assert checked > 100, checked


def test_margin_prunes_the_cushion_with_rounded_corners():
    """On a box world, {margin < M} is the δ = M cushion's rejection with its corners rounded."""
    M = 0.03
    plain, cushioned = _cs("footprint-at-rest"), _cs("footprint-at-rest", cushion=M)
    p = _poses(20_000, seed=1)
    by_margin = rest_margin(plain, p) < M
    by_cushion = ~_clear(cushioned, p)
    assert not (by_margin & ~by_cushion).any()  # a subset: the Euclidean ball is in the square
    corners = by_cushion & ~by_margin
    assert corners.any() and corners.mean() < 0.05  # only near the obstacles' corners


def test_judge_prunes_by_margin_for_pruning_agents_only():
    cs = _cs("footprint-at-rest")
    p = _poses(2000, seed=2)
    p0 = np.zeros_like(p)
    goal = WORLD.cell_center(8)
    reached = lambda xy: WORLD.cell_of(xy) == 8  # noqa: E731
    social, deviant = agent_named("social"), agent_named("deviant")
    plain = judge_for(cs, "at_rest", social, goal, goal, reached).violates(p0, p)
    pruned = judge_for(cs, "at_rest", social, goal, goal, reached, margin=0.03).violates(p0, p)
    np.testing.assert_array_equal(pruned, plain | (rest_margin(cs, p) < 0.03))
    assert (pruned & ~plain).sum() > 50
    priced = judge_for(cs, "at_rest", deviant, goal, goal, reached, margin=0.03).violates(p0, p)
    np.testing.assert_array_equal(priced, plain)


def test_box_distances_broadcast():
    lo, hi = np.array([[0.0, 0.0], [2.0, -np.inf]]), np.array([[1.0, 1.0], [3.0, np.inf]])
    linf, l2, q = box_distances(np.array([[[2.0, 2.0]]]), lo, hi)
    np.testing.assert_allclose(linf, [[1.0, 0.0]])
    np.testing.assert_allclose(l2, [[math.sqrt(2), 0.0]])
    np.testing.assert_allclose(q[0, 0], [1.0, 1.0])


def test_margin_is_part_of_the_run_identity():
    from ddlc.harness.plan.experiment import RunConfig

    a = RunConfig(agent="social", interp="footprint-at-rest", margin=0.03).run_spec()
    assert a.margin == 0.03 and "margin0.03" in a.key()
    assert RunConfig(agent="social", margin=0.0).run_spec() == RunConfig(agent="social").run_spec()
    # the deviant never prunes: the option does not apply, so it is not in its identity
    assert RunConfig(agent="deviant", margin=0.03).run_spec().margin is None
    with pytest.raises(DdlcError, match="--margin"):
        RunConfig(agent="social", margin=-1.0)


def test_the_sweep_has_a_margin_axis():
    from ddlc.experiments.sweep import load_spec

    spec = load_spec(ROOT / "sim" / "sweeps" / "margin.toml")
    logs = sorted(spec.units)
    assert len(logs) == 3 and any("margin0.033" in x for x in logs) and any("d0.033" in x for x in logs)
    assert sorted(str(u.cfg.margin) for u in spec.units.values()) == ["0.033", "None", "None"]
    assert all(len(u.episodes) == 200 for u in spec.units.values())
