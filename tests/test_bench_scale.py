"""benchmarks/bench_scale.py's ddlc rows run what they claim: ``ddlc reason FILE --all`` with the
row's semantics, every conclusion written to the file (the lines the engine gives in process)."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from ddlc.lang import printer
from ddlc.lang.lawset import analyse
from ddlc.reason import families
from ddlc.reason.conclusions import Semantics
from ddlc.reason.native import NativeEngine

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

import bench_scale  # noqa: E402
from _common import ROWS  # noqa: E402


@pytest.mark.parametrize(("name", "fam", "sem"), ROWS, ids=[r[0] for r in ROWS])
def test_cli_rows_write_every_conclusion_with_the_rows_semantics(tmp_path: Path, name: str,
                                                                 fam: str, sem: dict) -> None:
    ddl = tmp_path / "t.ddl"
    ddl.write_text(printer.theory(families.build(fam, *families.for_size(fam, 120))), encoding="utf-8")
    concl = NativeEngine(analyse(str(ddl)).theory, Semantics(**sem)).reason([])
    args = argparse.Namespace(timeout=120.0)
    for engine, modal in (("ddlc", "reachable"), ("ddlc-modal-all", "all")):
        out = tmp_path / f"{engine}.out"
        r = bench_scale._run_cli(engine, ddl, sem, args, out)
        assert isinstance(r, dict), r
        assert r["proc_cpu"] > 0 and r["peak_mb"] > 0
        assert out.read_text(encoding="utf-8").splitlines() == concl.lines(modal=modal), (name, engine)


def test_cli_flags_name_each_semantics() -> None:
    assert bench_scale._cli_flags({}) == []
    assert bench_scale._cli_flags({"well_founded": True}) == ["--well-founded"]
    assert bench_scale._cli_flags({"ambiguity": "propagation"}) == ["--ambiguity", "propagation"]
    assert bench_scale._cli_flags({"team_defeat": False}) == ["--no-team-defeat"]


def test_the_encodings_child_imports_no_ddlc_module() -> None:
    """The paper encoding's timed process is the interpreter, the standard library and clingo:
    charging it ddlc's imports would flatter ddlc's ratio."""
    code = ("import runpy, sys; runpy.run_path('benchmarks/peers/paper_asp.py', run_name='child'); "
            "import clingo; "
            "print(sorted(k for k in sys.modules if k.split('.')[0] in ('ddlc', 'lark', 'typer', 'numpy')))")
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root, check=True)
    assert out.stdout.strip() == "[]"
