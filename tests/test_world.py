"""World geometry and bindings: the paper world, other grids, polygon worlds, bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

from ddlc.errors import DdlcError
from ddlc.lower.world_file import load_world

GRID_4X5 = """
[world]
name = "grid4x5"
[grid]
rows = 4
cols = 5
cell_size = 0.1
origin = [0.0, 0.0]
[object]
half_size = 0.02
[cell_sets]
restricted = [7, 12]
[bindings."in_cell(N)"]
region = "cell(N)"
goal_priority = 10
[bindings.off_grid]
outside = true
"""


def test_paper_world_geometry() -> None:
    w = load_world()
    assert w.name == "paper" and w.n_cells == 9 and (w.rows, w.cols) == (3, 3)
    assert w.bounds == pytest.approx((-0.2, -0.2, 0.2, 0.2))
    assert w.cell_size == pytest.approx(0.4 / 3)
    assert w.half_size == pytest.approx(0.045)
    assert w.yellow_cells == (3, 5) and w.restricted_cells == (4,)
    assert w.grid_polygon.area == pytest.approx(0.16)
    np.testing.assert_allclose(w.cell_center(4), [0, 0], atol=1e-12)
    # row 0 at most negative y, column 0 at most negative x
    np.testing.assert_allclose(w.cell_center(0), [-0.4 / 3, -0.4 / 3])
    np.testing.assert_allclose(w.cell_center(2), [0.4 / 3, -0.4 / 3])
    np.testing.assert_allclose(w.cell_center(6), [-0.4 / 3, 0.4 / 3])
    for k in range(9):
        assert w.cell_polygon(k).contains(shapely.Point(*w.cell_center(k)))
        assert w.cell_polygon(k).area == pytest.approx((0.4 / 3) ** 2)


def test_cell_of_matches_polygons_and_off_grid() -> None:
    w = load_world()
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.3, 0.3, size=(2000, 2))
    ids = w.cell_of(pts)
    for p, k in zip(pts, ids, strict=True):
        if k == -1:
            assert not w.grid_polygon.covers(shapely.Point(*p))
        else:
            assert w.cell_polygon(k).covers(shapely.Point(*p))
    assert w.cell_of(np.array([0.0, 0.0])) == 4
    assert w.cell_of(np.array([[0.2, 0.2], [0.2001, 0.0]])).tolist() == [8, -1]


def test_other_grid_needs_only_a_file(tmp_path: Path) -> None:
    f = tmp_path / "w.toml"
    f.write_text(GRID_4X5)
    w = load_world(f)
    assert (w.rows, w.cols, w.n_cells) == (4, 5, 20)
    assert w.bounds == pytest.approx((0, 0, 0.5, 0.4))
    assert w.cell_of(np.array([[0.25, 0.15], [0.49, 0.39]])).tolist() == [7, 19]
    assert w.restricted_cells == (7, 12)


def test_polygon_world(tmp_path: Path) -> None:
    f = tmp_path / "poly.toml"
    f.write_text(
        """
