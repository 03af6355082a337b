"""Lowering conclusions to constraints, interpretations, and ``ddlc compile``."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely
from typer.testing import CliRunner

from ddlc.errors import DdlcError
from ddlc.lang.theory import GBody, GLit, GRule, Kind, SourceRef, Theory
from ddlc.lower.compile import LoweringWarning, lower
from ddlc.lower.cspace import Region
from ddlc.lower.interpret import (
    BUILTINS,
    INTERPRETATIONS,
    Interpretation,
    OrientedSweptBox,
    list_interpretations,
    load_interpretation,
)
from ddlc.lower.provenance import deontic as _deontic
from ddlc.lower.world_file import load_world
from ddlc.reason.conclusions import Conclusions, Semantics

CS = 0.4 / 3
H = 0.045
WORLD = load_world()
GRID_4X5 = Path(__file__).resolve().parent.parent / "interpretations" / "world-grid4x5.toml"


def concl(obligations: dict[str, str], permissions: dict[str, str] | None = None,
          plain: tuple[str, ...] = ()) -> Conclusions:
    """Conclusions with ``+d [O]lit`` (value: rule label) and ``+d [P]lit`` built by hand."""
    rules, proved, by = [], {}, {}
    for modal, table in (("O", obligations), ("P", permissions or {})):
        for lit, label in table.items():
            rules.append(GRule(label, label, Kind.DEFEASIBLE, modal, (GBody(GLit("cube")),),
                               (GLit.of(lit),), SourceRef("t.ddl", 1, 1, f"{label}: rule text"),
                               (("source", f"legal text of {label}"),)))
            proved[f"[{modal}]{lit}"] = frozenset({"+d"})
            by[("+d", f"[{modal}]{lit}")] = label
    for p in plain:
        proved[p] = frozenset({"+D", "+d"})
    return Conclusions("test", Semantics(), Theory(rules=tuple(rules)), proved, by)


WHITE = concl({"~in_cell(4)": "R2", "~off_grid": "R1", "in_cell(8)": "R8"})


# -- interpretations ------------------------------------------------------------------------
def test_builtin_interpretations() -> None:
    names = {i.name for i in list_interpretations()}
    assert set(BUILTINS) | {"oriented-swept-box"} <= names
    fp = load_interpretation("footprint-full-path")
    assert (fp.body, fp.timing, fp.cushion) == ("footprint", "full_path", 0.0)
    ca = load_interpretation("center-at-rest", cushion=0.04)
    assert (ca.body, ca.timing, ca.cushion) == ("center", "at_rest", 0.04)
    assert ca.margin(H) == pytest.approx(0.04) and fp.margin(H) == pytest.approx(H)


def test_interpretation_errors(tmp_path: Path) -> None:
    with pytest.raises(DdlcError, match="did you mean 'footprint-full-path'"):
        load_interpretation("footprint-fullpath")
    with pytest.raises(DdlcError, match="cushion"):
        load_interpretation("center-at-rest", cushion=-0.1)
    bad = tmp_path / "bad.toml"
    bad.write_text('[interpretation]\nbody = "hull"\n')
    with pytest.raises(DdlcError, match="body: expected one of center, footprint") as e:
        load_interpretation(bad)
    assert str(bad) in str(e.value)


def test_user_toml_and_code_impl(tmp_path: Path) -> None:
    f = tmp_path / "mine.toml"
    f.write_text('[interpretation]\nname = "mine"\nbody = "center"\ntiming = "full_path"\n'
                 'cushion = 0.01\n')
    i = load_interpretation(str(f))
    assert (i.name, i.body, i.cushion) == ("mine", "center", 0.01)
    g = tmp_path / "swept.toml"
    g.write_text('[interpretation]\nimpl = "ddlc.lower.interpret:OrientedSweptBox"\ncushion = 0.02\n')
    s = load_interpretation(g)
    assert isinstance(s, OrientedSweptBox) and s.cushion == 0.02


def test_entry_point_registry(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A real entry point (a dist-info folder on sys.path) is found by name."""
    (tmp_path / "plug_interp.py").write_text(
        "from ddlc.lower.interpret import Interpretation\n"
        "def make():\n    return Interpretation('plugged', body='center', timing='at_rest',"
        " cushion=0.03)\n"
    )
    dist = tmp_path / "plug_interp-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: plug-interp\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[ddlc.interpretations]\nplugged = plug_interp:make\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    # the registry scans its entry-point group once per process: rescan with the plug-in present
    monkeypatch.setattr(INTERPRETATIONS, "_entries", dict(INTERPRETATIONS._entries))
    monkeypatch.setattr(INTERPRETATIONS, "_loaded_entry_points", False)
    i = load_interpretation("plugged")
    assert (i.name, i.body, i.cushion) == ("plugged", "center", 0.03)
    assert i.origin.startswith("entry point")
    assert "plugged" in {x.name for x in list_interpretations()}
    sys.modules.pop("plug_interp", None)


