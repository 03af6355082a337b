"""Every command that writes a file, under real faults (issue 26, item 3).

For each writer: ``--out /dev/full`` is one clean error line and exit 1; a write that fails
part-way (``RLIMIT_FSIZE``: the kernel refuses to grow any file past a few bytes, as a full disk
does) is one clean error line, exit 1, nothing under the final name and no temporary file left;
and the writers that take seconds, SIGKILLed while they write, leave nothing under the final name
(or a complete file), and an append-only episode log only whole lines.  Every writer goes through
:mod:`ddlc.files` (atomic: temporary file, fsync, rename) or the episode log's one-write append.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_faults import ROOT, _cli_logs, _ddlc, _env

DEV_FULL = pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
SPEC = """[sweep]
name = "tiny"
batch = 1
tasks = "0-8"
variations = 1
[[grid]]
agent = "social"
samples = 16
strokes = 8
"""
SIM_RUN = ["sim", "run", "--agent", "social", "--variations", "1", "--tasks", "0-8", "--samples", "16",
           "--strokes", "8"]


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> dict[str, Path]:
    """The inputs the writers read: an episode log, a lawset copy, a sweep spec, a tiny dataset."""
    root = tmp_path_factory.mktemp("writers")
    (root / "spec.toml").write_text(SPEC)
    (root / "law.ddl").write_text("".join(f"r{i}: a{i} => a{i + 1}\n" for i in range(20)))
    return {"LOGS": _cli_logs(root), "SPEC": root / "spec.toml", "LAW": root / "law.ddl", "ROOT": root}


def _dataset(data: dict[str, Path]) -> Path:
    ds = data["ROOT"] / "ds"
    if not (ds / "manifest.json").exists():
        from ddlc.harness.sim.collect import CollectConfig, collect

        collect(ds, 4, CollectConfig(steps=2, seed=3), progress=False)
    return ds


#: name -> (argv with LOGS / SPEC / LAW / DS / OUT placeholders, what OUT is: a file or a folder)
WRITERS: dict[str, tuple[list[str], str]] = {
    "export-csv": (["export", "LOGS", "--out", "OUT"], ".csv"),
    "export-parquet": (["export", "LOGS", "--out", "OUT"], ".parquet"),
    "calibrate": (["calibrate", "LOGS", "--coverage", "0.5", "--out", "OUT"], ".toml"),
    "plot": (["plot", "LOGS", "--id", "social-0", "--out", "OUT"], ".png"),
    "report": (["report", "LOGS", "--out", "OUT"], "folder"),
    "convert": (["convert", "LAW", "OUT", "--to", "dfl"], ".dfl"),
    "test": (["test", "--format", "junit", "--out", "OUT"], ".xml"),
    "wm-train": (["wm", "train", "--data", "DS", "--steps", "2", "--probe-steps", "2", "--transition-steps",
                  "2", "--state-steps", "2", "--rollout", "1", "--threads", "1", "--out", "OUT"], ".pt"),
    "sim-run": ([*SIM_RUN, "--out", "OUT"], "folder"),
    "sweep": (["sweep", "SPEC", "--out", "OUT", "--jobs", "1"], "folder"),
    "sim-collect": (["sim", "collect", "-n", "2", "-T", "1", "--seed", "3", "-q", "--out", "OUT"], "folder"),
}
NEEDS = {"export-parquet": "pyarrow", "plot": "matplotlib", "report": "matplotlib", "wm-train": "torch",
         "sim-run": "mujoco", "sweep": "mujoco", "export-csv": "pyarrow", "sim-collect": "mujoco"}


def _argv(name: str, data: dict[str, Path], out: str) -> list[str]:
    pytest.importorskip(NEEDS.get(name, "json"))
    argv, _ = WRITERS[name]
    subst = {k: str(v) for k, v in data.items()}
    if "DS" in argv:
        subst["DS"] = str(_dataset(data))
    return [out if a == "OUT" else subst.get(a, a) for a in argv]


def _target(name: str, folder: Path) -> Path:
    kind = WRITERS[name][1]
    return folder / "o" if kind == "folder" else folder / f"x{kind}"


def _one_error(p: subprocess.CompletedProcess[str], *needles: str) -> None:
    """Exit 1, no traceback, one ``error:`` line (the last; a progress line may precede it)."""
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    errors = [ln for ln in lines if ln.startswith("error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0], p.stderr
    for n in needles:
        assert n in errors[0], errors[0]


#: files a command appends to, line by line: episode logs and a sweep's sweep-times.csv
APPEND_ONLY = (".jsonl", ".csv")


def _whole_lines(folder: Path) -> None:
    """Every append-only file under ``folder`` holds whole lines only (episode logs: JSON)."""
    for log in (f for f in folder.rglob("*") if f.suffix in APPEND_ONLY and not f.name.startswith(".")):
        text = log.read_text()
        assert not text or text.endswith("\n"), f"{log}: a torn last line"
        if log.suffix == ".jsonl":
            for line in text.splitlines():
                json.loads(line)


@DEV_FULL
@pytest.mark.parametrize("name", list(WRITERS))
def test_dev_full_is_one_clean_error(data, name: str) -> None:
    p = _ddlc(*_argv(name, data, "/dev/full"))
    _one_error(p, "/dev/full")


@pytest.mark.parametrize("name", list(WRITERS))
def test_a_write_that_fails_part_way_leaves_nothing_under_the_final_name(data, tmp_path, name: str) -> None:
    argv = _argv(name, data, str(_target(name, tmp_path)))
    before = sorted(tmp_path.iterdir())
    p = _ddlc(*argv, fsize=64)  # past 64 bytes every file write fails (EFBIG), as on a full disk
    _one_error(p)
    target = _target(name, tmp_path)
    if WRITERS[name][1] == "folder":  # a folder the command creates: no file in it is partial
        assert not [f for f in target.rglob("*") if f.is_file() and f.stat().st_size
                    and f.suffix not in APPEND_ONLY], sorted(target.rglob("*"))
        _whole_lines(target)
        assert not list(target.rglob(".*tmp*"))
    else:
        assert sorted(tmp_path.iterdir()) == before  # neither the final name nor a temporary file
    ok = _ddlc(*argv)  # the control: without the fault the same command writes its output
    assert ok.returncode == 0, ok.stderr
    assert target.is_file() or any(f.is_file() for f in target.rglob("*"))


@pytest.mark.parametrize("name", ["report", "wm-train", "sim-run", "sweep", "sim-collect"])
def test_sigkill_while_writing_leaves_no_partial_file(data, tmp_path, name: str) -> None:
    """Killed as soon as a temporary output (or a log line) appears, else after 60 s: the final
    names hold nothing partial (atomic files are absent or complete, logs whole lines)."""
    target = _target(name, tmp_path)
    argv = _argv(name, data, str(target))
    proc = subprocess.Popen([sys.executable, "-m", "ddlc", *argv], cwd=ROOT, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    folder = target if target.suffix == "" else target.parent
    try:
        deadline = time.time() + 60
        while time.time() < deadline and proc.poll() is None:
            if folder.exists() and any(next(folder.rglob(p), None) for p in (".*.tmp*", "*.jsonl")):
                break
            time.sleep(0.002)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(30)
    for f in folder.rglob("*") if folder.exists() else ():
        if not f.is_file() or ".tmp" in f.name:
            continue  # a hidden temporary file a SIGKILL cannot clean up never has a final name
        if f.suffix == ".png":
            assert f.read_bytes().endswith(b"IEND\xaeB`\x82"), f  # a whole PNG
        elif f.suffix == ".pt":
            from ddlc.harness.wm.checkpoint import read_checkpoint

            read_checkpoint(f)
        elif f.suffix == ".npz":
            from ddlc.harness.sim.collect import load_episode

            load_episode(f)
        elif f.name == "manifest.json":
            json.loads(f.read_text())
    _whole_lines(folder)


def test_fmt_in_place_keeps_the_old_text_when_the_write_fails(data, tmp_path) -> None:
    p = tmp_path / "law.ddl"
    p.write_text("R1:  a=>b\n")
    before = sorted(tmp_path.iterdir())
    r = _ddlc("fmt", str(p), fsize=4)
    _one_error(r, "law.ddl")
    assert p.read_text() == "R1:  a=>b\n" and sorted(tmp_path.iterdir()) == before
