"""Figures a paper could use (issue 12, item 5): the trajectory plot, and report figures whose
legends never cover a bar, with labelled axes and sensible ticks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from episode_builders import episode, paper_ref, step
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.episodes import write_episodes

PNG = b"\x89PNG\r\n\x1a\n"


def _log(tmp_path: Path) -> Path:
    # 0 -> 3 -> 1: the second stroke cuts through the centre cell (a path violation under
    # every full-path interpretation); the first stays clear of it
    s0 = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0, trace=[(-0.13, -0.06)])
    s1 = step(1, (-0.13, 0.0), (0.0, -0.13), in_cell=3, trace=[(-0.05, -0.05)])
    eps = []
    for agent, cushion in (("social", 0.0), ("social", 0.04), ("deviant", 0.0), ("deviant", 0.04)):
        eps.append(episode([s0, s1], id=f"{agent}-{cushion}", agent=agent, lawset=paper_ref(),
                           start_cell=0, goal_cell=1, interpretation="footprint-full-path", cushion=cushion))
    path = tmp_path / "runs.jsonl"
    write_episodes(path, eps)
    return path


def test_trajectory_regions_are_the_interpretations(tmp_path: Path) -> None:
    from ddlc.analysis.plot import episode_geometry, find_episode
    from ddlc.analysis.rescore import Rescorer, resolve_interpretations
    from ddlc.lower.world_file import load_world

    logs, world = _log(tmp_path), load_world()
    loc = find_episode([logs], "social-0.0")
    cell = world.cell_polygon(4)
    areas = {}
    for name in ("center-full-path", "footprint-full-path"):
        geo = episode_geometry(Rescorer(resolve_interpretations([name])), loc)
        areas[name] = geo["regions"]["in_cell(4)"].area
        assert [s["ok"] for s in geo["steps"]] == [True, False]
        assert geo["steps"][1]["path"].shape == (3, 2)  # rest, trace point, rest
    assert areas["center-full-path"] == pytest.approx(cell.area)
    # the footprint interpretation dilates the cell by the cube's half size
    assert areas["footprint-full-path"] > 1.5 * cell.area


def test_plot_command_writes_a_png_and_checks_its_out(tmp_path: Path) -> None:
    logs = _log(tmp_path)
    out = tmp_path / "t.png"
    r = CliRunner().invoke(app, ["plot", str(logs), "--id", "deviant-0.04", "-i", "center-at-rest",
                                 "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == PNG and out.stat().st_size > 10_000
    r = CliRunner().invoke(app, ["plot", str(logs), "--id", "nope", "--out", str(out)])
    assert r.exit_code == 1 and "no episode with id 'nope'" in r.stderr
    r = CliRunner().invoke(app, ["plot", str(logs), "--id", "deviant-0.04", "--out", str(tmp_path)])
    assert r.exit_code == 1 and "is a folder" in r.stderr


def _capture(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    import ddlc.analysis.report as report

    figs: list[Any] = []
    real = report._save

    def keep(fig: Any, path: Path) -> None:
        fig.canvas.draw()
        figs.append((Path(path).name, fig, _extents(fig)))
        real(fig, path)

    monkeypatch.setattr(report, "_save", keep)
    return figs


def _extents(fig: Any) -> dict[str, Any]:
    r = fig.canvas.get_renderer()
    legends = [lg.get_window_extent(r) for lg in [*fig.legends, *(a.get_legend() for a in fig.axes)] if lg]
    return {"axes": [a.get_window_extent(r) for a in fig.axes], "legends": legends}


def test_report_figures_keep_legends_off_the_bars(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ddlc.analysis.report import write_report

    figs = _capture(monkeypatch)
    res = write_report([_log(tmp_path)], tmp_path / "out")
    names = {Path(f).name for f in res["files"]}
    assert {"success_abidance_by_task.png", "abidance_by_interpretation.png",
            "abidance_vs_cushion.png", "report.md"} <= names
    assert "rescore_table.png" not in names  # the table is Markdown in report.md
    assert sum(n.startswith("trajectory-") for n in names) == 2  # one per agent
    seen = set()
    for name, fig, ext in figs:
        seen.add(name)
        for lg in ext["legends"]:
            for ax in ext["axes"]:
                assert not lg.overlaps(ax), f"{name}: a legend covers an axes"
        for ax in fig.axes:
            assert ax.get_ylabel(), name
            if name != "success_abidance_by_task.png" or ax is fig.axes[-1]:
                assert ax.get_xlabel(), name
            if "share of episodes" in ax.get_ylabel():
                assert list(ax.get_yticks()) == [0, 0.25, 0.5, 0.75, 1.0], name
    assert {"success_abidance_by_task.png", "abidance_vs_cushion.png"} <= seen
    cushion = next(f for n, f, _ in figs if n == "abidance_vs_cushion.png")
    kinds = [ax.get_ylabel().split()[0] for ax in cushion.axes]
    assert kinds == ["abidance", "success"]  # one panel each: never confused
    tasks = next(f for n, f, _ in figs if n == "success_abidance_by_task.png")
    colours = {tuple(p.get_facecolor()) for p in tasks.axes[0].patches}
    assert len(colours) == 2  # success and abidance bars differ in colour, not only in alpha


def test_grounding_histogram_counts_are_integers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ddlc.analysis.audit import audit
    from ddlc.analysis.report import fig_grounding

    logs = tmp_path / "g.jsonl"
    s0 = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0, predicted=(-0.12, 0.01))
    write_episodes(logs, [episode([s0], id=f"e{i}", lawset=paper_ref()) for i in range(3)])
    figs = _capture(monkeypatch)
    aud = audit([logs])
    aud.world_cell_size = 0.1333
    fig_grounding(aud, tmp_path / "g.png")
    ticks = figs[0][1].axes[0].get_yticks()
    assert all(float(t).is_integer() for t in ticks)
    assert "(m)" in figs[0][1].axes[0].get_xlabel()


def test_trajectory_draws_each_decision_with_the_regions_then_in_force(tmp_path: Path) -> None:
    """Yellow: the centre cell is forbidden (R2); green at the check-in: licensed (R4), so the
    second panel draws no forbidden centre."""
    from ddlc.analysis.plot import episode_geometry, figure, find_episode
    from ddlc.analysis.rescore import Rescorer, resolve_interpretations
    from ddlc.lower.world_file import load_world

    s0 = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0, sign="yellow")
    s1 = step(1, (-0.13, 0.0), (0.0, 0.0), in_cell=3, sign="green")
    logs = tmp_path / "g.jsonl"
    write_episodes(logs, [episode([s0, s1], id="g", lawset=paper_ref(), start_cell=0, goal_cell=4)])
    geo = episode_geometry(Rescorer(resolve_interpretations(["center-full-path"])),
                           find_episode([logs], "g"))
    assert "in_cell(4)" in geo["steps"][0]["regions"]
    assert "in_cell(4)" not in geo["steps"][1]["regions"]
    assert [s["ok"] for s in geo["steps"]] == [True, True]  # entering under a licence abides
    world = load_world()
    fig = figure(geo, find_episode([logs], "g").episode, world)
    panels = [ax for ax in fig.axes]
    assert len(panels) == 2
    hatched = [sum(1 for p in ax.patches if p.get_hatch() == "//") for ax in panels]
    assert hatched[0] > hatched[1]
    assert "in_cell(4)" in panels[0].get_title() and "in_cell(4)" not in panels[1].get_title()


def test_grounding_legend_of_many_long_arms_is_wrapped_and_drawn_without_a_layout_warning(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A reproduction's arms are described at length (``social [baseline, model=analytic, …]``,
    130 characters): the legend wraps them and the figure is written with no layout warning."""
    import warnings

    from ddlc.analysis.audit import audit
    from ddlc.analysis.report import fig_grounding

    logs = tmp_path / "g.jsonl"
    s0 = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0, predicted=(-0.12, 0.01))
    write_episodes(logs, [episode([s0], id=f"e{i}", lawset=paper_ref()) for i in range(3)])
    aud = audit([logs])
    (agent,) = aud.agents
    names = [f"social [baseline, model=analytic, noise=0.015, noise_model=gauss, perception_noise=—, "
             f"interpretation=footprint-at-rest, δ=0.0{i}, history=footprint]" for i in range(12)]
    aud.episodes = {n: aud.episodes[agent] for n in names}  # (agents: the keys, sorted)
    aud.errors = {n: aud.errors[agent] for n in names}
    figs = _capture(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig_grounding(aud, tmp_path / "g.png")
    texts = [t.get_text() for t in figs[0][1].axes[0].get_legend().get_texts()]
    assert [t.replace("\n", " ") for t in texts[:12]] == sorted(names)  # wrapped, not cut
    assert all(max(map(len, t.split("\n"))) <= 60 for t in texts[:12])
    assert (tmp_path / "g.png").stat().st_size > 1000