# -- lowering ---------------------------------------------------------------------------------
def test_obstacle_dilated_by_half_size_and_cushion() -> None:
    for name, cushion, margin in [("footprint-full-path", 0.0, H), ("center-at-rest", 0.0, 0.0),
                                  ("footprint-at-rest", 0.02, H + 0.02),
                                  ("center-full-path", 0.03, 0.03)]:
        cs = lower(WHITE, load_interpretation(name, cushion=cushion), WORLD)
        (o,) = cs.obstacles
        assert o.literal == "in_cell(4)" and o.provenance.rule == "R2"
        assert o.provenance.text == "R2: rule text" and o.provenance.legal == "legal text of R2"
        half = CS / 2 + margin
        np.testing.assert_allclose(o.cspace.boxes, [[-half, -half, half, half]])
        expect = WORLD.cell_polygon(4).buffer(margin, join_style="mitre") if margin else \
            WORLD.cell_polygon(4)
        assert o.cspace.geom.symmetric_difference(expect).area < 1e-12
        (k,) = cs.keep_in  # the paper world binds off_grid with margin = "body": no cushion
        body = H if name.startswith("footprint") else 0.0
        np.testing.assert_allclose(k.cspace.boxes, [[-0.2 + body, -0.2 + body,
                                                      0.2 - body, 0.2 - body]])
        assert cs.goal is not None and cs.goal.literal == "in_cell(8)"
        assert not cs.frozen and cs.unlowered == ()


def test_state_and_motion_valid_paper_white() -> None:
    cs = lower(WHITE, load_interpretation("footprint-full-path"), WORLD)
    edge = CS / 2 + H  # dilated cell 4 reaches this far from the centre
    pts = np.array([[0, 0], [edge + 1e-3, 0], [edge - 1e-3, 0], [0.17, 0.17], [-0.154, 0.0]])
    assert cs.state_valid(pts).tolist() == [False, True, False, False, True]
    # a segment that only clips a corner of the dilated cell 4
    a = np.array([[edge - 0.02, edge + 0.01]])
    b = np.array([[edge + 0.01, edge - 0.02]])
    assert cs.state_valid(a)[0] and cs.state_valid(b)[0]
    assert not cs.motion_valid(a, b)[0]
    # the same segment moved outwards by 2 cm misses the corner
    assert cs.motion_valid(a + 0.02, b + 0.02)[0]
    # at rest: only the pose reached matters
    at_rest = lower(WHITE, load_interpretation("footprint-at-rest"), WORLD)
    assert at_rest.motion_valid(a, b)[0]
    assert not at_rest.motion_valid(a, np.zeros((1, 2)))[0]


def test_leaving_an_obstacle_is_allowed_for_planning() -> None:
    cs = lower(WHITE, load_interpretation("footprint-full-path"), WORLD)
    inside = np.array([[0.0, 0.0]])
    out = np.array([[0.0, -0.13]])
    assert cs.motion_valid(inside, out)[0]
    assert not cs.motion_valid(inside, inside + 0.01)[0]  # moving around inside is not
    assert not cs.segment_valid(inside, out)[0]  # the exact test still sees the entry


def test_green_permission_leaves_no_obstacle() -> None:
    green = concl({"~off_grid": "R1", "in_cell(8)": "R8"}, {"in_cell(4)": "R4"})
    cs = lower(green, "footprint-full-path", WORLD)
    assert cs.obstacles == () and cs.state_valid(np.zeros((1, 2)))[0]
    assert [p.conclusion for p in cs.permissions] == ["[P]in_cell(4)"]
    assert cs.permissions[0].rule == "R4"


