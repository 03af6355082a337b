"""``ddlc reason`` writes its lines block by block from the engine (issue 25 item 1): the
streamed table, JSON and CSV are byte for byte what the list-based writer made (every line
held, then printed), for the native engine's array writer and clingo's key walk, for every
option, across block boundaries; and the two engines write the same lines."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from contextlib import redirect_stdout
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from strategies import cases

from ddlc import Reasoner, load_lawset
from ddlc.cli.output import Format, print_json
from ddlc.cli.reasoning import write_conclusions
from ddlc.reason import conclusions
from ddlc.reason.asp import ClingoEngine
from ddlc.reason.conclusions import Conclusions, Semantics
from ddlc.reason.native import NativeEngine, views

ROOT = Path(__file__).resolve().parents[1]
OPTIONS = [(every, undecided, modal) for every in (False, True) for undecided in (False, True)
           for modal in ("all", "reachable")]


def listed(concl: Conclusions, out: Format, every: bool, undecided: bool, modal: str) -> str:
    """The writer before streaming (main at 35e2f49): every line in one list, then printed."""
    lines = concl.lines(undecided=undecided, modal=modal)
    if not every:
        lines = [ln for ln in lines if not ln.startswith("-")]
    f = io.StringIO()
    if out is Format.json:
        doc = concl.to_json(modal)
        doc["conclusions"] = [{"tag": t, "literal": k, "rule": concl.rules.get((t, k))}
                              for t, k in (ln.split(" ", 1) for ln in lines)]
        doc["all"], doc["undecided"], doc["modal"] = every, undecided, modal
        with redirect_stdout(f):
            print_json(doc, "ddlc.conclusions/1")
    elif out is Format.csv:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["tag", "literal", "rule"])
        w.writerows([ln.split(" ", 1)[0], ln.split(" ", 1)[1], concl.rules.get(tuple(ln.split(" ", 1))) or ""]
                    for ln in lines)
    else:
        f.write("\n".join(lines) + "\n")
    return f.getvalue()


def streamed(concl: Conclusions, out: Format, every: bool, undecided: bool, modal: str) -> str:
    f = io.StringIO()
    write_conclusions(concl, out, every, undecided, modal, f)
    return f.getvalue()


@pytest.fixture(params=[1, 3, 1 << 13], ids=["block1", "block3", "default"])
def blocks(request, monkeypatch):
    """Blocks of 1 and 3 atoms (rows) cross every boundary the writers join at."""
    monkeypatch.setattr(views, "BLOCK", request.param)
    monkeypatch.setattr(conclusions, "BLOCK", request.param)
    return request.param


def test_paper_streamed_is_listed_both_engines(blocks) -> None:
    law = load_lawset(ROOT / "lawsets" / "paper.ddl")
    facts = ["cube", "sign(red)", "in_cell(0)"]
    for engine in ("native", "clingo"):
        c = Reasoner(law, engine=engine).reason(facts)
        for out in Format:
            for every, undecided, modal in OPTIONS:
                want = listed(c, out, every, undecided, modal)
                assert streamed(c, out, every, undecided, modal) == want, (engine, out, every, undecided)
        if engine == "native":
            native = {out: streamed(c, out, True, True, "all") for out in Format}
        else:
            other = {out: streamed(c, out, True, True, "all") for out in Format}
            other[Format.json] = other[Format.json].replace('"engine": "clingo"', '"engine": "native"', 1)
            assert other == native  # (on the paper lawset both name the same rules)
    assert json.loads(native[Format.json])["conclusions"]


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                HealthCheck.function_scoped_fixture])
@given(case=cases(decisions=2))
def test_streamed_is_listed_on_generated_theories(case, blocks) -> None:
    theory, decisions = case
    native, clingo = NativeEngine(theory), ClingoEngine(theory, Semantics())
    for facts in decisions:
        c, k = native.reason(facts), clingo.reason(facts)
        for out in Format:
            for every, undecided, modal in OPTIONS:
                want = listed(c, out, every, undecided, modal)
                assert streamed(c, out, every, undecided, modal) == want
                theirs = streamed(k, out, every, undecided, modal)
                assert theirs == listed(k, out, every, undecided, modal)
                if out is Format.table:  # (which of two rules is named may differ by engine)
                    assert theirs == want


def test_empty_output_is_one_newline_and_an_empty_list() -> None:
    from ddlc.lang.theory import Theory

    c = NativeEngine(Theory()).reason([])
    table = streamed(c, Format.table, True, False, "all")
    assert table == listed(c, Format.table, True, False, "all") == "\n"
    text = streamed(c, Format.json, True, False, "all")
    assert text == listed(c, Format.json, True, False, "all") and json.loads(text)["conclusions"] == []


def test_the_command_writes_the_streamed_lines(tmp_path: Path) -> None:
    """The console command on a family file: its table, JSON and CSV are the listed writer's."""
    from ddlc.lang import printer
    from ddlc.reason import families

    theory = families.build("tree", *families.for_size("tree", 400))
    path = tmp_path / "tree.ddl"
    path.write_text(printer.theory(theory), encoding="utf-8")
    c = Reasoner(load_lawset(path)).reason([])
    for out in Format:
        cmd = [sys.executable, "-m", "ddlc", "reason", str(path), "--all", "--format", out.value]
        got = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120, check=True).stdout
        assert got == listed(c, out, True, False, "reachable"), out
