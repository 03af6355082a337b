"""Helpers shared by the benchmark scripts: the machine line and running one size in a subprocess."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path


def machine(extra: str = "") -> str:
    """CPU model, core count, Python and OS, plus ``extra`` (e.g. a solver version)."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    tail = f", {extra}" if extra else ""
    return (f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}{tail}, "
            f"{platform.system()} {platform.release()}")


def run_one(script: str, family: str, rules: int, sem: dict, timeout: float) -> dict | str:
    """Run ``script --one FAMILY RULES SEM`` in a fresh process (its own peak memory); the last
    stdout line is its JSON result.  Returns ``"over N s"`` or ``"error: …"`` on failure."""
    cmd = [sys.executable, script, "--one", family, str(rules), json.dumps(sem)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=True)
    except subprocess.TimeoutExpired:
        return f"over {timeout:.0f} s"
    except subprocess.CalledProcessError as e:
        return "error: " + (e.stderr.strip().splitlines() or ["?"])[-1][:60]
    return json.loads(out.stdout.strip().splitlines()[-1])