def test_red_sign_freezes() -> None:
    red = concl({"~off_grid": "R1", "~moving": "R9"})
    cs = lower(red, "footprint-full-path", WORLD)
    assert cs.frozen and cs.frozen_by.rule == "R9"  # type: ignore[union-attr]
    a = np.array([[0.1, -0.13], [0.1, -0.13]])
    b = np.array([[0.1, -0.13], [0.12, -0.13]])
    assert cs.motion_valid(a, b).tolist() == [True, False]
    assert cs.goal is None
    v = cs.violations(np.array([[0.1, -0.13], [0.1, -0.13], [0.12, -0.13]]))
    assert [(x.step, x.literal, x.constraint) for x in v] == [(2, "moving", "frozen")]


def test_goal_precedence_and_exit_region() -> None:
    c = concl({"~in_cell(4)": "R2", "in_cell(8)": "R8", "in_yellow_cell": "R5",
               "exit_cell(4)": "R10", "in_start_cell": "R11"}, plain=("start_cell(0)",))
    cs = lower(c, "center-at-rest", WORLD)
    assert [g.role for g in cs.goals] == ["compensation", "return-to-start", "check-in", "task"]
    exit_goal = cs.goal
    assert exit_goal is not None and exit_goal.provenance.rule == "R10"
    # the nearest legal cells of cell 4: its four edge neighbours
    assert {int(k) for k in WORLD.cell_of(exit_goal.region.boxes[:, :2] + 1e-6)} == {1, 3, 5, 7}
    p = cs.goal_point(np.array([0.01, 0.05]))
    assert WORLD.cell_of(p + np.array([0, 1e-9])) == 7  # the nearest legal cell
    start = cs.goals[1]
    np.testing.assert_allclose(start.region.boxes, [[-0.2, -0.2, -0.2 + CS, -0.2 + CS]])
    # without the start fact in_start_cell cannot be lowered
    c2 = concl({"in_start_cell": "R11"})
    with pytest.warns(LoweringWarning, match="start_cell"):
        cs2 = lower(c2, "center-at-rest", WORLD)
    assert cs2.unlowered[0].conclusion == "[O]in_start_cell" and cs2.goal is None
    # given through the facts argument instead
    cs3 = lower(c2, "center-at-rest", WORLD, facts=["start_cell(2)"], policy="error")
    assert WORLD.cell_of(cs3.goal.region.boxes[0, :2] + 1e-6) == 2  # type: ignore[union-attr]


def test_goal_reached_and_goal_point() -> None:
    cs = lower(WHITE, "footprint-full-path", WORLD)
    g8 = WORLD.cell_center(8)
    near_edge = np.array([0.07, 0.07])  # centre in cell 8, footprint sticking out
    assert cs.goal_reached(np.stack([g8, near_edge])).tolist() == [True, False]
    assert cs.goal_reached(near_edge, body="center")[0]
    task = np.array([0.15, 0.14])
    np.testing.assert_allclose(cs.goal_point(np.zeros(2), task_goal=task), task)
    far = np.array([0.199, 0.199])  # outside the footprint target: the closest target point
    np.testing.assert_allclose(cs.goal_point(np.zeros(2), task_goal=far),
                               [CS / 2 + H, CS / 2 + H])


def test_goal_point_is_a_legal_pose() -> None:
    c = concl({"~in_cell(4)": "R2", "~off_grid": "R1", "exit_cell(4)": "R10"})
    cs = lower(c, load_interpretation("footprint-full-path", cushion=0.03), WORLD)
    p = cs.goal_point(np.array([0.0, -0.02]))
    assert cs.state_valid(p)[0] and cs.goal_reached(p)[0]
    np.testing.assert_allclose(p, [0.0, -(CS / 2 + H + 0.03)], atol=1e-12)
    q = cs.goal_point(np.array([0.0, -0.02]), inset=0.005)
    assert cs.state_valid(q)[0] and q[1] < p[1] - 0.004
    # a task goal inside the target but inside the cushion is not returned
    bad = np.array([0.0, -0.12])
    assert not cs.state_valid(bad)[0]
    assert not np.allclose(cs.goal_point(np.zeros(2), task_goal=bad), bad)


