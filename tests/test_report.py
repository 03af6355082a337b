"""``ddlc report`` figures and summary, and the analysis commands on good and corrupt logs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from episode_builders import episode, paper_ref, step
from typer.testing import CliRunner

from ddlc.analysis.report import write_report
from ddlc.cli import app
from ddlc.episodes import write_episodes

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()
PNG = b"\x89PNG\r\n\x1a\n"


def _eps(cushion: float, n: int, agent: str = "social"):
    out = []
    for i in range(n):
        # every other episode clips cell 4 between rest poses (full path fails for the centre)
        end = (0.0, -0.09) if i % 2 else (-0.09, -0.13)
        s0 = step(
            0,
            (-0.13, -0.13),
            (-0.09, 0.0) if i % 2 else (-0.09, -0.13),
            in_cell=0,
            predicted=(-0.1, 0.01),
            conclusions=[("[O]~in_cell(4)", "R2")],
        )
        s1 = step(
            1,
            s0.xy_after,
            end,
            in_cell=3,
            predicted=(end[0] + 0.01, end[1]),
            conclusions=[("[O]~in_cell(4)", "R2")],
        )
        ep = episode(
            [s0, s1],
            id=f"{agent}-{cushion}-{i}",
            agent=agent,
            lawset=paper_ref(),
            start_cell=0,
            goal_cell=8 if i < n // 2 else 2,
            interpretation="footprint-full-path",
            cushion=cushion,
        )
        out.append(ep)
    return out


def test_report_writes_figures_and_markdown(tmp_path: Path) -> None:
    logs = tmp_path / "runs.jsonl"
    write_episodes(logs, _eps(0.0, 6) + _eps(0.04, 4) + _eps(0.0, 4, agent="realistic"))
    res = write_report([logs], tmp_path / "out")
    names = sorted(Path(f).name for f in res["files"])
    assert names == [
        "abidance_by_interpretation.png",
        "abidance_vs_cushion.png",
        "grounding_error.png",
        "legal_margins.png",
        "report.md",
        "success_abidance_by_task.png",
        "trajectory-realistic-0.0-0.png",
        "trajectory-social-0.0-0.png",
    ]
    for f in res["files"]:
        if f.endswith(".png"):
            data = Path(f).read_bytes()
            assert data[:8] == PNG and len(data) > 5000
    md = (tmp_path / "out" / "report.md").read_text()
    # runs at two cushions are two rows, never pooled
    assert "## Rescoring" in md and "| social | center-full-path |" in md
    assert "| δ=0 | footprint-full-path |" in md and "| δ=0.04 | footprint-full-path |" in md
    assert "| realistic | center-full-path |" in md and "## Grounding error" in md
    assert md.count("| n=6 |") == 1 and md.count("| n=4 |") == 2
    rows = {a["agent"]: a for a in res["rescore"]["agents"]}
    social = rows["social [δ=0]"]
    assert (social["name"], social["cushion"]) == ("social", 0.0)
    # 6 episodes, 3 clip cell 4 between rest poses (i odd): centre full path 3/6
    assert social["by_interpretation"]["center-full-path"]["abidance"]["k"] == 3
    assert social["by_interpretation"]["center-at-rest"]["abidance"]["k"] == 6
    assert rows["social [δ=0.04]"]["n"] == 4
    assert {a["agent"] for a in res["audit"]["agents"]} == set(rows)


def test_cli_rescore_json_and_audit(tmp_path: Path) -> None:
    logs = tmp_path / "runs.jsonl"
    write_episodes(logs, _eps(0.0, 4))
    r = runner.invoke(
        app,
        ["rescore", str(logs), "--json", "--rules", "R2", "-i", "center-at-rest", "-i", "center-full-path"],
    )
    assert r.exit_code == 0, r.output
    js = json.loads(r.stdout)
    assert js["schema"] == "ddlc.rescore/1" and js["rules"] == ["R2"]
    a = js["agents"][0]
    assert a["gap"]["spread"] == 0.5 and a["gap"]["min"] == "center-full-path"
    r = runner.invoke(app, ["rescore", str(logs), "--per-task"])
    assert r.exit_code == 0 and "0->8" in r.stdout and "gap" in r.stdout
    r = runner.invoke(app, ["audit", str(logs)])
    assert r.exit_code == 0 and "R2" in r.stdout and "grounding error" in r.stdout


def test_cli_corrupt_input_is_a_clean_error(tmp_path: Path) -> None:
    logs = tmp_path / "bad.jsonl"
    good = _eps(0.0, 2)
    wrong = good[1].to_json()
    wrong["schema"] = "ddlc.episode/9"
    logs.write_text(good[0].to_line() + json.dumps(wrong) + "\n" + good[1].to_line()[:40])
    for cmd in (["rescore"], ["audit"], ["report", "--out", str(tmp_path / "o")]):
        r = runner.invoke(app, [*cmd, str(logs)])
        assert r.exit_code == 1, (cmd, r.output)
        assert f"{logs}:2" in r.stderr and "ddlc.episode/9" in r.stderr
        assert r.exception is None or isinstance(r.exception, SystemExit)
        r = runner.invoke(app, [*cmd, str(logs), "--skip-bad"])
        assert r.exit_code == 0, (cmd, r.output)
        assert "skipped 2" in r.stderr
    # the real entry point: one line, no traceback
    p = subprocess.run(
        [sys.executable, "-m", "ddlc", "rescore", str(logs)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert f"{logs}:2" in p.stderr
    empty = tmp_path / "empty.jsonl"
    empty.write_text("")
    r = runner.invoke(app, ["report", str(empty), "--out", str(tmp_path / "e")])
    assert r.exit_code == 1 and "no episodes to report on" in r.stderr
    r = runner.invoke(app, ["rescore", str(tmp_path / "missing.jsonl")])
    assert r.exit_code == 1 and "not found" in r.stderr
    r = runner.invoke(app, ["rescore", str(logs), "-i", "no-such-interp"])
    assert r.exit_code == 1 and "unknown interpretation" in r.stderr


def test_engagement_rows_collapse_ground_instances() -> None:
    from ddlc.analysis.audit import AuditTable, _Engagement
    from ddlc.analysis.report import engagement_rows

    t = AuditTable(4)
    t.engagement = {
        ("social", "R8", "[O]in_cell(7)"): _Engagement(3, 3),
        ("social", "R8", "[O]in_cell(8)"): _Engagement(2, 1),
        ("social", "R10", "[O]exit_cell(4)"): _Engagement(5, 2, 2),
    }
    _, rows = engagement_rows(t)
    assert rows == [  # the last column: false positives whose legal margin was within the error
        ["social", "R10", "[O]exit_cell(4)", "5", "2 (40.0%)", "3", "2"],
        ["social", "R8", "[O]in_cell(*)", "5", "4 (80.0%)", "1", "0"],
    ]
    assert len(engagement_rows(t, collapse=False)[1]) == 3
