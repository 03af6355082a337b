"""``ddlc lsp`` on the command line: pygls stays out of CLI start-up; without it, one clean line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_missing_pygls_is_one_line() -> None:
    code = ("import sys; sys.modules['pygls'] = None; sys.argv = ['ddlc', 'lsp']; "
            "from ddlc.cli import main; main()")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert r.returncode == 1
    assert r.stderr.strip().splitlines() == [
        "error: the language server needs pygls, which is not installed: pip install 'ddlc[lsp]'"]


def test_cli_start_does_not_import_pygls() -> None:
    code = ("import sys, ddlc.cli; "
            "print(sorted(m for m in ('pygls', 'lsprotocol', 'ddlc.lsp') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert r.stdout.strip() == "[]", r.stderr