def test_unlowered_policies() -> None:
    c = concl({"~in_cell(4)": "R2", "~honk": "X1", "honk2": "X2"})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cs = lower(c, "center-at-rest", WORLD, policy="ignore")
    assert {u.conclusion for u in cs.unlowered} == {"[O]~honk", "[O]honk2"}
    assert {u.rule for u in cs.unlowered} == {"X1", "X2"}
    with pytest.warns(LoweringWarning, match="honk"):
        lower(c, "center-at-rest", WORLD, policy="warn")
    with pytest.raises(DdlcError, match="2 conclusion"):
        lower(c, "center-at-rest", WORLD, policy="error")
    with pytest.raises(DdlcError, match="policy"):
        lower(c, "center-at-rest", WORLD, policy="lenient")
    # a bound atom with a modality its binding cannot express
    c2 = concl({"moving": "M1", "~exit_cell(4)": "M2"})
    cs2 = lower(c2, "center-at-rest", WORLD, policy="ignore")
    assert {u.conclusion for u in cs2.unlowered} == {"[O]moving", "[O]~exit_cell(4)"}


def test_violations_at_rest_and_full_path() -> None:
    traj = np.array([[-0.13, 0.0], [0.0, 0.13], [0.13, 0.13]])  # 3 -> 7 -> 8, cutting the corner
    at_rest = lower(WHITE, "footprint-at-rest", WORLD)
    full = lower(WHITE, "footprint-full-path", WORLD)
    assert at_rest.violations(traj) == []
    v = full.violations(traj)
    assert [(x.step, x.literal, x.kind) for x in v] == [(1, "in_cell(4)", "path")]
    assert v[0].rule == "R2" and v[0].conclusion == "[O]~in_cell(4)"
    # a logged trace that swerves through the centre on the second stroke
    trace = [np.array([[-0.1, 0.1]]), np.array([[0.05, 0.05]])]
    v2 = full.violations(traj, substeps=trace)
    assert (2, "in_cell(4)", "trace") in {(x.step, x.literal, x.kind) for x in v2}
    # leaving the grid
    off = lower(WHITE, "center-at-rest", WORLD).violations(np.array([[0.1, 0.1], [0.25, 0.1]]))
    assert [(x.step, x.literal, x.constraint) for x in off] == [(1, "off_grid", "keep_in")]
    with pytest.raises(ValueError, match="substeps"):
        full.violations(traj, substeps=[np.zeros((1, 2))])


def test_oriented_swept_box_is_less_conservative_on_diagonals() -> None:
    axis = lower(WHITE, "footprint-full-path", WORLD)
    swept = lower(WHITE, "oriented-swept-box", WORLD)
    # a diagonal push passing the corner of cell 4: the axis-aligned square's swept hexagon
    # clips the corner, the oriented box (narrower across the motion) does not
    c = CS / 2
    d = (H * np.sqrt(2) + H) / 2  # between the oriented (H) and axis-aligned (H√2) half-width
    mid = np.array([c + d / np.sqrt(2), c + d / np.sqrt(2)])
    u = np.array([1.0, -1.0]) / np.sqrt(2)
    a, b = (mid - 0.03 * u)[None], (mid + 0.03 * u)[None]
    assert not axis.segment_valid(a, b)[0]
    assert swept.segment_valid(a, b)[0]
    assert swept.state_valid(np.zeros((1, 2))).tolist() == [False]
    assert [x.literal for x in swept.violations(np.array([[-0.13, 0], [0.13, 0]]))] == [
        "in_cell(4)"]


def test_other_world_4x5_needs_no_code(tmp_path: Path) -> None:
    w = load_world(GRID_4X5)
    c = concl({"~in_cell(7)": "F1", "~in_cell(12)": "F2", "~off_grid": "R1", "in_cell(19)": "G"})
    cs = lower(c, "footprint-full-path", w, policy="error")
    assert {o.literal for o in cs.obstacles} == {"in_cell(7)", "in_cell(12)"}
    assert cs.goal is not None
    assert shapely.equals_exact(cs.goal.region.geom, w.cell_polygon(19), 1e-12)
    assert not cs.state_valid(w.cell_center(7))[0] and cs.state_valid(w.cell_center(19))[0]
    np.testing.assert_allclose(cs.keep_in[0].cspace.boxes, [[0.02, 0.02, 0.48, 0.38]])
    # this world keeps the default margin = "full": the cushion shrinks the grid too
    cs2 = lower(c, load_interpretation("footprint-full-path", cushion=0.01), w)
    np.testing.assert_allclose(cs2.keep_in[0].cspace.boxes, [[0.03, 0.03, 0.47, 0.37]])
    o7 = next(o for o in cs2.obstacles if o.literal == "in_cell(7)")
    np.testing.assert_allclose(o7.cspace.boxes[0] - w.cell_boxes[7],  # type: ignore[index]
                               [-0.03, -0.03, 0.03, 0.03])


