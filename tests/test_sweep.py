"""``ddlc sweep``: spec parsing and rejection, local vs Ray logs, resume after a kill."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ddlc.errors import DdlcError
from ddlc.sweep import LocalExecutor, canonical, load_spec, ray_available, run_sweep

TWO_UNITS = """
[sweep]
name = "two"
batch = 2
tasks = "0-8,3-5"
variations = 2
[[grid]]
agent = ["social", "deviant"]
samples = 48
strokes = 24
"""


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _logs(folder: Path) -> dict[str, list[dict]]:
    return {
        f.name: [json.loads(line) for line in f.read_text().splitlines() if line.strip()]
        for f in sorted(folder.glob("*.jsonl"))
    }


def test_grid_expands_to_units_with_run_keys(tmp_path):
    p = _spec(tmp_path, """
[sweep]
variations = 3
tasks = ["0-8", "1-7"]
[[grid]]
agent = ["social", "deviant"]
cushion = [0.0, 0.04]
seed = [0, 1]
[[grid]]
agent = "social"
scenario = "paper-insertion"
[[grid]]
agent = "social"
cushion = 0.04
variations = 5
[resources]
num_cpus = 1
[resources.physics]
num_cpus = 2
""")
    sp = load_spec(p)
    files = sorted(sp.units)
    assert len(files) == 2 * 2 * 2 + 1
    assert "social-baseline.jsonl" in files and "social-baseline-d0.04-seed1.jsonl" in files
    assert "social-insertion.jsonl" in files
    u = sp.units["social-baseline-d0.04.jsonl"]
    assert u.key == "d0.04" and u.cfg.cushion == 0.04
    # the third grid adds variations 3-4 to the same unit; nothing is duplicated
    assert len(u.episodes) == 2 * 5 and len(sp.units["social-baseline.jsonl"].episodes) == 6
    assert list(u.episodes)[0] == "social-baseline-d0.04-0to8-v000"
    assert u.resources == {"num_cpus": 1}
    assert sp.n_episodes == 9 * 6 + 4  # 9 units x 6 episodes, plus the 4 grid 3 adds


@pytest.mark.parametrize(
    "body, key, what",
    [
        ('[[grid]]\nagent = ["social", "robber"]', "grid[0]", "robber"),
        ("[[grid]]\nagent = []", "grid[0].agent", "empty axis"),
        ('[[grid]]\nagent = "social"\ncushion = []', "grid[0].cushion", "empty axis"),
        ('[[grid]]\nagent = "social"\ncushoin = [0.1]', "grid[0].cushoin", "unknown key"),
        ('[sweep]\nbatch = 0\n[[grid]]\nagent = "social"', "sweep.batch", "integer >= 1"),
        ('[sweep]\nfoo = 1\n[[grid]]\nagent = "social"', "sweep.foo", "unknown key"),
        ('[grids]\nagent = "social"', "grids", "unknown table"),
        ("[sweep]\nname = 'x'", "grid", "at least one [[grid]]"),
        ('[[grid]]\nagent = "social"\nsamples = [1, 2]', "grid[0].samples", "a setting"),
        ('[[grid]]\nagent = "social"\nexperiment = "party"', "grid[0]", "unknown experiment"),
        ('[[grid]]\nagent = "social"\nscenario = ["paper-baseline", "party"]', "grid[0]", "party"),
        ('[[grid]]\nagent = "social"\nscenario = "paper-baseline"\nexperiment = "baseline"',
         "grid[0].scenario", "not both"),
        ('[[grid]]\nagent = "social"\ntasks = "0-4-9"', "grid[0].tasks", "--tasks"),
        ('[[grid]]\nagent = "social"\nvariations = 0', "grid[0].variations", "integer >= 1"),
        ('[[grid]]\nagent = "social"\n[resources]\ngpu = 1', "resources.gpu", "unknown key"),
        ("[[grid]]\nmodel = 'analytic'", "grid[0].agent", "missing"),
    ],
)
def test_bad_specs_are_clear_errors(tmp_path, body, key, what):
    p = _spec(tmp_path, body)
    with pytest.raises(DdlcError) as e:
        load_spec(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}: {key}"), msg
    assert what in msg


def test_bad_spec_on_the_command_line(tmp_path):
    from typer.testing import CliRunner

    from ddlc.cli import app

    p = _spec(tmp_path, "[[grid]]\nagent = []")
    r = CliRunner().invoke(app, ["sweep", str(p), "--out", str(tmp_path / "o")])
    assert r.exit_code != 0 and isinstance(r.exception, DdlcError)
    r = CliRunner().invoke(app, ["sweep", str(_spec(tmp_path, TWO_UNITS, "ok.toml")),
                                 "--out", str(tmp_path / "o"), "--executor", "spark"])
    assert isinstance(r.exception, DdlcError) and "--executor" in str(r.exception)


@pytest.mark.sim
def test_local_and_ray_give_identical_logs(tmp_path):
    pytest.importorskip("mujoco")
    why = ray_available()
    if why:
        pytest.skip(f"Ray cannot be imported here: {why}")
    from ddlc.sweep import RayExecutor

    sp = load_spec(_spec(tmp_path, TWO_UNITS))
    a = run_sweep(sp, tmp_path / "local", LocalExecutor(2), fsync=False)
    b = run_sweep(sp, tmp_path / "ray", RayExecutor(num_cpus=2), fsync=False)
    assert a.written == b.written == 8 and not a.failed and not b.failed
    la, lb = _logs(tmp_path / "local"), _logs(tmp_path / "ray")
    assert sorted(la) == ["deviant-baseline.jsonl", "social-baseline.jsonl"] == sorted(lb)
    for f in la:
        assert [canonical(e) for e in la[f]] == [canonical(e) for e in lb[f]]
        assert [e["id"] for e in la[f]] == list(sp.units[f].episodes)  # batch order
    # the logs differ only in wall time: and episodes really differ from each other
    assert la["social-baseline.jsonl"][0]["steps"] != la["deviant-baseline.jsonl"][0]["steps"]
    again = run_sweep(sp, tmp_path / "local", LocalExecutor(2), fsync=False)
    assert again.written == 0 and again.skipped == 8


@pytest.mark.sim
def test_killed_sweep_resumes_without_loss_or_duplicates(tmp_path):
    pytest.importorskip("mujoco")
    spec = _spec(tmp_path, TWO_UNITS.replace("variations = 2", "variations = 4").replace(
        "batch = 2", "batch = 1"))
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "ddlc", "sweep", str(spec), "--out", str(out), "--jobs", "2"]
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen(cmd, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            n = sum(len(v) for v in _logs(out).values()) if out.exists() else 0
            if n >= 3 or proc.poll() is not None:
                break
            time.sleep(0.05)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    before = sum(len(v) for v in _logs(out).values())
    assert 0 < before < 16, "the sweep should have been killed part-way"
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{before} already logged" in r.stderr
    sp = load_spec(spec)
    logs = _logs(out)
    for f, u in sp.units.items():
        ids = [e["id"] for e in logs[f]]
        assert sorted(ids) == sorted(u.episodes)  # none lost, none twice
        assert len(ids) == len(set(ids))


@pytest.mark.sim
def test_failures_are_retried_then_reported_and_rerun(tmp_path):
    pytest.importorskip("mujoco")
    spec = _spec(tmp_path, TWO_UNITS)
    sp = load_spec(spec)
    # make every task of one unit fail on the worker: its lawset vanishes after parsing
    bad = next(iter(sp.units.values()))
    gone = tmp_path / "gone.ddl"
    import dataclasses

    bad.cfg = dataclasses.replace(bad.cfg, lawset=str(gone))
    res = run_sweep(sp, tmp_path / "o", LocalExecutor(2), fsync=False)
    assert res.written == 4 and len(res.failed) == 4
    assert res.retried == 2 * sp.retries  # two batches, each retried twice
    assert all("gone.ddl" in err for _, err in res.failed)
    sp2 = load_spec(spec)
    res2 = run_sweep(sp2, tmp_path / "o", LocalExecutor(2), fsync=False)
    assert res2.skipped == 4 and res2.written == 4 and not res2.failed


@pytest.mark.sim
def test_reproduce_smoke_end_to_end(tmp_path):
    """`ddlc reproduce --scale smoke` (CI): sweep, rescore, audit, report, reproduction.md."""
    pytest.importorskip("mujoco")
    from typer.testing import CliRunner

    from ddlc.cli import app
    from ddlc.reproduce import spec_path

    out = tmp_path / "repro"
    r = CliRunner().invoke(app, ["reproduce", "--scale", "smoke", "--out", str(out), "--jobs", "2"])
    assert r.exit_code == 0, r.output
    sp = load_spec(spec_path("smoke"))
    logs = _logs(out / "episodes")
    assert sorted(logs) == sorted(sp.units)
    assert all(len(logs[f]) == len(u.episodes) == 16 for f, u in sp.units.items())
    md = (out / "reproduction.md").read_text()
    for result in ("Q1 social success", "Q1 social abidance", "Q1 social / realistic abidance",
                   "Q2 oracle abidance", "Q4 social abidance with cushion", "Q4 cushion lift",
                   "Q5 sign uptake, centre forbidden", "Q5 sign uptake, centre licensed",
                   "Q3 insertion: in the centre", "Q3 insertion: CTD duty repaired",
                   "Q6 error per executed action, p99", "Q6 reasoning time", "Q6 planning time",
                   "Table 2 social: abidance at rest, footprint", "Table 2 deviant: interpretation spread",
                   "Table 3 R10", "Q1 social success (learned model)",
                   "Q3 insertion: returned to start (learned model)",
                   "Q6 error per executed action, p90 (m) (learned model)",
                   "Table 3 R10 repair duty: false positives / engaged (learned model)"):
        assert f"| {result}" in md, result
    rows = [line for line in md.splitlines() if line.startswith("| Q") or line.startswith("| Table")]
    assert len(rows) >= 39
    assert all(len(re.findall(r"(?<!\\)\|", line)) == 8 for line in rows)  # 7 cells each
    # ours agrees with a direct rescoring of the same log
    scores = json.loads((out / "rescore.json").read_text())
    soc = scores["social-baseline"]["by_interpretation"]["footprint-full-path"]["abidance"]
    assert f"({soc['k']}/{soc['n']}) | " in next(x for x in rows if x.startswith("| Q1 social abidance"))
    assert (out / "report" / "report.md").exists() and (out / "audit.json").exists()
    # Q6 pools the three model-based agents (the paper's scope); per-arm times cover every arm
    q6 = next(x for x in rows if x.startswith("| Q6 error per executed action, mean (m) |"))
    assert "social-baseline + deviant-baseline + realistic-baseline" in q6
    times = md.split("## Time per arm", 1)[1]
    assert all(f"| {Path(f).stem} | 16 |" in times for f in sp.units)
    # a rerun resumes: nothing left to run
    r = CliRunner().invoke(app, ["reproduce", "--scale", "smoke", "--out", str(out)])
    assert r.exit_code == 0 and f"{sp.n_episodes} already logged" in r.output
