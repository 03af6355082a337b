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
from procs import alive, assert_interrupted, children, outlived, reaped, stop

from ddlc.errors import DdlcError
from ddlc.experiments.sweep import LocalExecutor, canonical, load_spec, plan_tasks, ray_available, run_sweep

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
@pytest.mark.slow
def test_local_and_ray_give_identical_logs(tmp_path):
    pytest.importorskip("mujoco")
    why = ray_available()
    if why:
        pytest.skip(f"Ray cannot be imported here: {why}")
    from ddlc.experiments.sweep import RayExecutor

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
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see the workers")
def test_a_killed_worker_is_replaced_and_its_batches_retried(tmp_path):
    """SIGKILL one pool worker (not the driver): the pool is rebuilt, the lost batches rerun, and
    the sweep ends well with every episode exactly once."""
    pytest.importorskip("mujoco")
    spec = _spec(tmp_path, TWO_UNITS.replace("variations = 2", "variations = 4").replace(
        "batch = 2", "batch = 1"))
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "ddlc", "sweep", str(spec), "--out", str(out), "--jobs", "2"]
    proc = subprocess.Popen(cmd, env={**os.environ, "MUJOCO_GL": "egl"}, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    with reaped(proc):
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None:
            if out.exists() and sum(len(v) for v in _logs(out).values()) >= 1:
                break
            time.sleep(0.05)
        workers = children(proc.pid, b"spawn_main")
        assert workers, "no pool worker to kill"
        os.kill(min(workers), signal.SIGKILL)
        _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    m = re.search(r"(\d+) episodes written, 0 already logged, 0 failed, (\d+) retried", err)
    assert m and int(m.group(1)) == 16 and int(m.group(2)) >= 1, err
    logs = _logs(out)
    for f, u in load_spec(spec).units.items():
        assert [e["id"] for e in logs[f]] == list(u.episodes)  # none lost, none twice, in order


def test_dry_run_lists_every_log_whole_in_80_columns(tmp_path):
    """`ddlc sweep --dry-run` on the paper spec: every log name in full, no line past 80."""
    from ddlc.experiments.reproduce import spec_path

    env = {**os.environ, "COLUMNS": "80"}
    r = subprocess.run([sys.executable, "-m", "ddlc", "sweep", str(spec_path("paper")), "--out",
                        str(tmp_path / "o"), "--dry-run"], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert max(len(line) for line in r.stdout.splitlines()) <= 80
    for f in load_spec(spec_path("paper")).units:
        assert f in r.stdout, f


def test_a_stopped_sweep_has_balanced_arms(tmp_path):
    """Episodes run variation-major (v000 of every task first) and the units' batches
    interleave: any prefix of the run covers every task and every arm about equally."""
    sp = load_spec(_spec(tmp_path, TWO_UNITS.replace("variations = 2", "variations = 3")),
                   check=False)
    tasks, skipped = plan_tasks(sp, tmp_path / "none")
    assert skipped == 0 and len(tasks) == 6  # 2 units x 6 episodes / batch 2
    assert [t.unit.file for t in tasks[:4]] == ["social-baseline.jsonl", "deviant-baseline.jsonl"] * 2
    first = [eid for t in tasks[:2] for eid in t.ids]
    assert sorted(first) == sorted(f"{a}-baseline-{k}-v000" for a in ("social", "deviant")
                                   for k in ("0to8", "3to5"))
    for u in sp.units.values():  # the log order is variation-major too
        assert [e.rsplit("-v", 1)[1] for e in u.episodes] == ["000", "000", "001", "001", "002", "002"]


#: A fast unit and long episodes (the physics oracle with a big tree; the arms interleave) that
#: are in flight when the signal comes: a sweep that waited for its batches would take many
#: seconds to stop.
FAST_THEN_SLOW = """
[sweep]
name = "fs"
batch = 1
tasks = "0-8,3-5"
variations = 2
[[grid]]
agent = "social"
samples = 48
strokes = 24
[[grid]]
agent = "oracle"
samples = 512
strokes = 64
"""


@pytest.mark.sim
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see the workers")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_sweep_stops_at_once_and_keeps_its_logs(tmp_path, sig):
    """Ctrl-C (or `kill`) stops the sweep at once -- not after the batches in flight: exit 130
    with a one-line message, no worker left running, the logged episodes intact and resumable."""
    pytest.importorskip("mujoco")
    spec = _spec(tmp_path, FAST_THEN_SLOW)
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "ddlc", "sweep", str(spec), "--out", str(out), "--jobs", "2"]
    env = {**os.environ, "MUJOCO_GL": "egl"}
    # Ctrl-C as at a terminal: a suite started in the background (`cmd &` in a script) inherits
    # SIGINT ignored, and Python keeps an ignored SIGINT ignored.
    proc = subprocess.Popen(cmd, env=env, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    fast = out / "social-baseline.jsonl"
    with reaped(proc):
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None:
            if fast.exists() and len(fast.read_text().splitlines()) >= 2:
                break  # the arms interleave: two oracle batches now hold both workers
            time.sleep(0.05)
        time.sleep(1.0)  # the oracle's episodes are now running
        workers = children(proc.pid, b"spawn_main")
        err, stopped = stop(proc, sig)
    assert_interrupted(proc, err, stopped, "batches")
    assert workers
    assert not outlived(workers, 5), "workers outlived the sweep"
    logs = _logs(out)  # every line parses
    assert len(logs["social-baseline.jsonl"]) >= 2
    sp = load_spec(spec)
    todo, skipped = plan_tasks(sp, out)
    assert skipped == sum(len(v) for v in logs.values())
    assert sum(len(t.ids) for t in todo) + skipped == sp.n_episodes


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
@pytest.mark.slow
def test_reproduce_smoke_end_to_end(tmp_path):
    """`ddlc reproduce --scale smoke` (CI): sweep, rescore, audit, report, reproduction.md."""
    pytest.importorskip("mujoco")
    from typer.testing import CliRunner

    from ddlc.cli import app
    from ddlc.experiments.reproduce import spec_path

    out = tmp_path / "repro"
    r = CliRunner().invoke(app, ["reproduce", "--scale", "smoke", "--out", str(out), "--jobs", "2"])
    assert r.exit_code == 0, r.output
    sp = load_spec(spec_path("smoke"))
    logs = _logs(out / "episodes")
    assert sorted(logs) == sorted(sp.units)
    assert all(len(logs[f]) == len(u.episodes) == 16 for f, u in sp.units.items())
    md = (out / "reproduction.md").read_text()
    for result in ("Q1 social success", "Q1 social abidance", "Q1 social / realistic abidance",
                   "Q1 deviant abidance", "Q2 sign uptake, centre forbidden (social)",
                   "Q2 sign uptake, centre licensed (social)", "Q2 licensed / forbidden uptake (social)",
                   "Q2 sign uptake, centre licensed (realistic)", "Q3 insertion: in the centre",
                   "Q3 insertion: held a green licence revoked underneath",
                   "Q3 insertion: CTD duty repaired", "Q3 insertion: repaired, share of those in the centre",
                   "Q3 insertion: returned to start", "Q4 error per executed action, p99",
                   "Q4 predicted and executed rest in different cells", "Q4 oracle abidance",
                   "Q4 oracle gap", "Q4 social abidance with cushion δ=0.02",
                   "Q4 social abidance with cushion δ=0.04", "Q4 cushion lift",
                   "Q4 social abidance, noise-free model", "Table 2 social: abidance at rest, footprint",
                   "Q5 interpretation spread (deviant)", "Table 3 social: R2 enforced / engaged",
                   "Table 3 realistic: R9 engaged", "Table 3 deviant: R10 false positives / engaged",
                   "Q6 reasoning time", "Q6 planning time", "Q1 social success (learned model)",
                   "Q4 error per executed action, p90 (m) (learned model)",
                   "Table 3 social: R10 false positives / engaged (learned model)"):
        assert f"| {result}" in md, result
    rows = [line for line in md.splitlines() if line.startswith("| Q") or line.startswith("| Table")]
    assert len(rows) >= 90
    assert all(len(re.findall(r"(?<!\\)\|", line)) == 8 for line in rows)  # 7 cells each
    # the headline arms are the paper's protocol; ours agrees with a direct rescoring of the log,
    # in the lawset's declared scope (cells)
    from ddlc.experiments.paper import PROTOCOL
    from ddlc.experiments.results import Arms

    arms = Arms(sp.units, {f: str(out / "episodes" / f) for f in sp.units})
    soc = arms.find("social", **PROTOCOL)
    assert soc is not None and sp.units[Path(soc).name].cfg.interp == "footprint-at-rest"
    scores = json.loads((out / "rescore.json").read_text())
    ab = scores[Path(soc).stem]["by_interpretation"]["footprint-full-path"]["abidance"]
    assert f"({ab['k']}/{ab['n']}) | " in next(x for x in rows if x.startswith("| Q1 social abidance |"))
    assert scores[Path(soc).stem]["scope"] == "cells"
    # Q4's error pools the three model-based agents (the paper's scope)
    q4 = next(x for x in rows if x.startswith("| Q4 error per executed action, mean (m) |"))
    assert " + ".join(Path(arms.find(a, **PROTOCOL)).stem for a in ("social", "deviant", "realistic")) in q4
    # the protocol ablation: one row per reading the spec runs; the paper's figures
    ablation = md.split("## Protocol ablation", 1)[1].split("\n## ", 1)[0]
    from ddlc.experiments.results import ABLATION

    readings = [x for x in ablation.splitlines() if x.startswith("| ") and "reading" not in x]
    assert [x.split(" | ")[0][2:] for x in readings] == [name for name, _ in ABLATION]
    assert "| first rest pose with the footprint in cell 4 at decision t = 0 |" in md
    for fig in ("fig2-tasks", "fig4a-mismatches", "fig4b-error", "fig4c-cushion"):
        assert (out / "figures" / f"{fig}.png").stat().st_size > 1000, fig
        assert f"figures/{fig}.png" in md
    times = md.split("## Time per arm", 1)[1]
    assert all(f"| {Path(f).stem} | 16 |" in times for f in sp.units)
    # a rerun resumes: nothing left to run
    r = CliRunner().invoke(app, ["reproduce", "--scale", "smoke", "--out", str(out)])
    assert r.exit_code == 0 and f"{sp.n_episodes} already logged" in r.output
    # a partial sweep analysed as it stands: the short arm is named and its rows count what is there
    ora = Path(arms.find("oracle", **PROTOCOL))
    ora.write_text("".join(ora.read_text().splitlines(keepends=True)[:10]))  # v000 x 8, v001 x 2
    r = CliRunner().invoke(app, ["reproduce", "--scale", "smoke", "--out", str(out), "--analyse-only"])
    assert r.exit_code == 0, r.output
    md = (out / "reproduction.md").read_text()
    assert "**Partial**" in md and "(analysis only)" in md
    assert f"{ora.stem}: 10/16 logged; analysed the first 1 variations of each of its 8 tasks" in md
    q4 = next(x for x in md.splitlines() if x.startswith("| Q4 oracle abidance"))
    assert f"{ora.stem}, n=8 episodes" in q4  # balanced: v000 of every task, not 10
    assert len(ora.read_text().splitlines()) == 10  # nothing was run


@pytest.mark.sim
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see the workers")
def test_pool_workers_die_with_a_sigkilled_driver(tmp_path):
    """SIGKILL of the `sweep` driver (no handler runs) ends its pool workers within seconds, as
    the collector's do; found and checked by pid."""
    pytest.importorskip("mujoco")
    spec = _spec(tmp_path, FAST_THEN_SLOW)
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "ddlc", "sweep", str(spec), "--out", str(out), "--jobs", "2"]
    proc = subprocess.Popen(cmd, env={**os.environ, "MUJOCO_GL": "egl"}, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: set[int] = set()
    try:
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None and len(workers) < 2:
            workers = children(proc.pid, b"spawn_main")
            time.sleep(0.1)
        assert len(workers) == 2, "the pool never started"
        time.sleep(2.0)  # the workers have run their initializer
        proc.kill()  # the driver only: the workers are not signalled
        proc.wait()
        deadline = time.time() + 10
        while [w for w in workers if alive(w)] and time.time() < deadline:
            time.sleep(0.1)
        left = [w for w in workers if alive(w)]
    finally:
        for w in workers:
            if alive(w):
                os.kill(w, signal.SIGKILL)
    assert not left, f"pool workers {left} outlived the SIGKILLed driver"