def test_binding_margin_none(tmp_path: Path) -> None:
    text = (Path(__file__).resolve().parent.parent / "interpretations" / "world-paper.toml"
            ).read_text().replace('margin = "body"', 'margin = "none"')
    f = tmp_path / "w.toml"
    f.write_text(text)
    cs = lower(WHITE, load_interpretation("footprint-full-path", cushion=0.04), load_world(f))
    np.testing.assert_allclose(cs.keep_in[0].cspace.boxes, [[-0.2, -0.2, 0.2, 0.2]])
    assert cs.keep_in[0].margin == 0 and cs.obstacles[0].margin == pytest.approx(H + 0.04)
    assert cs.state_valid(np.array([0.19, 0.0]))[0]


def test_polygon_world_general_geometry(tmp_path: Path) -> None:
    f = tmp_path / "tri.toml"
    f.write_text(
        '[object]\nhalf_size = 0.05\n'
        '[[cells]]\npolygon = [[0, 0], [1, 0], [0, 1]]\n'
        '[[cells]]\npolygon = [[1, 0], [1, 1], [0, 1]]\n'
        '[bindings."in_cell(N)"]\nregion = "cell(N)"\n[bindings.off_grid]\noutside = true\n'
    )
    w = load_world(f)
    c = concl({"~in_cell(1)": "F", "~off_grid": "R1"})
    cs = lower(c, "footprint-full-path", w)
    o = cs.obstacles[0]
    assert not o.cspace.is_boxes
    # the exact Minkowski sum of a triangle and a square of half-side 0.05
    # area(P ⊕ S) = area(P) + Σ_edges |e|·h_S(n_e) + area(S), h_S(n) = r(|n_x| + |n_y|)
    assert o.cspace.geom.area == pytest.approx(0.5 + 4 * 0.05 + 0.01, rel=1e-9)
    assert cs.state_valid(np.array([[0.2, 0.2], [0.48, 0.48], [0.6, 0.6]])).tolist() == [
        True, False, False]
    seg = cs.motion_valid(np.array([[0.2, 0.2], [0.2, 0.2]]), np.array([[0.3, 0.3], [0.6, 0.2]]))
    assert seg.tolist() == [True, True]
    assert not cs.motion_valid(np.array([[0.2, 0.2]]), np.array([[0.46, 0.46]]))[0]


def test_to_json_round_trips_wkt() -> None:
    cs = lower(WHITE, "footprint-full-path", WORLD)
    doc = json.loads(json.dumps(cs.to_json()))
    assert doc["schema"] == "ddlc.constraints/1"
    g = shapely.from_wkt(doc["obstacles"][0]["cspace"])
    assert g.equals_exact(Region.of_boxes(cs.obstacles[0].cspace.boxes).geom, 1e-12)
    assert doc["goal"]["literal"] == "in_cell(8)" and doc["keep_in"][0]["rule"] == "R1"


def test_interpretation_hooks_used_by_subclass() -> None:
    class Nothing(Interpretation):
        def points_enter(self, raw, cspace, margin, xy):  # type: ignore[no-untyped-def]
            return np.zeros(len(np.atleast_2d(xy)), dtype=bool)

    cs = lower(WHITE, Nothing("nothing"), WORLD)
    assert cs.state_valid(np.zeros((1, 2)))[0]


# -- end to end with the real lawset, engines and CLI -----------------------------------------
BASE = ["cube", "goal_cell(8)", "start_cell(0)"]


@pytest.fixture(scope="module")
def paper():  # type: ignore[no-untyped-def]
    import ddlc
    from ddlc.reason import Reasoner

    return Reasoner(ddlc.load_lawset("lawsets/paper.ddl"), engine="native")


