"""Properties of lowering and of the vectorised checks (hypothesis)."""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.lower.compile import lower
from ddlc.lower.cspace import Region
from ddlc.lower.interpret import load_interpretation
from ddlc.lower.world_file import load_world
from ddlc.reason.conclusions import Conclusions, Semantics

WORLD = load_world()
H = WORLD.half_size


def _concl(forbidden: list[str]) -> Conclusions:
    rules, proved, by = [], {}, {}
    for i, lit in enumerate(forbidden):
        label = f"F{i}"
        rules.append(GRule(label, label, Kind.DEFEASIBLE, "O", (GBody(GLit("cube")),),
                           (GLit.of(lit),)))
        proved[f"[O]{lit}"] = frozenset({"+d"})
        by[("+d", f"[O]{lit}")] = label
    return Conclusions("test", Semantics(), Theory(rules=tuple(rules)), proved, by)


LAW = _concl(["~in_cell(4)", "~in_cell(2)", "~in_yellow_cell", "~off_grid"])
coord = st.floats(-0.26, 0.26, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)
trajectory = st.lists(point, min_size=1, max_size=6).map(lambda p: np.array(p, dtype=float))
cushion = st.floats(0.0, 0.06, allow_nan=False)
traces = st.integers(0, 3)
FAST = settings(max_examples=120, deadline=None)


def _keys(cs, traj, substeps=None) -> set[tuple[int, str]]:  # type: ignore[no-untyped-def]
    return {(v.step, v.literal) for v in cs.violations(traj, substeps)}


def _substeps(traj: np.ndarray, k: int, seed: int) -> list[np.ndarray] | None:
    if k == 0 or len(traj) < 2:
        return None
    rng = np.random.default_rng(seed)
    return [rng.uniform(-0.25, 0.25, size=(k, 2)) for _ in range(len(traj) - 1)]


@FAST
@given(trajectory, cushion, st.sampled_from(["at_rest", "full_path"]), traces, st.integers(0, 99))
def test_footprint_violations_contain_center(traj, d, timing, k, seed) -> None:  # type: ignore[no-untyped-def]
    t = timing.replace("_", "-")
    sub = _substeps(traj, k, seed)
    center = lower(LAW, load_interpretation(f"center-{t}", cushion=d), WORLD)
    foot = lower(LAW, load_interpretation(f"footprint-{t}", cushion=d), WORLD)
    assert _keys(center, traj, sub) <= _keys(foot, traj, sub)


@FAST
@given(trajectory, cushion, st.sampled_from(["center", "footprint"]), traces, st.integers(0, 99))
def test_full_path_contains_at_rest(traj, d, body, k, seed) -> None:  # type: ignore[no-untyped-def]
    sub = _substeps(traj, k, seed)
    rest = lower(LAW, load_interpretation(f"{body}-at-rest", cushion=d), WORLD)
    full = lower(LAW, load_interpretation(f"{body}-full-path", cushion=d), WORLD)
    assert _keys(rest, traj, sub) <= _keys(full, traj, sub)
    # and the sub-step trace only adds
    assert _keys(full, traj) <= _keys(full, traj, sub)


@FAST
@given(trajectory, cushion, cushion, st.sampled_from(
    ["center-at-rest", "center-full-path", "footprint-at-rest", "footprint-full-path"]))
def test_larger_cushion_more_violations(traj, d1, d2, name) -> None:  # type: ignore[no-untyped-def]
    d1, d2 = sorted((d1, d2))
    small = lower(LAW, load_interpretation(name, cushion=d1), WORLD)
    big = lower(LAW, load_interpretation(name, cushion=d2), WORLD)
    assert _keys(small, traj) <= _keys(big, traj)
    pts = traj
    assert np.all(big.state_valid(pts) <= small.state_valid(pts))


def _reference(margin: float, body: float) -> tuple[shapely.Geometry, shapely.Geometry]:
    """Obstacles and keep-in built independently with shapely's mitred buffer (the paper
    world shrinks the grid by the body margin only)."""
    cells = [4, 2, *WORLD.yellow_cells]
    obst = shapely.union_all([
        WORLD.cell_polygon(k).buffer(margin, join_style="mitre") if margin > 1e-12 else
        WORLD.cell_polygon(k) for k in cells])
    keep = WORLD.grid_polygon.buffer(-body, join_style="mitre") if body else \
        WORLD.grid_polygon
    return obst, keep