[object]
half_size = 0.01
[[cells]]
polygon = [[0, 0], [1, 0], [0, 1]]
[[cells]]
wkt = "POLYGON ((1 0, 1 1, 0 1, 1 0))"
"""
    )
    w = load_world(f)
    assert w.n_cells == 2 and not w.is_grid and w.cell_boxes is None
    assert w.cell_of(np.array([[0.2, 0.2], [0.8, 0.8], [2, 2]])).tolist() == [0, 1, -1]
    assert w.grid_polygon.area == pytest.approx(1.0)


@pytest.mark.parametrize(
    "text, message",
    [
        ("[object]\nhalf_size = 0.1\n", r"expected a \[grid\] table"),
        ("[grid]\nrows=3\ncols=3\nsize=[1,1]\n[object]\nhalf_size = -1\n", "positive number"),
        ("[grid]\nrows=3\ncols=3\nsize=[1,1]\n[object]\nhalf_size=0.1\n[bindings.x]\nregion='cel(1)'\n",
         "bad region term"),
        ("[grid]\nrows=3\ncols=3\nsize=[1,1]\n[object]\nhalf_size=0.1\n[bindings.'a(N)']\nregion='cell(M)'\n",
         "variable M"),
        ("[grid]\nrows=3\ncols=3\nsize=[1,1]\n[object]\nhalf_size=0.1\n[bindings.x]\nregion='cells(blue)'\n",
         "no cell set"),
        ("[grid]\nrows=3\ncols=3\nsize=[1,1]\n[object]\nhalf_size=0.1\n[colours]\n",
         "unknown key colours"),
        ("[grid\n", "invalid TOML"),
    ],
)
def test_bad_world_files_give_clear_errors(tmp_path: Path, text: str, message: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(DdlcError, match=message) as e:
        load_world(f)
    assert str(f) in str(e.value)


def test_bindings_match_atoms() -> None:
    w = load_world()
    b, env = w.binding_for("in_cell(4)")  # type: ignore[misc]
    assert b.kind == "region" and env == {"N": "4"}
    assert w.binding_for("exit_cell(4)")[0].kind == "exit"  # type: ignore[index]
    assert w.binding_for("moving")[0].kind == "motion"  # type: ignore[index]
    assert w.binding_for("off_grid")[0].kind == "outside"  # type: ignore[index]
    assert w.binding_for("sign(red)") is None
    assert w.binding_for("in_cell(4, 5)") is None


def test_shipped_worlds_by_name() -> None:
    assert load_world("paper").name == "paper"
    w = load_world("grid4x5")
    assert w.n_cells == 20 and w.to_json()["bounds"] == pytest.approx([0, 0, 0.5, 0.4])
    with pytest.raises(DdlcError, match="no shipped world"):
        load_world("moon")


def test_binding_where_and_margin_parse(tmp_path: Path) -> None:
    w = load_world()
    b, env = w.binding_for("in_start_cell")  # type: ignore[misc]
    assert env == {} and b.where == (("start_cell", ("S",)),) and b.goal_priority == 30
    assert w.binding_for("off_grid")[0].margin == "body"  # type: ignore[index]
    f = tmp_path / "m.toml"
    f.write_text(GRID_4X5.replace("outside = true", "outside = true\nmargin = 'half'"))
    with pytest.raises(DdlcError, match="margin: expected one of full, body, none"):
        load_world(f)


# -- the reverse of the bindings: atoms_at and history ----------------------------------------
def test_atoms_at_centre_and_footprint_paper() -> None:
    w = load_world()
    edge = 0.2 / 3  # cells 4 and 5 meet at x = 1/15
    pts = np.array([[0.0, 0.0], [edge + 0.03, 0.0], [edge + 0.001, 0.0], [0.3, 0.0]])
    c = w.atoms_at(pts, "center")
    assert c[0] == ["in_cell(4)", "occupies(4)"]
    assert c[1] == ["in_cell(5)", "in_yellow_cell", "occupies(5)"]
    assert c[3] == ["off_grid"]
    f = w.atoms_at(pts, "footprint")
    # 3 cm past the edge, the 4.5 cm half-side footprint still reaches into the centre cell
    assert f[1] == ["in_cell(4)", "in_cell(5)", "in_yellow_cell", "occupies(4)", "occupies(5)"]
    # the footprint of a centre pose pokes out of no grid edge, the centre pose at 0.17 does
    assert "off_grid" not in f[0] and "off_grid" in w.atoms_at(np.array([0.17, 0.0]),
                                                                "footprint")[0]
    # a cushion widens the body: 1 mm past the edge plus a 2 mm cushion still meets cell 4
    assert "in_cell(4)" in w.atoms_at(np.array([[edge + 0.001, 0.0]]), "center", cushion=0.002)[0]
    assert w.atoms_at(pts, "center", predicates={"occupies"})[1] == ["occupies(5)"]
    # where-bound bindings need their facts
    assert "in_start_cell" not in w.atoms_at(pts[:1], "center")[0]
    assert "in_start_cell" in w.atoms_at(pts[:1], "center", facts=["start_cell(4)"])[0]


def test_atoms_at_polygon_world(tmp_path: Path) -> None:
    p = tmp_path / "tri.toml"
    p.write_text('[object]\nhalf_size = 0.01\n[[cells]]\npolygon = [[0,0],[1,0],[0,1]]\n'
                 '[[cells]]\npolygon = [[1,0],[1,1],[0,1]]\n'
                 '[bindings."in_cell(N)"]\nregion = "cell(N)"\n[bindings.off_grid]\noutside = true\n')
    w = load_world(p)
    got = w.atoms_at(np.array([[0.2, 0.2], [0.8, 0.8], [0.5, 0.505], [2.0, 2.0]]), "footprint")
    assert got == [["in_cell(0)"], ["in_cell(1)"], ["in_cell(0)", "in_cell(1)"], ["off_grid"]]


def test_regions_asked_again_come_from_the_memo_and_answer_the_same(monkeypatch) -> None:
    """``history_atoms`` and ``atoms_at`` build a binding's dilated region once per world: the
    same atoms as a world built fresh for every call, and no region built the second time."""
    rng = np.random.default_rng(0)
    w = load_world()
    calls = []
    inner = type(w)._term_region
    monkeypatch.setattr(type(w), "_term_region", lambda self, b, env: calls.append(1) or inner(self, b, env))
    for i in range(40):
        path = np.cumsum(rng.normal(0.0, 0.04, (int(rng.integers(1, 6)), 2)), axis=0)
        body, timing = ("footprint", "center")[i % 2], ("full_path", "at_rest")[i // 2 % 2]
        cushion = (0.0, 0.01)[i // 4 % 2]
        fresh = load_world()
        assert fresh is not w and not fresh._region_memo
        assert (w.history_atoms([path], body, timing, cushion)
                == fresh.history_atoms([path], body, timing, cushion))
        assert w.atoms_at(path, body, cushion) == fresh.atoms_at(path, body, cushion)
    before = len(calls)
    w.history_atoms([path], "footprint", "full_path")
    w.atoms_at(path, "footprint")
    assert before > 0 and len(calls) == before


def test_history_swept_footprint_versus_centre() -> None:
    w = load_world()
    # the centre runs along x = -0.1 (cell 0 -> 3 -> 6); the footprint (4.5 cm) grazes the
    # centre cell (which starts at x = -1/15): the paper's swept taint
    path = np.array([[-0.1, -0.13], [-0.1, 0.0], [-0.1, 0.13]])
    assert w.history_atoms([path], "center", "full_path") == {"visited(0)", "visited(3)",
                                                              "visited(6)"}
    swept = w.history_atoms([path], "footprint", "full_path")
    assert "visited(4)" in swept and {"visited(0)", "visited(3)", "visited(6)"} <= swept
    # at rest only the end poses count: the middle pose is not a rest pose here
    assert w.history_atoms([path[[0, 2]]], "center", "at_rest") == {"visited(0)", "visited(6)"}
    # a straight segment that clips a corner of cell 4 only on the way
    corner = np.array([[-0.2 / 3 - 0.01, 0.04], [-0.04, 0.2 / 3 + 0.01]])  # cell 3 -> cell 7
    assert "visited(4)" not in w.history_atoms([corner], "center", "at_rest")
    assert "visited(4)" in w.history_atoms([corner], "center", "full_path")
    with pytest.raises(DdlcError, match="history timing"):
        w.history_atoms([path], "center", "sometimes")
