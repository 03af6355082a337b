"""A CI-sized run of the file fuzzer (benchmarks/fuzz_files.py; issue 26, item 7): every file
kind the tools read, mutated, handed to its loader; the only outcomes allowed are a load and a
clean DdlcError -- no traceback, no hang.  The release run is the script with ``--cases
100000`` (docs/interfaces.md gives its counts)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


def test_every_file_kind_survives_mutation(tmp_path: Path) -> None:
    pytest.importorskip("torch")  # the checkpoint kind
    from fuzz_files import run

    counts = run(800, seed=11, out=tmp_path / "failures")
    assert set(counts) >= {"lawset", "world", "interpretation", "scenario", "sweep", "calibration",
                           "episodes", "checkpoint"}
    kept = sorted(p.name for p in (tmp_path / "failures").glob("*"))
    for kind, c in counts.items():
        assert c["traceback"] == 0 and c["hang"] == 0, (kind, dict(c), kept)
        assert c["loaded"] and c["clean error"], (kind, dict(c))  # the mutations reach both sides
