"""``ddlc.pool``: spawned workers that die with the driver, a pool rebuilt after a dead worker,
per-process state, the driver loop and resume; the real processes, found by pid."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pytest
from procs import alive, children, outlived, reaped

from ddlc.pool import WorkerPool, drive, per_process, remaining

LINUX_PROC = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see the workers")
BUILT: list[int] = []


def _pid_and_square(x: int) -> tuple[int, int]:
    return os.getpid(), x * x


def _state(key: str) -> tuple[int, int, int]:
    """(pid, id of this process's state for ``key``, how often it was built here)."""

    def make() -> object:
        BUILT.append(1)
        return object()

    return os.getpid(), id(per_process(("test", key), make)), len(BUILT)


def _die_first(marker: str) -> int:
    """Kill this worker the first time (no exception: the process is gone), then succeed."""
    if not os.path.exists(marker):
        Path(marker).write_text("died")
        os._exit(1)
    return os.getpid()


def _env(name: str) -> str | None:
    return os.environ.get(name)


def _run_all(pool: WorkerPool, fn, args: list, retry_broken: bool = False) -> dict:
    out: dict = {}
    tries: dict = {}

    def handle(a, value, exc):
        if exc is None:
            out[a] = value
            return []
        if retry_broken and isinstance(exc, BrokenProcessPool) and tries.get(a, 0) < 1:
            tries[a] = tries.get(a, 0) + 1
            return [a]
        raise exc

    drive(args, lambda a: pool.submit(fn, a), pool.wait, handle)
    return out


def test_spawned_and_in_process_pools_give_the_same_results() -> None:
    with WorkerPool(2) as pool:
        spawned = _run_all(pool, _pid_and_square, list(range(6)))
    with WorkerPool(2, in_process=True) as pool:
        inline = _run_all(pool, _pid_and_square, list(range(6)))
    assert {k: v[1] for k, v in spawned.items()} == {k: v[1] for k, v in inline.items()} == {
        i: i * i for i in range(6)}
    assert os.getpid() not in {pid for pid, _ in spawned.values()}  # really other processes
    assert {pid for pid, _ in inline.values()} == {os.getpid()}


def test_workers_get_the_env_and_keep_their_state() -> None:
    with WorkerPool(1, env={"DDLC_TEST_POOL": "on"}) as pool:
        states = [pool.wait([pool.submit(_state, "k")])[0][1] for _ in range(3)]
        env = pool.wait([pool.submit(_env, "DDLC_TEST_POOL")])[0][1]
    assert env == "on"
    assert len({(pid, ident) for pid, ident, _ in states}) == 1  # one worker, one object
    assert [n for *_, n in states] == [1, 1, 1]  # built once, then reused


def test_a_dead_worker_is_replaced_and_its_task_retried(tmp_path: Path) -> None:
    marker = str(tmp_path / "died")
    with WorkerPool(1) as pool:
        out = _run_all(pool, _die_first, [marker], retry_broken=True)
        assert pool.rebuilt == 1
        after = _run_all(pool, _pid_and_square, [3])  # the new pool takes more tasks
    assert Path(marker).exists() and out[marker] != os.getpid()
    assert after[3][1] == 9


def test_a_dead_worker_is_an_error_without_a_retry(tmp_path: Path) -> None:
    with WorkerPool(1) as pool, pytest.raises(BrokenProcessPool):
        _run_all(pool, _die_first, [str(tmp_path / "died")])


def test_drive_bounds_what_is_in_flight_and_runs_retries_first() -> None:
    order: list[str] = []
    inflight: set[str] = set()
    peak = [0]

    def submit(t: str) -> str:
        inflight.add(t)
        peak[0] = max(peak[0], len(inflight))
        return t

    def wait_any(handles: list[str]) -> list[tuple[str, None, None]]:
        h = sorted(handles)[0]
        inflight.discard(h)
        return [(h, None, None)]

    def handle(t: str, value: None, exc: None) -> list[str]:
        order.append(t)
        return [t + "'"] if t == "a" else []

    drive(["a", "b", "c", "d"], submit, wait_any, handle, window=2)
    assert peak[0] == 2
    assert order == ["a", "a'", "b", "c", "d"]  # the retry ran before the queue went on


def test_remaining_keeps_order_and_counts_the_done() -> None:
    assert remaining(range(6), {1, 4, 9}) == ([0, 2, 3, 5], 2)
    assert remaining(["x", "y"], set()) == (["x", "y"], 0)


DRIVER = textwrap.dedent("""
    import sys, time
    from ddlc.pool import WorkerPool
    with WorkerPool(2) as pool:
        futs = [pool.submit(time.sleep, 120) for _ in range(2)]
        print("started", flush=True)
        if sys.argv[1] == "interrupt":
            time.sleep(2)
            raise KeyboardInterrupt
        time.sleep(300)
""")


def _start_driver(mode: str) -> tuple[subprocess.Popen, set[int]]:
    proc = subprocess.Popen([sys.executable, "-c", DRIVER, mode], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "started"
    workers: set[int] = set()
    deadline = time.time() + 60
    while len(workers) < 2 and time.time() < deadline:
        workers = children(proc.pid, b"spawn_main")
        time.sleep(0.1)
    assert len(workers) == 2, "the pool never started"
    return proc, workers



@LINUX_PROC
def test_workers_die_with_a_sigkilled_driver_and_ignore_ctrl_c() -> None:
    proc, workers = _start_driver("sleep")
    with reaped(proc):
        time.sleep(1.0)  # the initializer has run
        w = next(iter(workers))
        os.kill(w, signal.SIGINT)  # Ctrl-C is the driver's to handle
        time.sleep(0.5)
        assert alive(w), "a worker died of SIGINT"
        proc.kill()  # the driver only: no handler runs, the workers are not signalled
        proc.wait()
    assert not outlived(workers, 10), "workers outlived the SIGKILLed driver"


@LINUX_PROC
def test_an_interrupted_driver_terminates_its_workers_at_once() -> None:
    proc, workers = _start_driver("interrupt")
    with reaped(proc):
        t0 = time.time()
        proc.wait(timeout=60)
        took = time.time() - t0
    assert took < 15, f"{took:.1f} s: it waited for the 120 s tasks in flight"
    assert not outlived(workers, 5)
