"""Run a command as a fresh process and measure it from outside: wall, CPU, peak RSS."""

from __future__ import annotations

import os
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass


@dataclass
class Proc:
    """What one child process did: exit code, seconds, peak memory and its output."""

    returncode: int
    timed_out: bool
    wall_s: float
    cpu_s: float  # user + system of the child (all its threads)
    peak_mb: float  # ru_maxrss: on Linux at least the parent's RSS at the fork (kept over exec)
    stdout: str
    stderr: str


def measure(cmd: list[str], timeout: float, cwd: str | None = None) -> Proc:
    """Run ``cmd`` to the end (killed after ``timeout`` s); its own rusage via ``wait4``."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        killed = threading.Event()
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=err, cwd=cwd)

        def kill() -> None:
            killed.set()
            p.kill()

        timer = threading.Timer(timeout, kill)
        timer.start()
        try:
            _, status, ru = os.wait4(p.pid, 0)
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
        out.seek(0)
        err.seek(0)
        return Proc(p.returncode, killed.is_set(), wall, ru.ru_utime + ru.ru_stime,
                    ru.ru_maxrss / 1024, out.read().decode("utf-8", "replace"),
                    err.read().decode("utf-8", "replace"))
