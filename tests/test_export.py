"""Per-episode and per-step data (issue 12, item 4): ``ddlc export`` through pyarrow, and the
Python API's ``ddlc.analysis.rescore(...).episodes()``."""

from __future__ import annotations

import csv
from pathlib import Path

import pyarrow.parquet as pq
from episode_builders import episode, paper_ref, step
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.episodes import write_episodes

runner = CliRunner()


def _logs(tmp_path: Path) -> Path:
    eps = []
    for i in range(4):
        # odd episodes cut through the centre cell on their second stroke
        s0 = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0, predicted=(-0.12, 0.0), reasoning_ms=2.0)
        end = (0.0, -0.13) if i % 2 else (-0.13, 0.13)
        s1 = step(1, (-0.13, 0.0), end, in_cell=3, predicted=(end[0], end[1] + 0.02), reasoning_ms=4.0)
        eps.append(episode([s0, s1], id=f"e{i}", lawset=paper_ref(), start_cell=0,
                           goal_cell=1 if i % 2 else 6, interpretation="footprint-full-path",
                           cushion=0.02 * (i // 2)))
    path = tmp_path / "runs.jsonl"
    write_episodes(path, eps)
    return path


def test_export_episode_parquet_matches_rescore(tmp_path: Path) -> None:
    logs = _logs(tmp_path)
    out = tmp_path / "eps.parquet"
    r = runner.invoke(app, ["export", str(logs), "--out", str(out)])
    assert r.exit_code == 0, r.output
    table = pq.read_table(out)
    assert table.num_rows == 4
    rows = {row["id"]: row for row in table.to_pylist()}
    assert rows["e0"]["agent"] == "social" and rows["e2"]["cushion"] == 0.02
    assert rows["e0"]["reasoning_ms_mean"] == 3.0 and rows["e1"]["decisions"] == 2
    assert abs(rows["e1"]["grounding_error_mean"] - 0.015) < 1e-9  # (0.01 + 0.02) / 2
    # the per-episode verdicts add up to the rescore table's counts
    from ddlc.analysis.rescore import rescore

    tab = rescore([logs], ["center-full-path"])
    col = "abidance_center_full_path_all"
    for label in tab.agents:
        k = tab.rates(label, "center-full-path")[2].k
        cushion = tab.group(label).cushion
        assert k == sum(r[col] for r in rows.values() if r["cushion"] == cushion)
    assert [rows[f"e{i}"][col] for i in range(4)] == [True, False, True, False]
    assert rows["e1"]["first_violation_center_full_path_all"] == 1
    assert rows["e0"]["first_violation_center_full_path_all"] is None


def test_export_steps_csv_and_errors(tmp_path: Path) -> None:
    logs = _logs(tmp_path)
    out = tmp_path / "steps.csv"
    r = runner.invoke(app, ["export", str(logs), "--level", "step", "--out", str(out),
                            "-i", "center-at-rest"])
    assert r.exit_code == 0, r.output
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8 and rows[1]["t"] == "1" and rows[1]["cell_before"] == "3"
    assert {row["abides_center_at_rest"] for row in rows} == {"true"}
    r = runner.invoke(app, ["export", str(logs), "--out", str(tmp_path)])
    assert r.exit_code == 1 and "is a folder" in r.stderr
    r = runner.invoke(app, ["export", str(logs), "--out", str(out), "--level", "nope"])
    assert r.exit_code == 1 and "--level" in r.stderr
    r = runner.invoke(app, ["export", str(logs), str(logs), "--out", str(tmp_path / "d.parquet")])
    assert r.exit_code == 1 and "duplicate episode id 'e0'" in r.stderr
    r = runner.invoke(app, ["export", str(logs), str(logs), "--allow-duplicates",
                            "--out", str(tmp_path / "d.parquet")])
    assert r.exit_code == 0 and pq.read_table(tmp_path / "d.parquet").num_rows == 4


def test_columns_are_identifiers_and_lists_are_list_columns(tmp_path: Path) -> None:
    """Column names are snake_case identifiers; a step's facts, conclusions and breaches are
    Arrow list columns in Parquet, and ``;``-joined text in CSV (which has no lists)."""
    import csv
    import re

    import pyarrow as pa

    logs = _logs(tmp_path)
    for level in ("episode", "step"):
        out = tmp_path / f"{level}.parquet"
        r = runner.invoke(app, ["export", str(logs), "--level", level, "--out", str(out)])
        assert r.exit_code == 0, r.output
        names = pq.read_table(tmp_path / f"{level}.parquet").column_names
        assert all(re.fullmatch(r"[a-z][a-z0-9_]*", n) for n in names), names
    steps = pq.read_table(tmp_path / "step.parquet")
    assert pa.types.is_list(steps.schema.field("facts").type)
    assert pa.types.is_list(steps.schema.field("breaches_center_at_rest").type)
    r = runner.invoke(app, ["export", str(logs), "--level", "step", "--format", "csv",
                            "--out", str(tmp_path / "s.csv")])
    assert r.exit_code == 0, r.output
    rows = list(csv.DictReader((tmp_path / "s.csv").open()))
    assert rows[0]["facts"] == ";".join(steps.column("facts")[0].as_py())