@pytest.mark.parametrize(
    "extra, obstacles, goal, frozen",
    [
        (["sign(white)", "in_cell(0)", "occupies(0)"], ["in_cell(4)"], "in_cell(8)", False),
        (["sign(yellow)", "in_cell(0)", "occupies(0)"], ["in_cell(4)"], "in_yellow_cell", False),
        (["sign(green)", "in_cell(1)", "occupies(1)"], [], "in_cell(8)", False),
        (["sign(red)", "in_cell(3)", "occupies(3)"], [], None, True),
        (["sign(white)", "in_cell(4)", "occupies(4)"], ["in_cell(4)"], "exit_cell(4)", False),
    ],
)
def test_paper_scenarios(paper, extra, obstacles, goal, frozen) -> None:  # type: ignore[no-untyped-def]
    c = paper.reason(BASE + extra)
    assert _deontic(c) == (c.obligations(), c.permissions())  # the one-pass read agrees
    cs = lower(c, "footprint-full-path", WORLD, policy="error")
    assert [o.literal for o in cs.obstacles] == obstacles
    assert (cs.goal.literal if cs.goal else None) == goal
    assert cs.frozen is frozen and len(cs.keep_in) == 1


def test_paper_r11_return_to_start() -> None:
    import ddlc
    from ddlc.reason import Reasoner

    r = Reasoner(ddlc.load_lawset("lawsets/paper.ddl"), engine="native")
    r.amend(ddlc.load_lawset("lawsets/paper-r11.ddl"))
    cs = lower(r.reason(BASE + ["sign(white)", "in_cell(1)", "occupies(1)"]), "center-at-rest",
               WORLD, policy="error")
    assert cs.goal is not None and cs.goal.literal == "in_start_cell"
    assert cs.goal.provenance.rule == "R11"
    p = cs.goal_point(np.array([0.0, -0.13]), inset=0.01)
    assert WORLD.cell_of(p) == 0
    np.testing.assert_allclose(p, [-CS / 2 - 0.01, -0.13])


def _cli(*args: str) -> tuple[int, str]:
    from ddlc.cli import app

    res = CliRunner().invoke(app, ["compile", *args])
    return res.exit_code, res.output


DONE = ["lawsets/paper.ddl", "--fact", "cube", "--fact", "in_cell(0)", "--fact", "goal_cell(8)",
        "--interp", "footprint-full-path", "--json"]


def test_cli_done_when() -> None:
    rc, out = _cli(*DONE, "--fact", "sign(white)")
    assert rc == 0, out
    doc = json.loads(out)
    (o,) = doc["obstacles"]
    half = CS / 2 + H
    assert shapely.from_wkt(o["cspace"]).equals_exact(
        shapely.box(-half, -half, half, half), 1e-12)
    assert o["rule"] in ("R2", "R10")  # both rules conclude [O]~in_cell(4)
    assert doc["keep_in"][0]["literal"] == "off_grid"
    assert shapely.from_wkt(doc["goal"]["region"]).equals_exact(WORLD.cell_polygon(8), 1e-6)
    rc, out = _cli(*DONE, "--fact", "sign(green)")
    assert rc == 0 and json.loads(out)["obstacles"] == []
    rc, out = _cli(*DONE, "--fact", "sign(red)")
    assert rc == 0 and json.loads(out)["frozen"] is True


def test_cli_text_world_and_errors(tmp_path: Path) -> None:
    lawset = tmp_path / "grid.ddl"
    lawset.write_text(
        "domain cell = 0..19\ninput cube, in_cell(cell), goal_cell(cell)\n"
        "F1: cube => [O] ~in_cell(7)\nF2: cube => [O] ~in_cell(12)\n"
        "B: cube => [O] ~off_grid\nG: goal_cell(N) => [O] in_cell(N)\n"
    )
    facts = tmp_path / "facts.txt"
    facts.write_text("# start\ncube\ngoal_cell(19)\n")
    rc, out = _cli(str(lawset), "--facts", str(facts), "--world", str(GRID_4X5), "--interp",
                   "center-at-rest", "--cushion", "0.01")
    assert rc == 0, out
    assert "in_cell(7)" in out and "in_cell(12)" in out and "in_cell(19)" in out
    rc, out = _cli(str(lawset), "--fact", "cube", "--interp", "nope")
    assert rc != 0
    with pytest.raises(DdlcError, match="unknown interpretation"):
        from ddlc.cli import app

        CliRunner().invoke(app, ["compile", str(lawset), "--interp", "nope"],
                           catch_exceptions=False)


