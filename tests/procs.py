"""Process helpers for the tests that kill commands and check their workers (Linux /proc)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def children(pid: int, cmdline_has: bytes | None = None) -> set[int]:
    """PIDs whose parent is ``pid`` (optionally: whose command line contains ``cmdline_has``)."""
    out = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
                cmd = (d / "cmdline").read_bytes() if cmdline_has is not None else b""
            except OSError:
                continue
            if int(fields[1]) == pid and (cmdline_has is None or cmdline_has in cmd):
                out.add(int(d.name))
    return out


def alive(pid: int) -> bool:
    """The process exists and has not ended (a zombie only waits to be reaped)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def outlived(workers: set[int], within: float) -> list[int]:
    """The ``workers`` still alive after ``within`` seconds; they are killed, so that a failing
    test leaves nothing running."""
    deadline = time.time() + within
    while [w for w in workers if alive(w)] and time.time() < deadline:
        time.sleep(0.1)
    left = [w for w in workers if alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    return left


@contextmanager
def reaped(proc: subprocess.Popen) -> Iterator[subprocess.Popen]:  # type: ignore[type-arg]
    """At the end, however the block ends: the process group of ``proc`` (started with
    ``start_new_session=True``) is killed if ``proc`` still runs, and ``proc`` is waited for."""
    try:
        yield proc
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def stop(proc: subprocess.Popen, sig: int) -> tuple[str, float]:  # type: ignore[type-arg]
    """Send ``sig`` and wait for the end: ``proc``'s stderr and the seconds it took to stop."""
    t0 = time.time()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    return err, time.time() - t0


def assert_interrupted(proc: subprocess.Popen, err: str, stopped: float, what: str) -> None:  # type: ignore[type-arg]
    """A command stopped by Ctrl-C or ``kill``: exit 130, the one-line message and its resume hint,
    no traceback, and stopped at once (not after the ``what`` in flight)."""
    assert proc.returncode == 130, err
    assert "interrupted:" in err and "rerun the same command" in err and "Traceback" not in err
    assert stopped < 10, f"took {stopped:.1f} s to stop: it waited for the {what} in flight"
