"""The seam modules type-check under ``mypy --strict`` (issue 19, item 8): the run identity and
the episode log (``ddlc/episodes``), the episode stream, the export rows, the file writers, the
worker pool, the world-model interface and the paper's numbers.  The list and the options are in
pyproject.toml (``[tool.mypy]``), so ``mypy`` alone from the checkout checks the same."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_seam_modules_pass_mypy_strict() -> None:
    pytest.importorskip("mypy")
    r = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Success" in r.stdout