segs = arrays(np.float64, (40, 4), elements=coord)


@FAST
@given(segs, cushion, st.sampled_from(["center", "footprint"]))
def test_vectorised_checks_equal_shapely(s, d, body) -> None:  # type: ignore[no-untyped-def]
    cs = lower(LAW, load_interpretation(f"{body}-full-path", cushion=d), WORLD)
    obst, keep = _reference(cs.margin, H if body == "footprint" else 0.0)
    p0, p1 = s[:, :2], s[:, 2:]
    lines = shapely.linestrings(np.stack([p0, p1], axis=1))
    moving = np.any(p0 != p1, axis=1)
    # stay clear of exact tangencies, where float rounding decides either way
    with np.errstate(all="ignore"):
        assume(np.all(shapely.distance(lines[moving], obst.boundary) > 1e-9))
        assume(np.all(shapely.distance(lines[moving], keep.boundary) > 1e-9))
    ref_state = ~shapely.contains_xy(obst, p0[:, 0], p0[:, 1]) & shapely.intersects_xy(
        keep, p0[:, 0], p0[:, 1])
    np.testing.assert_array_equal(cs.state_valid(p0), ref_state)
    ref_seg = np.array([
        not shapely.relate_pattern(ln, obst, "T********") and keep.covers(ln) if m else ok
        for ln, m, ok in zip(lines, moving, ref_state, strict=True)])
    np.testing.assert_array_equal(cs.segment_valid(p0, p1), ref_seg)
    # the general-geometry code path agrees with the box fast path
    o = cs.obstacles[0]
    general = Region(_geom=o.cspace.geom)
    np.testing.assert_array_equal(general.segments_enter(p0, p1), o.cspace.segments_enter(p0, p1))


@FAST
@given(st.sampled_from([4, 2, 3, 5]), st.integers(0, 3), st.floats(1e-4, 0.02),
       st.floats(0.005, 0.05), cushion, st.sampled_from(["center", "footprint"]))
def test_corner_clip_is_caught(cell, corner, depth, reach, d, body) -> None:  # type: ignore[no-untyped-def]
    """A segment whose endpoints lie outside a dilated cell but which cuts its corner."""
    cs = lower(LAW, load_interpretation(f"{body}-full-path", cushion=d), WORLD)
    b = WORLD.cell_boxes[cell] + np.array([-1, -1, 1, 1]) * cs.margin  # type: ignore[index]
    box = Region.of_boxes(b)
    sx, sy = [(-1, -1), (1, -1), (1, 1), (-1, 1)][corner]
    cx, cy = (b[2] if sx > 0 else b[0]), (b[3] if sy > 0 else b[1])
    # a chord of the corner: on the line x·sx + y·sy = corner - depth, endpoints outside
    m = np.array([cx - sx * depth / 2, cy - sy * depth / 2])
    t = np.array([sx, -sy]) / np.hypot(1, 1)
    a, e = (m - (depth + reach) * t)[None], (m + (depth + reach) * t)[None]
    assert not box.contains_interior(a)[0] and not box.contains_interior(e)[0]
    assert box.contains_interior(m)[0]
    assert box.segments_enter(a, e)[0] and box.segments_enter(e, a)[0]
    assert not cs.segment_valid(a, e)[0]
    assert not cs.motion_valid(a, e)[0]


@FAST
@given(segs, cushion, st.sampled_from(["center", "footprint"]))
def test_motion_valid_relaxes_segment_valid_only_for_escapes(s, d, body) -> None:  # type: ignore[no-untyped-def]
    """Planning edges: every exactly valid segment is valid; the extra ones start inside an
    obstacle (or off the grid) and end at a valid pose."""
    cs = lower(LAW, load_interpretation(f"{body}-full-path", cushion=d), WORLD)
    p0, p1 = s[:, :2], s[:, 2:]
    exact, plan = cs.segment_valid(p0, p1), cs.motion_valid(p0, p1)
    assert np.all(plan >= exact)
    extra = plan & ~exact
    assert np.all(~cs.state_valid(p0[extra]))
    assert np.all(cs.state_valid(p1[extra]))
