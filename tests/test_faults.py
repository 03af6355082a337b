"""Data safety under faults and hostile files (issue 15): killed collectors, full disks, torn and
truncated files, hostile episode logs and world files.  Faults are real where the OS can make
them: SIGKILL, ``/dev/full`` (ENOSPC), ``RLIMIT_FSIZE`` (a write that stops part-way)."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from episode_builders import episode, step
from procs import children, outlived

from ddlc.episodes import EpisodeWriter, ReadStats, read_episodes
from ddlc.errors import DdlcError
from ddlc.lower.world import MAX_CELLS
from ddlc.lower.world_file import load_world

ROOT = Path(__file__).resolve().parents[1]


def _ep(i: int = 0, **task):
    s0 = step(0, (-0.13, -0.13), (-0.08, -0.12), sign="white", in_cell=0)
    ep = episode([s0], id=f"ep{i}", seed=i)
    return ep


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("MUJOCO_GL", "egl")
    return env


def _limit_file_size(nbytes: int):
    def pre() -> None:  # runs in the child: writes past nbytes fail with EFBIG (SIGXFSZ ignored)
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))

    return pre


# -- episode logs: full disk, torn records, hostile lines ----------------------------------
@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_log_write_on_a_full_disk_is_a_clean_error() -> None:
    with EpisodeWriter("/dev/full", fsync=False) as w:  # every write fails with ENOSPC
        with pytest.raises(DdlcError, match="disk is full"):
            w.write(_ep(0))
        assert w.count == 0


def test_log_write_stopped_part_way_is_undone(tmp_path: Path) -> None:
    log = tmp_path / "a.jsonl"
    with EpisodeWriter(log) as w:
        w.write(_ep(0))
    size = log.stat().st_size
    line = _ep(1).to_line()
    script = textwrap.dedent(f"""
        import sys
        from ddlc.episodes import EpisodeWriter, read_episodes
        sys.path.insert(0, {str(ROOT / "tests")!r})
        from test_faults import _ep
        from ddlc.errors import DdlcError
        w = EpisodeWriter({str(log)!r})
        try:
            w.write(_ep(1))
        except DdlcError as e:
            print("ERR", e)
    """)
    # The limit lets half of the record through: the OS writes short, then refuses.
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=_env(),
                         preexec_fn=_limit_file_size(size + len(line) // 2), timeout=120)
    assert "ERR" in res.stdout and "disk is full" in res.stdout, res.stdout + res.stderr
    assert "Traceback" not in res.stderr
    assert log.stat().st_size == size  # the half record is gone
    assert [e.id for e in read_episodes(log)] == ["ep0"]


def test_resume_cuts_a_torn_tail_keeps_a_copy_and_says_so(tmp_path: Path, capsys) -> None:
    log = tmp_path / "a.jsonl"
    with EpisodeWriter(log) as w:
        w.write(_ep(0))
    torn = _ep(1).to_line()[:-40]
    with open(log, "a") as f:
        f.write(torn)
    with EpisodeWriter(log) as w:  # what a resumed run does before its first record
        pass
    err = capsys.readouterr().err
    assert "torn last record" in err and str(log) in err
    assert w.repaired is not None and w.repaired.copy.read_text() == torn
    stats = ReadStats()
    assert [e.id for e in read_episodes(log, stats=stats)] == ["ep0"] and stats.n_skipped == 0


def test_a_whole_last_record_without_its_newline_is_kept(tmp_path: Path) -> None:
    log = tmp_path / "a.jsonl"
    log.write_text(_ep(0).to_line().rstrip("\n"))
    with EpisodeWriter(log) as w:
        w.write(_ep(1))
    assert getattr(w, "repaired", None) is None
    assert [e.id for e in read_episodes(log)] == ["ep0", "ep1"]


@pytest.mark.parametrize(
    "bad, why",
    [
        ("[" * 200_000, "nested too deeply"),
        ('{"schema": ' + "7" * 5_000 + "}", "not a JSON record"),
    ],
    ids=["deep-nesting", "5000-digit-integer"],
)
def test_hostile_log_lines_are_clean_per_line_errors(tmp_path: Path, bad: str, why: str) -> None:
    log = tmp_path / "a.jsonl"
    log.write_text(_ep(0).to_line() + bad + "\n" + _ep(1).to_line())
    with pytest.raises(DdlcError, match=why) as e:
        list(read_episodes(log))
    assert e.value.where == f"{log}:2" and len(str(e.value)) < 300
    stats = ReadStats()
    assert [x.id for x in read_episodes(log, skip_bad=True, stats=stats, validate=True)] == ["ep0", "ep1"]
    assert stats.skipped[0][0] == f"{log}:2"


@pytest.mark.parametrize("field", ["goal_cell", "start_cell"])
def test_cell_ids_no_world_can_have_are_rejected(tmp_path: Path, field: str) -> None:
    obj = json.loads(_ep(0).to_line())
    obj["task"][field] = 10**6
    log = tmp_path / "a.jsonl"
    log.write_text(json.dumps(obj) + "\n")
    with pytest.raises(DdlcError, match=rf"task\.{field}.*cell id in 0\.\.{MAX_CELLS - 1}"):
        list(read_episodes(log))
    with pytest.raises(DdlcError, match=rf"task\.{field}"):
        list(read_episodes(log, validate=True))


def test_audit_rejects_goal_cell_a_million(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from ddlc.cli import app

    obj = json.loads(_ep(0).to_line())
    obj["task"]["goal_cell"] = 10**6
    log = tmp_path / "a.jsonl"
    log.write_text(json.dumps(obj) + "\n")
    res = CliRunner().invoke(app, ["audit", str(log)])
    assert res.exit_code == 1 and "task.goal_cell" in res.output and "cell id in" in res.output, res.output


# -- hostile world files ---------------------------------------------------------------------
GRID = '[grid]\nrows = 3\ncols = 3\nsize = [0.4, 0.4]\n[object]\nhalf_size = 0.045\n'


@pytest.mark.parametrize(
    "text, key",
    [
        (GRID.replace("size = [0.4, 0.4]", "size = [nan, 0.4]"), "grid.size"),
        (GRID.replace("size = [0.4, 0.4]", "size = [0.4, inf]"), "grid.size"),
        (GRID.replace("size = [0.4, 0.4]", "cell_size = -inf"), "grid.cell_size"),
        (GRID.replace("half_size = 0.045", "half_size = nan"), "object.half_size"),
        (GRID.replace("half_size = 0.045", "half_size = inf"), "object.half_size"),
        (GRID.replace("[grid]", "[grid]\ncenter = [1e300, 0.0]"), "grid.center"),
        (GRID.replace("[grid]", "[grid]\norigin = [" + "9" * 5000 + ", 0]"), "invalid TOML"),
        ('[[cells]]\npolygon = [[0, 0], [1, 0], [inf, 1]]\n[object]\nhalf_size = 0.01\n', "cells[0].polygon"),
        ('[[cells]]\nwkt = "POLYGON ((0 0, 1 0, NaN 1, 0 0))"\n[object]\nhalf_size = 0.01\n', "cells[0].wkt"),
        (GRID + '[regions.dock]\npolygon = [[0, 0], [1, 0], [1, nan]]\n', "regions.dock.polygon"),
    ],
    ids=["size-nan", "size-inf", "cell-size-inf", "half-size-nan", "half-size-inf", "center-1e300",
         "origin-5000-digits", "polygon-inf", "wkt-nan", "region-nan"],
)
def test_non_finite_world_numbers_name_file_and_key(tmp_path: Path, text: str, key: str) -> None:
    f = tmp_path / "hostile.toml"
    f.write_text(text)
    with pytest.raises(DdlcError) as e:
        load_world(f)
    assert e.value.where == str(f) and e.value.message.startswith(key), e.value.message
    assert len(str(e.value)) < 300


def test_huge_worlds_are_refused_at_once(tmp_path: Path) -> None:
    """31623^2 cells, rows = 10^20, a million polygon vertices: refused before any is built.
    Run in a child with 1 GiB of address space and a time limit, so a regression fails the test
    instead of exhausting the machine."""
    big_poly = "[[cells]]\npolygon = [" + ", ".join(f"[{i}, {i % 2}]" for i in range(20_000)) + "]\n"
    cases = {
        "grid.rows": GRID.replace("rows = 3\ncols = 3", "rows = 31623\ncols = 31623"),
        "grid.rows ": GRID.replace("rows = 3", "rows = 100000000000000000000"),
        "grid:": GRID.replace("rows = 3\ncols = 3", "rows = 5000\ncols = 5000"),
        "cells[0].polygon": big_poly + "[object]\nhalf_size = 0.01\n",
    }
    files = {}
    for i, (key, text) in enumerate(cases.items()):
        files[key.strip()] = tmp_path / f"big{i}.toml"
        files[key.strip()].write_text(text)
    script = textwrap.dedent(f"""
        from ddlc.errors import DdlcError
        from ddlc.lower.world_file import load_world
        for key, f in {[(k, str(v)) for k, v in files.items()]!r}:
            try:
                load_world(f)
                print("ACCEPTED", f)
            except DdlcError as e:
                print("OK" if e.where == f and e.message.startswith(key) else "BADMSG", e)
    """)

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (2**30, 2**30))

    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=_env(),
                         preexec_fn=cap, timeout=120)
    lines = res.stdout.splitlines()
    assert len(lines) == len(files) and all(x.startswith("OK") for x in lines), res.stdout + res.stderr


def test_collect_names_a_hostile_world(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from ddlc.cli import app

    f = tmp_path / "w.toml"
    f.write_text(GRID.replace("size = [0.4, 0.4]", "size = [0.4, nan]"))
    res = CliRunner().invoke(app, ["sim", "collect", "-n", "1", "--out", str(tmp_path / "d"),
                                   "--world", str(f), "-q"])
    msg = str(res.exception)  # ddlc.cli.main prints it as one line, exit 1
    assert isinstance(res.exception, DdlcError) and str(f) in msg and "grid.size" in msg


# -- datasets: killed collectors, truncated files, full disks --------------------------------
mujoco = pytest.importorskip("mujoco")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killed_collect_leaves_no_worker_alive(tmp_path: Path) -> None:
    out = tmp_path / "ds"
    cmd = [sys.executable, "-m", "ddlc", "sim", "collect", "-n", "200", "-T", "12", "--workers", "2",
           "--out", str(out), "-q"]
    main = subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 180
        while not list(out.glob("episode_*.npz")):  # the workers are running
            assert main.poll() is None, main.stderr.read().decode()
            assert time.monotonic() < deadline, "no episode written in 180 s"
            time.sleep(0.2)
        kids = children(main.pid)
        assert len(kids) >= 2, kids
        main.send_signal(signal.SIGKILL)
        main.wait()
    finally:
        if main.poll() is None:
            main.kill()
            main.wait()
        main.stderr.close()
    left = outlived(kids, 5)  # polled: those still alive after 5 s (killed, so none keeps running)
    assert not left, f"{len(left)} of {len(kids)} children outlived the killed collector"
    # Nothing writes any more, and a rerun takes the lock and resumes.
    from ddlc.harness.sim.collect import CollectConfig, collect

    n = len(list(out.glob("episode_*.npz")))
    rep = collect(out, n + 1, CollectConfig(steps=12), progress=False)
    assert rep.written >= 1 and rep.skipped <= n


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_killed_collect_worker_is_replaced_and_the_data_unchanged(tmp_path: Path) -> None:
    """SIGKILL one worker (not the collector): a new pool collects its episode again; the run
    ends well, with every episode, equal to one collected by a single process, and no temp file."""
    import numpy as np

    from ddlc.harness.sim.collect import CollectConfig, collect, load_dataset

    out = tmp_path / "ds"
    cmd = [sys.executable, "-m", "ddlc", "sim", "collect", "-n", "16", "-T", "12", "--workers", "2",
           "--seed", "5", "--out", str(out), "-q"]
    main = subprocess.Popen(cmd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 180
        while not list(out.glob("episode_*.npz")):
            assert main.poll() is None, main.communicate()
            assert time.monotonic() < deadline, "no episode written in 180 s"
            time.sleep(0.05)
        workers = children(main.pid, b"spawn_main")
        assert workers
        os.kill(min(workers), signal.SIGKILL)
        stdout, stderr = main.communicate(timeout=300)
    finally:
        if main.poll() is None:
            main.kill()
            main.wait()
    assert main.returncode == 0, stdout + stderr
    assert not list(out.glob(".*tmp*"))
    serial = tmp_path / "serial"
    collect(serial, 16, CollectConfig(steps=12, seed=5), progress=False)
    a, b = load_dataset(out), load_dataset(serial)
    assert len(a) == len(b) == 16
    for x, y in zip(a, b, strict=True):
        for k, v in x.arrays().items():
            np.testing.assert_array_equal(v, getattr(y, k))


def _small(tmp_path: Path, n: int = 2):
    from ddlc.harness.sim.collect import CollectConfig, collect, load_episode

    cfg = CollectConfig(steps=1, seed=3)
    collect(tmp_path, n, cfg, progress=False)
    return cfg, [load_episode(tmp_path / f"episode_{i:06d}.npz") for i in range(n)]


@pytest.mark.parametrize("listed", [True, False], ids=["in-manifest", "not-in-manifest"])
def test_truncated_episode_file_is_recollected(tmp_path: Path, listed: bool) -> None:
    import numpy as np

    from ddlc.harness.sim.collect import collect, load_dataset, load_episode

    cfg, before = _small(tmp_path)
    f = tmp_path / "episode_000001.npz"
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    if not listed:
        m = json.loads((tmp_path / "manifest.json").read_text())
        m["episodes"] = m["episodes"][:1]
        (tmp_path / "manifest.json").write_text(json.dumps(m))
    else:
        with pytest.raises(DdlcError, match="episode_000001.npz.*truncated or corrupt"):
            load_dataset(tmp_path)
    rep = collect(tmp_path, 2, cfg, progress=False)
    assert rep.broken == ("episode_000001.npz",) and (rep.written, rep.skipped) == (1, 1)
    again = load_episode(f)
    for k, v in before[1].arrays().items():
        np.testing.assert_array_equal(v, getattr(again, k))
    assert len(load_dataset(tmp_path)) == 2


def test_manifest_is_fsynced_before_it_replaces_the_old(tmp_path: Path, monkeypatch) -> None:
    from ddlc.harness.sim import collect as C

    events: list[tuple[str, str]] = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd: int) -> None:
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}") if os.path.exists("/proc") else "?"))
        real_fsync(fd)

    def replace(a, b) -> None:
        events.append(("replace", str(b)))
        real_replace(a, b)

    monkeypatch.setattr(C.os, "fsync", fsync)
    monkeypatch.setattr(C.os, "replace", replace)
    C._write_json(tmp_path / "manifest.json", {"format": C.FORMAT, "episodes": []})
    kinds = [k for k, _ in events]
    assert kinds[:2] == ["fsync", "replace"] and events[0][1].endswith(".tmp")
    assert kinds[-1] == "fsync"  # the folder, so the rename itself is durable
    assert json.loads((tmp_path / "manifest.json").read_text())["episodes"] == []


def test_collect_on_a_full_disk_is_a_clean_error(tmp_path: Path) -> None:
    from ddlc.harness.sim.collect import load_dataset

    out = tmp_path / "ds"
    _small(out, 1)
    manifest = (out / "manifest.json").read_text()
    # Room for the manifest, not for an episode file: the write stops part-way.
    cmd = [sys.executable, "-m", "ddlc", "sim", "collect", "-n", "3", "-T", "1", "--seed", "3",
           "--out", str(out), "-q"]
    res = subprocess.run(cmd, capture_output=True, text=True, env=_env(), timeout=180,
                         preexec_fn=_limit_file_size(len(manifest) + 2048))
    assert res.returncode == 1, res.stdout + res.stderr
    assert "disk is full" in res.stdout + res.stderr and "Traceback" not in res.stderr
    assert not list(out.glob(".*tmp*"))
    assert len(load_dataset(out)) == 1  # what was there is intact


# -- issue 26, items 3-4: atomic outputs, confinement --------------------------------------------------
def _ddlc(*args: str, cwd: Path = ROOT, fsize: int | None = None) -> subprocess.CompletedProcess[str]:
    def limit() -> None:  # pragma: no cover - runs in the child
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return subprocess.run([sys.executable, "-m", "ddlc", *args], capture_output=True, text=True, cwd=cwd,
                          env=_env(), timeout=120, preexec_fn=limit if fsize is not None else None)


def _cli_logs(tmp_path: Path) -> Path:
    sys.path.insert(0, str(Path(__file__).parent))
    from test_cli_output import _logs

    return _logs(tmp_path)


def _one_error(p: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), p.stderr
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("cmd", [
    ["export", "LOGS", "--out", "/dev/full", "--format", "csv"],
    ["calibrate", "LOGS", "--out", "/dev/full"],
    ["plot", "LOGS", "--id", "social-0", "--out", "/dev/full"],
    ["wm", "train", "--data", "LOGS", "--out", "/dev/full"],
])
def test_dev_full_as_out_is_an_error_not_a_success(tmp_path: Path, cmd: list[str]) -> None:
    logs = _cli_logs(tmp_path)
    p = _ddlc(*(str(logs) if a == "LOGS" else a for a in cmd))
    _one_error(p, "/dev/full", "not a regular file")


@pytest.mark.parametrize("target", ["/sys/x.pt", "/proc/x.pt"])
def test_wm_train_into_proc_or_sys_fails_before_training(tmp_path: Path, target: str) -> None:
    pytest.importorskip("torch")
    p = _ddlc("wm", "train", "--data", str(tmp_path), "--out", target)
    _one_error(p, target, "not writable")


def test_a_write_that_stops_part_way_leaves_nothing_under_the_final_name(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    logs = _cli_logs(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    p = _ddlc("export", str(logs), "--out", str(out / "x.csv"), fsize=600)
    _one_error(p, "x.csv", "write failed")
    assert sorted(out.iterdir()) == []  # neither x.csv nor a temporary file
    q = _ddlc("export", str(logs), "--out", str(out / "x.csv"))
    assert q.returncode == 0 and (out / "x.csv").read_text().count("\n") == 5


def test_run_log_names_from_data_stay_inside_out(tmp_path: Path) -> None:
    from ddlc.harness.plan.experiment import RunConfig

    evil = tmp_path / "evil.toml"
    evil.write_text((ROOT / "sim" / "scenarios" / "paper-baseline.toml").read_text().replace(
        'experiment = "baseline"', 'experiment = "../../../../escaped"'))
    for cfg in (RunConfig(agent="social", interp="../../../../X.toml"),
                RunConfig(agent="social", scenario=str(evil))):
        name = cfg.file_name()
        assert "/" not in name and ".." not in name and name.endswith(".jsonl"), name
        assert (tmp_path / name).resolve().parent == tmp_path.resolve()


@pytest.mark.parametrize("path", ["/proc/kmsg", "/etc/hostname", "../../../../etc/hostname"])
def test_a_logged_world_outside_the_log_folder_and_shipped_data_is_never_opened(tmp_path: Path,
                                                                                 path: str) -> None:
    import dataclasses

    from episode_builders import paper_ref

    from ddlc.episodes import LawsetRef
    from ddlc.episodes.log import write_episodes

    ep = episode([step(0, (-0.13, -0.13), (-0.08, -0.12), sign="white", in_cell=0)], id="w",
                 lawset=paper_ref())
    ep = dataclasses.replace(ep, world=LawsetRef(path, "0" * 64))
    log = tmp_path / "w.jsonl"
    write_episodes(log, [ep])
    p = subprocess.run([sys.executable, "-m", "ddlc", "rescore", str(log)], capture_output=True, text=True,
                       cwd=ROOT, env=_env(), timeout=20)  # /proc/kmsg would block: a hang fails here
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert f"unknown world {path!r}" in p.stderr


@pytest.mark.parametrize("cmd", ["rescore", "audit", "calibrate", "export", "plot"])
def test_an_episode_log_that_is_a_fifo_or_dev_zero_is_refused_not_read(tmp_path: Path, cmd: str) -> None:
    fifo = tmp_path / "log.jsonl"
    os.mkfifo(fifo)
    extra = {"export": ["--out", str(tmp_path / "x.csv")], "plot": ["--id", "x"]}.get(cmd, [])
    for bad in (str(fifo), "/dev/zero"):
        p = subprocess.run([sys.executable, "-m", "ddlc", cmd, bad, *extra], capture_output=True,
                           text=True, cwd=ROOT, env=_env(), timeout=30)  # reading either would hang
        assert p.returncode == 2 and "Traceback" not in p.stderr
        assert "not a regular file" in p.stderr and bad in p.stderr


def test_a_logged_world_whose_hash_differs_is_not_parsed(tmp_path: Path) -> None:
    """The hash is compared before the file is read as a world: junk with the wrong hash is named
    as a different file, its content never parsed (nor echoed)."""
    import dataclasses

    from episode_builders import paper_ref

    from ddlc.episodes import LawsetRef
    from ddlc.episodes.log import write_episodes

    (tmp_path / "w.toml").write_text("secret = [[[ not toml\n")
    ep = episode([step(0, (-0.13, -0.13), (-0.08, -0.12), sign="white", in_cell=0)], id="w",
                 lawset=paper_ref())
    log = tmp_path / "w.jsonl"
    write_episodes(log, [dataclasses.replace(ep, world=LawsetRef("w.toml", "0" * 64))])
    p = subprocess.run([sys.executable, "-m", "ddlc", "rescore", str(log)], capture_output=True, text=True,
                       cwd=ROOT, env=_env(), timeout=60)
    assert p.returncode == 1 and "is not the one the episode was run with" in p.stderr, p.stderr
    assert "secret" not in p.stderr and "TOML" not in p.stderr


def test_a_logged_lawset_includes_nothing_outside_the_allowed_folders(tmp_path: Path) -> None:
    """A lawset beside a log may include files beside it or shipped ones, never /etc/…: the
    include is refused before it is opened, so none of its lines reaches a message."""
    import dataclasses

    from ddlc.episodes import LawsetRef
    from ddlc.episodes.log import write_episodes
    from ddlc.lang.lawset import analyse

    law = tmp_path / "law.ddl"
    law.write_text('include "/etc/passwd"\n' + (ROOT / "lawsets" / "paper.ddl").read_text())
    ep = episode([step(0, (-0.13, -0.13), (-0.08, -0.12), sign="white", in_cell=0)], id="l")
    log = tmp_path / "l.jsonl"
    write_episodes(log, [dataclasses.replace(ep, lawset=LawsetRef("law.ddl", analyse(law).sha256))])
    p = subprocess.run([sys.executable, "-m", "ddlc", "rescore", str(log)], capture_output=True, text=True,
                       cwd=ROOT, env=_env(), timeout=60)
    assert p.returncode == 1 and "cannot include /etc/passwd: outside the folders" in p.stderr, p.stderr
    assert "root:" not in p.stderr
    assert not [d for d in analyse(law).diagnostics if "outside" in d.message]  # the user's own: allowed
