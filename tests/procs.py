"""Process helpers for the tests that kill commands and check their workers (Linux /proc)."""

from __future__ import annotations

import os
import signal
import time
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
