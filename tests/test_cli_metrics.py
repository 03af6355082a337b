"""No silently wrong numbers (issue 12, item 1): unknown rules, pooled configurations, duplicate
episodes, a replaced lawset, empty inputs and the metric scope."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from episode_builders import episode, paper_ref, step
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.episodes import RunSpec, write_episodes

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()


def _ep(i: int, *, noise: float = 0.015, lam: float = 0.0, edge: bool = False, **kw: Any) -> Any:
    """A two-decision episode; ``edge``: it rests with the footprint over the grid's edge (R1,
    not a cell rule); odd ``i``: the second stroke cuts through the centre cell (R2)."""
    s0 = step(0, (-0.13, -0.13), (-0.18, -0.13) if edge else (-0.13, 0.0), in_cell=0)
    s1 = step(1, s0.xy_after, (0.0, -0.13) if i % 2 else (-0.13, 0.13), in_cell=3)
    run = RunSpec(kw.pop("agent", "social"), "exp1", model="analytic", noise=noise, lam=lam or None,
                  samples=512, interpretation="center-full-path", cushion=kw.get("cushion", 0.0))
    return episode([s0, s1], id=f"e{i}-{noise}-{lam}-{edge}", lawset=paper_ref(), run=run, **kw)


def _write(path: Path, eps: list[Any]) -> Path:
    write_episodes(path, eps)
    return path


def test_unknown_rules_are_errors_and_names_work(tmp_path: Path) -> None:
    logs = _write(tmp_path / "a.jsonl", [_ep(i) for i in range(4)])
    for bad, hint in (("R22", "'R2'"), ("r2", "'R2'"), ("@no_centre_cell", "'no_center_cell'")):
        r = runner.invoke(app, ["rescore", str(logs), "--rules", bad])
        assert r.exit_code == 1, (bad, r.output)
        assert f"no rule {bad!r}" in r.stderr and f"did you mean {hint}" in r.stderr
        assert r.stdout == ""  # no table of 1.000s
    by_label = json.loads(runner.invoke(app, ["rescore", str(logs), "--rules", "R2", "--json"]).stdout)
    by_name = json.loads(runner.invoke(app, ["rescore", str(logs), "--rules", "@no_center_cell",
                                               "--json"]).stdout)
    assert by_label["agents"] == by_name["agents"] and by_name["rules"] == ["R2"]
    ab = by_label["agents"][0]["by_interpretation"]["center-full-path"]["abidance"]
    assert (ab["k"], ab["n"]) == (2, 4)  # R2 is really scored


def test_rows_are_runs_with_the_same_configuration(tmp_path: Path) -> None:
    eps = [_ep(i, noise=0.015) for i in range(2)] + [_ep(i, noise=0.03) for i in range(2)]
    eps += [_ep(i, agent="deviant", lam=0.067) for i in range(2)]
    eps += [_ep(i, agent="deviant", lam=0.2) for i in range(2)]
    logs = _write(tmp_path / "a.jsonl", eps)
    js = json.loads(runner.invoke(app, ["rescore", str(logs), "--json"]).stdout)
    rows = {a["agent"]: a for a in js["agents"]}
    assert set(rows) == {"social [noise=0.015]", "social [noise=0.03]", "deviant [λ=0.067]",
                         "deviant [λ=0.2]"}
    assert all(a["n"] == 2 for a in rows.values())
    assert js["constant"]["model"] == "analytic" and js["constant"]["samples"] == 512
    assert set(js["varying"]) >= {"noise", "lambda"}
    out = runner.invoke(app, ["rescore", str(logs)], env={"COLUMNS": "80"}).stdout
    assert "same for every row: experiment=exp1, model=analytic" in out and "samples=512" in out
    assert "noise=0.03" in out and "λ=0.2" in out  # one varying setting per line
    audit = runner.invoke(app, ["audit", str(logs), "--json"])
    assert {a["agent"] for a in json.loads(audit.stdout)["agents"]} == set(rows)


def test_duplicate_episodes_are_an_error_unless_allowed(tmp_path: Path) -> None:
    logs = _write(tmp_path / "a.jsonl", [_ep(i) for i in range(3)])
    copy = _write(tmp_path / "b.jsonl", [_ep(0)])
    for cmd in (["rescore"], ["audit"], ["report", "--out", str(tmp_path / "r")]):
        r = runner.invoke(app, [*cmd, str(logs), str(copy)])
        assert r.exit_code == 1, (cmd, r.output)
        assert "duplicate episode id 'e0-0.015-0.0-False'" in r.stderr and f"{copy}:1" in r.stderr
    r = runner.invoke(app, ["rescore", str(logs), str(copy), "--allow-duplicates", "--json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["agents"][0]["n"] == 3
    r = runner.invoke(app, ["rescore", str(logs), str(copy), "--allow-duplicates"])
    assert "1 duplicate id(s) counted once" in r.stdout


def test_a_replaced_lawset_names_the_rules_that_differ(tmp_path: Path) -> None:
    logs = _write(tmp_path / "a.jsonl", [_ep(i) for i in range(2)])
    text = (ROOT / "lawsets" / "paper.ddl").read_text()
    other = tmp_path / "other.ddl"
    other.write_text(text.replace("R2: cube => [O] ~in_cell(4)", "R2: cube => [O] ~in_cell(5)")
                     .replace("R1: cube => [O] ~off_grid", "R1x: cube => [O] ~off_grid"))
    r = runner.invoke(app, ["rescore", str(logs), "--lawset", str(other), "--scope", "all"])
    assert r.exit_code == 0, r.output
    warning = next(ln for ln in r.stderr.splitlines() if ln.startswith("warning: --lawset"))
    assert "added R1x" in warning and "removed R1" in warning and "changed R2" in warning
    same = runner.invoke(app, ["rescore", str(logs), "--lawset", str(ROOT / "lawsets" / "paper.ddl")])
    assert same.exit_code == 0 and "warning" not in same.stderr


def test_empty_input_is_exit_1_everywhere(tmp_path: Path) -> None:
    empty = tmp_path / "empty.jsonl"
    empty.write_text("")
    for cmd in (["rescore"], ["audit"], ["report", "--out", str(tmp_path / "r")]):
        r = runner.invoke(app, [*cmd, str(empty)])
        assert r.exit_code == 1, (cmd, r.output)
        assert "no episodes" in r.stderr


def test_metric_scope_defaults_to_the_paper_cell_rules(tmp_path: Path) -> None:
    # every episode rests with its footprint over the grid's edge (R1) and none enters cell 4
    logs = _write(tmp_path / "a.jsonl", [_ep(i, edge=True, interpretation="footprint-at-rest")
                                         for i in (0, 2)])
    args = ["rescore", str(logs), "-i", "footprint-at-rest", "--json"]
    cells = json.loads(runner.invoke(app, args).stdout)
    full = json.loads(runner.invoke(app, [*args, "--scope", "all"]).stdout)
    assert cells["scope"] == "cells" and cells["scope_rules"] == ["R10", "R2"]
    assert full["scope"] == "all" and full["scope_rules"] is None

    def k(doc: dict[str, Any]) -> int:
        return doc["agents"][0]["by_interpretation"]["footprint-at-rest"]["abidance"]["k"]

    assert (k(cells), k(full)) == (2, 0)  # R1 (off the grid) counts only in the full lawset
    text = runner.invoke(app, ["rescore", str(logs)]).stdout
    assert text.splitlines()[1] == "metric scope: cells (rules R2, R10)"
    r = runner.invoke(app, ["rescore", str(logs), "--scope", "nope"])
    assert r.exit_code == 1 and "no metric scope 'nope'" in r.stderr and "cells" in r.stderr
    from ddlc.analysis.rescore import rescore

    assert rescore([logs], ["footprint-at-rest"]).scope == "cells"


def test_report_labels_every_figure_and_table_with_the_scope(tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    import ddlc.analysis.report as report

    texts: dict[str, list[str]] = {}
    real = report._save

    def keep(fig: Any, path: Path) -> None:
        texts[Path(path).name] = [t.get_text() for t in fig.texts]
        real(fig, path)

    monkeypatch.setattr(report, "_save", keep)
    eps = [replace(_ep(i, cushion=c), id=f"c{c}-{i}") for i in range(2) for c in (0.0, 0.04)]
    logs = _write(tmp_path / "a.jsonl", eps)
    res = report.write_report([logs], tmp_path / "out")
    assert "abidance_vs_cushion.png" in texts
    for name in ("success_abidance_by_task.png", "abidance_by_interpretation.png",
                 "abidance_vs_cushion.png"):
        assert "metric scope: cells (rules R2, R10)" in texts[name], name
    md = (tmp_path / "out" / "report.md").read_text()
    assert "Metric scope: cells (rules R2, R10)" in md
    assert res["rescore"]["scope"] == "cells"


def test_episodes_table_from_the_python_api(tmp_path: Path) -> None:
    import pyarrow as pa

    from ddlc.analysis.rescore import rescore

    logs = _write(tmp_path / "a.jsonl", [_ep(i) for i in range(4)])
    t = rescore([logs], ["center-full-path"])
    eps = t.episodes()
    assert isinstance(eps, pa.Table) and eps.num_rows == 4
    col = eps.column("abidance_center_full_path_cells").to_pylist()
    assert sum(col) == t.rates(t.agents[0], "center-full-path")[2].k == 2
    assert eps.column("noise").to_pylist() == [0.015] * 4


def test_progress_bar_with_eta(tmp_path: Path) -> None:
    logs = _write(tmp_path / "a.jsonl", [_ep(i) for i in range(3)])
    for cmd in ("rescore", "audit"):
        r = runner.invoke(app, [cmd, str(logs), "--progress"])
        assert r.exit_code == 0, r.output
        assert "3/3" in r.stderr and "eta" in r.stderr
        quiet = runner.invoke(app, [cmd, str(logs)])
        assert "eta" not in quiet.stderr  # small input, not a terminal: no bar


def test_the_row_label_names_the_model_used_not_the_one_asked_for() -> None:
    """The oracle plans on physics whatever --model says; its row must not claim the asked model."""
    from ddlc.episodes.runspec import run_spec_of_v1

    meta = {"model": "physics", "config": {"model": "wm", "wm": "sup"}, "agent": {"model": "physics"}}
    run = run_spec_of_v1("oracle", "baseline", meta, {}, None)  # a version-1 record's meta
    assert run.model == "physics" and run.model_from_agent and run.checkpoint is None
    assert run.key() == ""  # the oracle's own model is not in its log name
