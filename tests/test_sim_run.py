"""``ddlc sim run`` is a one-unit sweep: ``--jobs 2``, ``--jobs 1`` and ``ddlc sweep`` of the same
unit write the same logs; its workers die with it; a stopped run keeps whole episodes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from procs import assert_interrupted, children, outlived, reaped, stop

from ddlc.experiments.sweep import LocalExecutor, canonical, load_spec, run_sweep

pytestmark = pytest.mark.sim
pytest.importorskip("mujoco")

ARGS = ["--agent", "social,deviant", "--tasks", "0-8,3-5", "--variations", "2", "--samples", "48",
        "--strokes", "24"]
SPEC = """
[sweep]
tasks = "0-8,3-5"
variations = 2
[[grid]]
agent = ["social", "deviant"]
samples = 48
strokes = 24
"""


def _lines(folder: Path) -> dict[str, list[dict]]:
    return {f.name: [json.loads(x) for x in f.read_text().splitlines()]
            for f in sorted(folder.glob("*.jsonl"))}


def test_jobs_2_jobs_1_and_a_sweep_of_the_unit_write_the_same_logs(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from ddlc.cli import app

    for jobs in ("1", "2"):
        r = CliRunner().invoke(app, ["sim", "run", *ARGS, "--jobs", jobs, "--out", str(tmp_path / jobs)])
        assert r.exit_code == 0, r.output
        assert "8 episodes written, 0 already logged (skipped), 0 failed" in r.output
    (tmp_path / "spec.toml").write_text(SPEC)
    sp = load_spec(tmp_path / "spec.toml")
    res = run_sweep(sp, tmp_path / "sweep", LocalExecutor(2), fsync=False)
    assert res.written == 8 and not res.failed
    one, two, swept = (_lines(tmp_path / d) for d in ("1", "2", "sweep"))
    assert sorted(one) == sorted(two) == sorted(swept) == sorted(sp.units) == [
        "deviant-baseline.jsonl", "social-baseline.jsonl"]
    for f in one:
        # line for line: the same episodes in the sweep's order (variation-major), wall time aside
        assert [canonical(e) for e in one[f]] == [canonical(e) for e in two[f]] == [
            canonical(e) for e in swept[f]]
        assert [e["id"] for e in one[f]] == list(sp.units[f].episodes)
    assert one["social-baseline.jsonl"][0]["steps"] != one["deviant-baseline.jsonl"][0]["steps"]
    assert not (tmp_path / "1" / "sweep-times.csv").exists()  # sim run's folder holds only its logs
    r = CliRunner().invoke(app, ["sim", "run", *ARGS, "--jobs", "2", "--out", str(tmp_path / "1")])
    assert r.exit_code == 0 and "0 episodes written, 8 already logged (skipped)" in r.output


#: Long episodes (the physics oracle with a big tree), so that both workers are busy when the
#: driver is stopped.
SLOW = ["--agent", "oracle", "--tasks", "0-8,3-5,1-7,2-6", "--variations", "2", "--samples", "512",
        "--strokes", "64", "--jobs", "2"]


def _start(out: Path) -> tuple[subprocess.Popen, set[int]]:
    cmd = [sys.executable, "-m", "ddlc", "sim", "run", *SLOW, "--out", str(out)]
    proc = subprocess.Popen(cmd, env={**os.environ, "MUJOCO_GL": "egl"}, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    workers: set[int] = set()
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and len(workers) < 2:
        workers = children(proc.pid, b"spawn_main")
        time.sleep(0.1)
    assert len(workers) == 2, "the pool never started"
    time.sleep(2.0)  # the workers have run their initializer and are planning
    return proc, workers



@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see the workers")
def test_workers_die_with_a_sigkilled_sim_run(tmp_path: Path) -> None:
    proc, workers = _start(tmp_path / "o")
    with reaped(proc):
        proc.kill()  # the driver only: no handler runs, the workers are not signalled
        proc.wait()
    assert not outlived(workers, 10), "workers outlived the SIGKILLed `sim run --jobs 2`"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see the workers")
def test_a_terminated_sim_run_stops_at_once_and_keeps_its_logs(tmp_path: Path) -> None:
    out = tmp_path / "o"
    proc, workers = _start(out)
    with reaped(proc):
        err, stopped = stop(proc, signal.SIGTERM)
    assert_interrupted(proc, err, stopped, "episodes")
    assert not outlived(workers, 5), "workers outlived the stopped run"
    from ddlc.episodes import read_episodes

    logs = sorted(out.glob("*.jsonl"))
    eps = list(read_episodes(logs, validate=True))  # whole episodes only, every one valid
    assert len({e.id for e in eps}) == len(eps) < 8
