"""``load_lawset(..., warnings=False)`` (what ``ddlc reason`` loads with): the checker's warnings
are not computed; the errors, the theory and every conclusion are the same."""

from __future__ import annotations

from pathlib import Path

import pytest

from ddlc.errors import DdlcError
from ddlc.lang.lawset import analyse, load_lawset
from ddlc.reason import Reasoner
from ddlc.resources import data_path

WARNED = ">> a\nr1: a => p\nr2: a => ~p\nr3: a => q\nr4: a => ~q\nr3 > r4\nr5: p => s\n"


def test_without_warnings_the_checker_does_not_run(tmp_path: Path) -> None:
    p = tmp_path / "w.ddl"
    p.write_text(WARNED, encoding="utf-8")
    full, lean = analyse(p), analyse(p, warnings=False)
    assert {d.code for d in full.diagnostics} == {"W201"}  # the lawset does warn (r1, r2)
    assert lean.diagnostics == []
    assert lean.theory.rules == full.theory.rules and lean.theory.superiority == full.theory.superiority


def test_errors_are_reported_all_the_same(tmp_path: Path) -> None:
    p = tmp_path / "e.ddl"
    p.write_text(WARNED + "r6: a => => b\n", encoding="utf-8")
    full, lean = analyse(p), analyse(p, warnings=False)
    errors = [d for d in full.diagnostics if d.is_error]
    assert errors and [d for d in lean.diagnostics if d.is_error] == errors
    with pytest.raises(DdlcError) as e:
        load_lawset(p, warnings=False)
    assert "e.ddl:8" in str(e.value)


@pytest.mark.parametrize("name", ["paper.ddl", "warehouse.ddl", "grid4x5.ddl"])
def test_the_conclusions_are_the_same(name: str) -> None:
    path = data_path("lawsets", name)
    full, lean = Reasoner(load_lawset(path)), Reasoner(load_lawset(path, warnings=False))
    facts = ["cube", "sign(red)", "in_cell(0)"] if name == "paper.ddl" else []
    assert list(lean.reason(facts).lines()) == list(full.reason(facts).lines())
