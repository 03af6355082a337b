"""The command line keeps the README's promises (issue 21, item 5): each defect of the issue's
list is a case here, run through the real entry point where the entry point matters."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from test_cli_output import _logs
from typer.testing import CliRunner

from ddlc.cli import app

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()
ENV = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def ddlc(*args: str, cwd: Path = ROOT, stdin: str | None = None, block: tuple[str, ...] = ()) -> Any:
    """``python -m ddlc ARGS`` with pipes; ``block`` makes those modules unimportable, as in a
    core-only install (``pip install ddlc`` without extras)."""
    if block:
        code = (f"import sys; [sys.modules.__setitem__(m, None) for m in {block!r}]; "
                f"sys.argv = ['ddlc', *{list(args)!r}]; from ddlc.__main__ import main; main()")
        cmd = [sys.executable, "-c", code]
    else:
        cmd = [sys.executable, "-m", "ddlc", *args]
    return subprocess.run(cmd, input=stdin, capture_output=True, text=True, cwd=cwd, timeout=120, env=ENV)


def one_error_line(p: Any, *needles: str) -> None:
    assert "Traceback" not in p.stderr, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), p.stderr
    for n in needles:
        assert n in lines[0], lines[0]


# -- tracebacks ------------------------------------------------------------------------------------
def test_plot_out_with_a_suffix_matplotlib_cannot_write_is_one_line(tmp_path: Path) -> None:
    logs = _logs(tmp_path)
    p = ddlc("plot", str(logs), "--id", "social-0", "--out", str(tmp_path / "p.xyz"))
    assert p.returncode == 1
    one_error_line(p, "p.xyz", ".png")
    assert not list(tmp_path.glob("*p.xyz*"))


@pytest.mark.parametrize("args", [
    ["sim", "collect", "--episodes", "99999999999999999999", "--out", "OUT"],
    ["sim", "collect", "--episodes", "2", "--steps", "1000000000000", "--out", "OUT"],
    ["sim", "run", "--variations", "99999999999999999999", "--out", "OUT"],
    ["sim", "run", "--seed", "-5", "--out", "OUT"],
    ["sim", "run", "--seed", str(2**70), "--out", "OUT"],
    ["sim", "run", "--jobs", "100000", "--out", "OUT"],
    ["sim", "run", "--max-steps", "1000000000000", "--out", "OUT"],
    ["sim", "run", "--samples", "1000000000000", "--out", "OUT"],
])
def test_counts_are_bounded_up_front_with_the_limit_named(tmp_path: Path, args: list[str]) -> None:
    args = [str(tmp_path / "out") if a == "OUT" else a for a in args]
    p = ddlc(*args)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "than or equal to" in p.stderr  # "Input should be less than or equal to 1000000"
    assert not (tmp_path / "out").exists()


def test_many_agents_tasks_and_variations_are_refused_before_allocating(tmp_path: Path) -> None:
    p = ddlc("sim", "run", "--agent", "social,deviant", "--variations", "900000", "--out",
             str(tmp_path / "out"))
    assert p.returncode == 1
    one_error_line(p, "1,000,000 episodes")


# -- core-only install -----------------------------------------------------------------------------
CORE = ("mujoco", "torch", "pyarrow", "gymnasium")


@pytest.mark.parametrize(("args", "extra"), [
    (["sim", "collect", "--episodes", "1", "--out", "OUT"], "sim"),
    (["sim", "run", "--out", "OUT"], "sim"),
    (["wm", "train", "--data", "OUT", "--out", "OUT/x.pt"], "sim"),
    (["wm", "eval", "sup", "--data", "OUT"], "sim"),
    (["demo", "--out", "OUT"], "sim"),
    (["sweep", str(ROOT / "sim" / "sweeps" / "smoke.toml"), "--out", "OUT"], "sim"),
    (["reproduce", "--out", "OUT"], "sim"),
    (["export", "LOGS", "--out", "OUT/x.csv"], "export"),
])
def test_a_core_install_names_the_extra_to_install(tmp_path: Path, args: list[str], extra: str) -> None:
    logs = _logs(tmp_path)
    args = [str(tmp_path / "o") if a == "OUT" else a.replace("OUT", str(tmp_path / "o")) for a in args]
    args = [str(logs) if a == "LOGS" else a for a in args]
    p = ddlc(*args, block=CORE)
    assert p.returncode == 1, p.stderr
    one_error_line(p, f"pip install 'ddlc[{extra}]'")
    assert "rerun to retry" not in p.stderr


# -- '-' means standard input / output -------------------------------------------------------------
def test_fmt_dash_formats_stdin_to_stdout(tmp_path: Path) -> None:
    p = ddlc("fmt", "-", cwd=tmp_path, stdin="R1 :a ⇒[O] c\n")
    assert p.returncode == 0, p.stderr
    assert p.stdout == "R1: a => [O] c\n" and not (tmp_path / "-").exists()
    assert ddlc("fmt", "--check", "-", cwd=tmp_path, stdin="R1 :a ⇒[O] c\n").returncode == 1


def test_export_csv_to_dash_is_stdout_and_a_json_suffix_is_refused(tmp_path: Path) -> None:
    pa_csv = pytest.importorskip("pyarrow.csv")
    logs = _logs(tmp_path)
    p = ddlc("export", str(logs), "--format", "csv", "--out", "-", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert not (tmp_path / "-").exists()
    table = pa_csv.read_csv(io.BytesIO(p.stdout.encode()))
    assert table.num_rows == 4 and "id" in table.column_names
    q = ddlc("export", str(logs), "--out", str(tmp_path / "x.json"))
    assert q.returncode == 1
    one_error_line(q, "x.json", ".parquet or .csv")
    assert not (tmp_path / "x.json").exists()


# -- checked up front, not per episode -------------------------------------------------------------
def test_agents_given_twice_run_once() -> None:
    from ddlc.cli.run_cmd import _split

    assert _split("social,social, deviant,social") == ["social", "deviant"]


def test_an_unknown_world_model_fails_before_any_episode(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    pytest.importorskip("torch")
    p = ddlc("sim", "run", "--model", "wm", "--wm", "nope", "--tasks", "0-8", "--variations", "1",
             "--out", str(tmp_path / "out"))
    assert p.returncode == 1
    one_error_line(p, "nope")
    assert not list((tmp_path / "out").glob("*.jsonl")) if (tmp_path / "out").exists() else True


# -- one --format ----------------------------------------------------------------------------------
def _strict(text: str) -> dict[str, Any]:
    def bad(name: str) -> None:
        raise AssertionError(f"{name} is not JSON")

    return json.loads(text, parse_constant=bad)


@pytest.mark.parametrize(("args", "schema"), [
    (["check", "lawsets/paper.ddl"], "ddlc.check/1"),
    (["inputs", "lawsets/paper.ddl"], "ddlc.inputs/1"),
    (["reason", "lawsets/paper.ddl", "-f", "cube"], "ddlc.conclusions/1"),
])
def test_every_printing_command_takes_format_json_with_a_schema(args: list[str], schema: str) -> None:
    r = runner.invoke(app, [*args, "--format", "json"])
    assert r.exit_code == 0, r.output
    assert _strict(r.stdout)["schema"] == schema
    c = runner.invoke(app, [*args, "--format", "csv"])
    assert c.exit_code == 0 and "#" not in c.stdout.splitlines()[0]


def test_reason_json_selects_what_the_table_prints() -> None:
    args = ["reason", "lawsets/paper.ddl", "-f", "cube"]
    for extra in ([], ["--all"]):
        lines = runner.invoke(app, [*args, *extra]).stdout.splitlines()
        doc = _strict(runner.invoke(app, [*args, *extra, "--json"]).stdout)
        assert [f"{c['tag']} {c['literal']}" for c in doc["conclusions"]] == lines


def test_audit_csv_is_one_tidy_table_per_name_with_plain_numbers(tmp_path: Path) -> None:
    pa_csv = pytest.importorskip("pyarrow.csv")
    logs = _logs(tmp_path, agents=("social", "deviant"))
    r = runner.invoke(app, ["audit", str(logs), "--format", "csv"])
    assert r.exit_code == 0, r.output
    assert not any(ln.startswith("#") for ln in r.stdout.splitlines()) and "%" not in r.stdout
    t = pa_csv.read_csv(io.BytesIO(r.stdout.encode()))
    import pyarrow as pa

    assert pa.types.is_integer(t.column("engaged").type)  # counts, not "5 (33.3%)"
    assert sorted(t.column("agent").to_pylist()) == ["deviant", "social"]
    u = runner.invoke(app, ["audit", str(logs), "--format", "csv", "--table", "uptake"])
    assert pa_csv.read_csv(io.BytesIO(u.stdout.encode())).num_rows == 6  # 2 agents x 3 cases
    bad = runner.invoke(app, ["audit", str(logs), "--format", "csv", "--table", "nope"])
    assert bad.exit_code == 1 and "known: rules" in bad.stderr


def test_json_never_holds_nan(tmp_path: Path) -> None:
    logs = _logs(tmp_path)
    r = runner.invoke(app, ["audit", str(logs), "--json"])
    doc = _strict(r.stdout)  # perception_error has no samples: null, not NaN
    assert doc["agents"][0]["perception_error"]["mean"] is None


# -- shipped lawsets by name, from anywhere --------------------------------------------------------
@pytest.mark.parametrize("name", ["paper.ddl", "lawsets/paper.ddl"])
def test_shipped_lawsets_resolve_by_name_outside_the_repository(tmp_path: Path, name: str) -> None:
    for cmd in (["check", name], ["reason", name, "-f", "cube"], ["inputs", name]):
        p = ddlc(*cmd, cwd=tmp_path)
        assert p.returncode == 0, (cmd, p.stderr)


# -- 80 columns, clean help ------------------------------------------------------------------------
def _widest(text: str) -> int:
    return max((len(ln) for ln in text.splitlines()), default=0)


def test_explain_and_rescore_explain_fit_80_columns(tmp_path: Path) -> None:
    p = ddlc("explain", "lawsets/paper.ddl", "[O]~in_cell(4)", "-f", "cube", "-f", "sign(yellow)")
    assert p.returncode == 0 and _widest(p.stdout) <= 80, p.stdout
    assert "contrary-to-duty" in p.stdout  # wrapped, not cut
    logs = _logs(tmp_path)
    for args in (["--explain", "social-1"], ["--per-task"]):
        q = ddlc("rescore", str(logs), *args)
        assert q.returncode == 0 and _widest(q.stdout) <= 80, q.stdout


@pytest.mark.parametrize("cmd", [[], ["reason"], ["check"], ["rescore"], ["sim", "run"], ["wm", "train"],
                                 ["export"], ["audit"]])
def test_help_shows_no_python_types_or_literal_backticks(cmd: list[str]) -> None:
    p = subprocess.run([sys.executable, "-m", "ddlc", *cmd, "--help"], capture_output=True, text=True,
                       cwd=ROOT, env={**ENV, "COLUMNS": "80"}, timeout=60)
    assert p.returncode == 0, p.stderr
    for bad in ("<bool>", "<list[", "``", "<str>", "<int>"):
        assert bad not in p.stdout, (bad, p.stdout)


# -- more commands with --format; calibrate's record checked -----------------------------------------
def test_sweep_dry_run_prints_json_and_csv(tmp_path: Path) -> None:
    spec = str(ROOT / "sim" / "sweeps" / "smoke.toml")
    r = runner.invoke(app, ["sweep", spec, "--out", str(tmp_path / "o"), "--dry-run", "--format", "json"])
    assert r.exit_code == 0, r.output
    doc = _strict(r.stdout)
    assert doc["schema"] == "ddlc.sweep-plan/1"
    assert sum(u["episodes"] for u in doc["units"]) == doc["episodes"]
    c = runner.invoke(app, ["sweep", spec, "--out", str(tmp_path / "o"), "--dry-run", "--format", "csv"])
    assert c.stdout.splitlines()[0].startswith("log,episodes,logged")
    assert len(c.stdout.splitlines()) == len(doc["units"]) + 1


def test_commands_without_rows_do_not_offer_csv() -> None:
    for cmd in (["explain", "lawsets/paper.ddl", "cube"], ["calibrate", "x.jsonl"],
                ["report", "x", "-o", "y"]):
        r = runner.invoke(app, [*cmd, "--format", "csv"])
        assert r.exit_code == 2 and "csv" in r.stderr
        h = subprocess.run([sys.executable, "-m", "ddlc", cmd[0], "--help"], capture_output=True, text=True,
                           cwd=ROOT, env={**ENV, "COLUMNS": "100"}, timeout=60)
        assert "[table|json]" in h.stdout and "json or csv" not in h.stdout


@pytest.mark.parametrize(("record", "needle"), [
    ("delta = 0.01\nn_calibration = 10\n", "coverage_target: expected a number, got missing"),
    ('delta = "wide"\ncoverage_target = 0.9\nn_calibration = 10\n', "delta: expected a number, got str"),
    ("delta = 0.01\ncoverage_target = 0.9\nn_calibration = 1.5\n", "n_calibration: expected an integer"),
])
def test_calibrate_check_names_a_missing_or_mistyped_key(tmp_path: Path, record: str, needle: str) -> None:
    logs = _logs(tmp_path)
    toml = tmp_path / "cal.toml"
    toml.write_text('name = "c"\nbody = "footprint"\ntiming = "full_path"\ncushion = 0.01\n'
                    "[calibration]\n" + record)
    p = ddlc("calibrate", str(logs), "--check", str(toml))
    assert p.returncode == 1
    one_error_line(p, needle, "cal.toml")


# -- impossible geometry, world and lawset at odds -----------------------------------------------------
SITUATION = ["-f", "cube", "-f", "sign(white)", "-f", "in_cell(0)", "-f", "goal_cell(8)"]


def test_compile_warns_when_the_cushion_leaves_no_free_space() -> None:
    ok = runner.invoke(app, ["compile", "lawsets/paper.ddl", *SITUATION, "--json"])
    assert ok.exit_code == 0 and "warning:" not in ok.stderr
    r = runner.invoke(app, ["compile", "lawsets/paper.ddl", *SITUATION, "--cushion", "0.5", "--json"])
    assert r.exit_code == 0
    assert "no free space" in r.stderr and "goal in_cell(8) lies inside an obstacle" in r.stderr


def test_compile_warns_when_world_cells_and_lawset_cells_differ() -> None:
    world = str(ROOT / "interpretations" / "world-grid4x5.toml")
    r = runner.invoke(app, ["compile", "lawsets/paper.ddl", "-f", "cube", "--world", world, "--json"])
    assert r.exit_code == 0
    assert "world 'grid4x5' has cell(s) 9, 10, 11" in r.stderr and "never names" in r.stderr
    same = runner.invoke(app, ["compile", "lawsets/grid4x5.ddl", "-f", "cube", "--world", world, "--json"])
    assert "never names" not in same.stderr and "lacks" not in same.stderr
    other = runner.invoke(app, ["compile", "lawsets/grid4x5.ddl", "-f", "cube", "--json"])
    assert "names cell(s) 9, 10, 11" in other.stderr and "world 'paper' lacks" in other.stderr


# -- issue 26's tracebacks at the command line: names over 255 characters ------------------------------
LONG = "n" * 300


@pytest.mark.parametrize("args", [
    ["reason", f"{LONG}.ddl"], ["check", f"{LONG}.ddl"], ["inputs", f"{LONG}.ddl"],
    ["compile", "lawsets/paper.ddl", "--world", f"{LONG}.toml"], ["rescore", LONG], ["audit", LONG],
    ["rescore", "LOGS", "-i", f"{LONG}.toml"], ["sweep", f"{LONG}.toml", "--out", "OUT"],
    ["sim", "run", "--scenario", f"{LONG}.toml", "--out", "OUT"], ["export", "LOGS", "--out", f"{LONG}.csv"],
    ["plot", "LOGS", "--id", "social-0", "--out", f"{LONG}.png"], ["report", "LOGS", "--out", LONG],
])
def test_names_over_255_characters_are_one_clean_error(tmp_path: Path, args: list[str]) -> None:
    logs = _logs(tmp_path)
    args = [str(logs) if a == "LOGS" else str(tmp_path / "o") if a == "OUT" else a for a in args]
    p = ddlc(*args, cwd=tmp_path)
    out = p.stdout + p.stderr  # check prints its diagnostics on stdout
    assert p.returncode == 1 and "Traceback" not in out, out
    assert "too long" in out.lower() or "longer than 255" in out
