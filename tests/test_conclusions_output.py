"""``Conclusions.lines``/``to_json``: the native engine writes them from its arrays, clingo through
the generic key walk; both must give the same output under either ``modal`` choice."""

from __future__ import annotations

from pathlib import Path

import pytest

from ddlc import Reasoner, load_lawset

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("modal", ["all", "reachable"])
def test_the_array_writer_and_the_key_walk_agree(modal: str) -> None:
    law = load_lawset(ROOT / "lawsets" / "paper.ddl")
    facts = ["cube", "sign(red)", "in_cell(0)"]
    native = Reasoner(law, engine="native").reason(facts)
    clingo = Reasoner(law, engine="clingo").reason(facts)
    assert native.lines(modal=modal, undecided=True) == clingo.lines(modal=modal, undecided=True)
    assert native.to_json(modal)["conclusions"] == clingo.to_json(modal)["conclusions"]
    lines = clingo.lines(modal=modal)
    assert lines and (modal == "all") == (len(lines) > len(clingo.lines(modal="reachable")))
    with pytest.raises(ValueError, match="modal must be"):
        clingo.lines(modal="some")
