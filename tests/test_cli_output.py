"""The command-line boundary (issue 12, items 2 and 3): clean one-line errors, ``--out``
checks, one ``--format`` switch with schema'd JSON, ``--version``, completion, ``-`` for
standard input, and tables that fit an 80-column terminal."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from episode_builders import episode, paper_ref, step
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.cli.output import fit_widths
from ddlc.episodes import PlannerInterp, write_episodes

ROOT = Path(__file__).resolve().parent.parent
PAPER = str(ROOT / "lawsets" / "paper.ddl")
SITUATION = ["-f", "cube", "-f", "sign(yellow)", "-f", "in_cell(0)"]
runner = CliRunner()


def ddlc(*args: str, stdin: str | None = None, env: dict[str, str] | None = None) -> Any:
    """The real entry point, with stdout and stderr pipes (not terminals)."""
    import os

    return subprocess.run([sys.executable, "-m", "ddlc", *args], input=stdin, capture_output=True,
                          text=True, cwd=ROOT, timeout=120, env={**os.environ, **(env or {})})


def _logs(tmp_path: Path, n: int = 4, agents: tuple[str, ...] = ("social",)) -> Path:
    eps = []
    for a in agents:
        for i in range(n):
            s0 = step(0, (-0.13, -0.13), (-0.09, 0.0) if i % 2 else (-0.09, -0.13), in_cell=0,
                      predicted=(-0.1, 0.01), conclusions=[("[O]~in_cell(4)", "R2")])
            s1 = step(1, s0.xy_after, (0.0, -0.09), in_cell=3, predicted=(0.01, -0.09),
                      conclusions=[("[O]~in_cell(4)", "R2")])
            ep = episode([s0, s1], id=f"{a}-{i}", agent=a, lawset=paper_ref(), start_cell=0, goal_cell=2)
            eps.append(replace(ep, interpretation=PlannerInterp("footprint-full-path", 0.0)))
    path = tmp_path / "runs.jsonl"
    write_episodes(path, eps)
    return path


# -- errors at the boundary ----------------------------------------------------------------------
def test_errors_are_one_line_when_stderr_is_not_a_terminal(tmp_path: Path) -> None:
    deep = tmp_path / ("a-rather-long-folder-name-" * 4) / "and-another-one-to-pass-eighty" / "x.ddl"
    p = ddlc("reason", str(deep))
    assert p.returncode == 1 and "Traceback" not in p.stderr
    first = p.stderr.splitlines()[0]
    assert first.startswith("error: ") and str(deep) in first  # the path is never split
    # usage errors too: one line, exit 2
    p = ddlc("reason", PAPER, "--engine", "nope")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert p.stderr.startswith("error: ") and "--engine" in p.stderr and "╭" not in p.stderr


def test_report_and_demo_refuse_a_bad_out(tmp_path: Path) -> None:
    logs = _logs(tmp_path)
    afile = tmp_path / "taken.txt"
    afile.write_text("x")
    for args in (["report", str(logs), "--out", str(afile)], ["demo", "--out", str(afile)],
                 ["report", str(logs), "--out", str(afile / "sub")], ["demo", "--out", str(afile / "s")]):
        p = ddlc(*args)
        assert p.returncode == 1, (args, p.stderr)
        assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert p.stderr.startswith("error: --out ") and str(afile) in p.stderr
    assert afile.read_text() == "x"


def test_audit_target_outside_the_world_is_an_error(tmp_path: Path) -> None:
    p = ddlc("audit", str(_logs(tmp_path)), "--target", "42")
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert p.stderr.strip() == "error: --target 42 is not a cell of world 'paper' (cells 0..8)"


# -- ddlc reason ---------------------------------------------------------------------------------
def test_reason_prints_what_is_proved_unless_all() -> None:
    r = runner.invoke(app, ["reason", PAPER, *SITUATION])
    assert r.exit_code == 0, r.output
    lines = r.stdout.splitlines()
    assert len(lines) == 16 and all(ln.startswith(("+D ", "+d ")) for ln in lines)
    assert "+d [O]~in_cell(4)" in lines
    every = runner.invoke(app, ["reason", PAPER, *SITUATION, "--all"]).stdout.splitlines()
    assert set(lines) < set(every) and any(ln.startswith("-d ") for ln in every)
    js = json.loads(runner.invoke(app, ["reason", PAPER, *SITUATION, "--json"]).stdout)
    assert js["schema"] == "ddlc.conclusions/1"
    # the JSON selects as the table does (issue 21: it used to ignore --all)
    assert {f"{c['tag']} {c['literal']}" for c in js["conclusions"]} == set(lines)
    js_all = json.loads(runner.invoke(app, ["reason", PAPER, *SITUATION, "--json", "--all"]).stdout)
    assert {f"{c['tag']} {c['literal']}" for c in js_all["conclusions"]} == set(every)
    same = json.loads(runner.invoke(app, ["reason", PAPER, *SITUATION, "--format", "json"]).stdout)
    assert same == js
    rows = list(csv.reader(io.StringIO(runner.invoke(app, ["reason", PAPER, *SITUATION,
                                                           "--format", "csv"]).stdout)))
    assert rows[0] == ["tag", "literal", "rule"] and len(rows) == 17
    assert ["+d", "[O]~in_cell(4)", "R10"] in rows or ["+d", "[O]~in_cell(4)", "R2"] in rows


def test_reason_lists_only_reachable_modal_keys_unless_modal_all(tmp_path: Path) -> None:
    """``--all`` leaves out the [O]/[P] keys of atoms no [O]/[P] rule heads (always ``-d``), in
    text, JSON and CSV alike; ``--modal all`` lists them."""
    law = tmp_path / "plain.ddl"
    law.write_text("input a\nr1: a => b\nr2: b => [O] c\n")

    def keys(*extra: str) -> list[str]:
        r = runner.invoke(app, ["reason", str(law), "-f", "a", "--all", *extra])
        assert r.exit_code == 0, r.output
        return r.stdout.splitlines()

    reach, every = keys(), keys("--modal", "all")
    modal = {ln.split(" ", 1)[1] for ln in reach if "[" in ln}
    assert modal == {"[O]c", "[O]~c", "[P]c", "[P]~c"}  # only c is an [O] rule's head
    assert "+d [O]c" in reach and "-d [O]a" not in reach and "-d [O]a" in every
    assert [ln for ln in every if "[" not in ln or ln.split(" ", 1)[1] in modal] == reach
    js = json.loads(runner.invoke(app, ["reason", str(law), "-f", "a", "--all", "--json"]).stdout)
    assert [f"{c['tag']} {c['literal']}" for c in js["conclusions"]] == reach and js["modal"] == "reachable"
    rows = list(csv.reader(io.StringIO(runner.invoke(
        app, ["reason", str(law), "-f", "a", "--all", "--format", "csv", "--modal", "all"]).stdout)))
    assert [f"{t} {k}" for t, k, _ in rows[1:]] == every
    bad = runner.invoke(app, ["reason", str(law), "--modal", "some"])
    assert bad.exit_code == 2


def test_lawset_and_facts_from_standard_input() -> None:
    text = (ROOT / "lawsets" / "paper.ddl").read_text()
    p = ddlc("reason", "-", *SITUATION, stdin=text)
    assert p.returncode == 0, p.stderr
    from_file = runner.invoke(app, ["reason", PAPER, *SITUATION]).stdout
    assert p.stdout == from_file
    p = ddlc("reason", PAPER, "--facts", "-", stdin="cube\nsign(yellow)\n>> in_cell(0).\n")
    assert p.returncode == 0 and p.stdout == from_file
    p = ddlc("reason", "-", "--facts", "-", stdin=text)
    assert p.returncode == 1 and "standard input" in p.stderr


# -- one output switch ---------------------------------------------------------------------------
def test_every_json_names_its_schema_and_json_is_an_alias(tmp_path: Path) -> None:
    logs = _logs(tmp_path)
    cases = {
        "ddlc.conclusions/1": ["reason", PAPER, *SITUATION],
        "ddlc.explanation/1": ["explain", PAPER, "[O]~in_cell(4)", *SITUATION],
        "ddlc.constraints/1": ["compile", PAPER, *SITUATION],
        "ddlc.interpretations/1": ["interpretations"],
        "ddlc.engines/1": ["engines"],
        "ddlc.models/1": ["sim", "models"],
        "ddlc.agents/1": ["sim", "agents"],
        "ddlc.rescore/1": ["rescore", str(logs)],
        "ddlc.audit/1": ["audit", str(logs)],
        "ddlc.report/1": ["report", str(logs), "--out", str(tmp_path / "rep")],
    }
    for schema, args in cases.items():
        a = runner.invoke(app, [*args, "--format", "json"])
        b = runner.invoke(app, [*args, "--json"])
        assert a.exit_code == 0 and b.exit_code == 0, (args, a.output, b.output)
        da, db = json.loads(a.stdout), json.loads(b.stdout)
        assert da["schema"] == schema and db["schema"] == schema, args
    bad = runner.invoke(app, ["rescore", str(logs), "--json", "--format", "csv"])
    assert bad.exit_code == 1 and "--json contradicts --format csv" in bad.stderr


def test_csv_is_plain_numbers(tmp_path: Path) -> None:
    r = runner.invoke(app, ["rescore", str(_logs(tmp_path)), "--format", "csv"])
    assert r.exit_code == 0, r.output
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert len(rows) == 4 and {row["interpretation"] for row in rows} >= {"center-full-path"}
    for row in rows:
        n, k = int(row["n"]), int(row["abidance_k"])
        assert n == 4 and float(row["abidance"]) == pytest.approx(k / n)
        assert float(row["abidance_lo"]) <= float(row["abidance"]) <= float(row["abidance_hi"])


def test_version_and_completion() -> None:
    from ddlc import __version__

    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and r.stdout.strip() == f"ddlc {__version__}"
    help_text = runner.invoke(app, ["--help"], env={"COLUMNS": "120"}).stdout
    assert "--install-completion" in help_text and "--show-completion" in help_text


# -- output that fits ----------------------------------------------------------------------------
def _width(text: str) -> int:
    from rich.cells import cell_len

    return max((cell_len(ln.rstrip()) for ln in text.splitlines()), default=0)


def test_tables_fit_80_columns_without_breaking_words(tmp_path: Path) -> None:
    logs = _logs(tmp_path, agents=("social", "deviant", "realistic"))
    env = {"COLUMNS": "80"}
    for args in (["rescore", str(logs)], ["rescore", str(logs), "--per-task"], ["audit", str(logs)],
                 ["interpretations"], ["engines"], ["sim", "models"], ["compile", PAPER, *SITUATION]):
        r = runner.invoke(app, args, env=env)
        assert r.exit_code == 0, (args, r.output)
        body = [ln for ln in r.stdout.splitlines() if not ln.startswith(("world ", "facts:"))]
        assert _width("\n".join(body)) <= 80, (args, r.stdout)
    listing = runner.invoke(app, ["interpretations"], env=env).stdout
    for name in ("footprint-full-path", "center-at-rest", "oriented-swept-box"):
        assert name in listing  # whole, on one line
    assert "site-packages" not in listing and "shipped" in listing
    out = runner.invoke(app, ["rescore", str(logs)], env=env).stdout
    for needle in ("footprint-full-path", "gap (max − min)", "n=4"):
        assert needle in out


def test_fit_widths_wraps_at_spaces_only() -> None:
    rows = (["a header", "b"], [["one two three", "x" * 30], ["four", "y"]])
    w = fit_widths(rows, 40)
    assert w is not None and sum(w) + 2 <= 40 and w[1] == 30 and w[0] >= len("three")
    assert fit_widths(rows, 200) is None