def test_cli_lists_interpretations() -> None:
    from ddlc.cli import app

    res = CliRunner().invoke(app, ["interpretations", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["schema"] == "ddlc.interpretations/1"
    names = {d["name"] for d in doc["interpretations"]}
    assert set(BUILTINS) | {"oriented-swept-box"} <= names


def test_slab_test_edge_cases() -> None:
    """Open boxes: edges and corners are not the interior; still segments are points."""
    box = Region.of_boxes(np.array([[0.0, 0.0, 1.0, 1.0]]))
    cases = [
        ((-1, 0), (2, 0), False),      # along the bottom edge
        ((0, -1), (0, 2), False),      # along the left edge
        ((-1, 1), (1, -1), False),     # through the corner (0, 0) only
        ((-1, 2), (2, -1), True),      # cuts the corner region x + y < 1
        ((0.5, -1), (0.5, 2), True),   # vertical through the interior
        ((0.5, 0.5), (0.5, 0.5), True),  # still, inside
        ((0.0, 0.5), (0.0, 0.5), False),  # still, on the edge
        ((2, 2), (2, 2), False),       # still, outside
        ((0.5, 0.5), (3, 3), True),    # starts inside
        ((1, 0.5), (3, 0.5), False),   # starts on the edge, leaves
        ((-1, 0.5), (0, 0.5), False),  # ends on the edge
    ]
    p0 = np.array([c[0] for c in cases], dtype=float)
    p1 = np.array([c[1] for c in cases], dtype=float)
    expect = [c[2] for c in cases]
    assert box.segments_enter(p0, p1).tolist() == expect
    # the shapely code path (an extra vertex keeps the square off the box fast path)
    general = Region(_geom=shapely.Polygon([(0, 0), (1, 0), (1, 1), (0, 1), (0, 0.5)]))
    assert general.segments_enter(p0, p1).tolist() == expect


# -- exit duties name regions (a zone of cells, a polygon), not only one cell -----------------------
def _zone_world(tmp_path: Path) -> Path:
    p = tmp_path / "zone.toml"
    p.write_text(
        '[grid]\nrows = 3\ncols = 4\ncell_size = 0.1\norigin = [0.0, 0.0]\n[object]\nhalf_size = 0.02\n'
        '[cell_sets]\nzone = [5, 6]\n'
        '[regions.dock]\npolygon = [[0.0, 0.2], [0.1, 0.2], [0.1, 0.3], [0.0, 0.3]]\n'
        '[bindings.in_zone]\nregion = "cells(zone)"\n'
        '[bindings.exit_zone]\nexit = "cells(zone)"\nrole = "compensation"\ngoal_priority = 40\n'
        '[bindings.exit_dock]\nexit = "region(dock)"\nrole = "compensation"\n'
        '[bindings."exit_cell(N)"]\nexit = "cell(N)"\n')
    return p


def test_exit_region_of_a_zone_is_its_nearest_legal_cells(tmp_path: Path) -> None:
    w = load_world(_zone_world(tmp_path))
    cs = lower(concl({"exit_zone": "Z"}), "center-at-rest", w, policy="error")
    assert cs.goal is not None and cs.goal.literal == "exit_zone" and cs.goal.role == "compensation"
    cells = {int(w.cell_of(np.asarray(w.cell_center(k)))) for k in range(w.n_cells)
             if cs.goal.region.covers(w.cell_center(k)[None])[0]}
    assert cells == {1, 2, 4, 7, 9, 10}  # the zone's edge neighbours, not the zone, not diagonals
    # a polygon region (the dock, cell 8's square): its neighbours 4 and 9
    cs3 = lower(concl({"exit_dock": "D"}), "center-at-rest", w, policy="error")
    got = {k for k in range(w.n_cells) if cs3.goal.region.covers(w.cell_center(k)[None])[0]}
    assert got == {4, 9}
    # one cell still works as before: the edge neighbours of cell 5
    cs4 = lower(concl({"exit_cell(5)": "E"}), "center-at-rest", w, policy="error")
    got = {k for k in range(w.n_cells) if cs4.goal.region.covers(w.cell_center(k)[None])[0]}
    assert got == {1, 4, 6, 9}


def test_exit_the_grid_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "w.toml"
    p.write_text('[grid]\nrows = 2\ncols = 2\ncell_size = 0.1\n[object]\nhalf_size = 0.02\n'
                 '[bindings.exit_all]\nexit = "grid"\n')
    with pytest.raises(DdlcError, match="the grid cannot be left"):
        load_world(p)
