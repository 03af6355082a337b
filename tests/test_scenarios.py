"""The paper lawset's required behaviour (ddl-semantics.md §4), from tests/scenarios/*.toml,
on every engine that is installed."""

from __future__ import annotations

import tomllib
from functools import cache
from pathlib import Path

import pytest
from engines import engine_params

import ddlc
from ddlc.reason import Reasoner
from ddlc.resources import data_path

SCENARIO_DIR = Path(__file__).parent / "scenarios"




def _scenarios() -> list:
    out = []
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        spec = tomllib.loads(path.read_text(encoding="utf-8"))
        for sc in spec["scenario"]:
            out.append(pytest.param(spec, sc, id=f"{path.stem}:{sc['name']}"))
    return out


@cache
def _lawset(name: str):
    return ddlc.load_lawset(data_path("lawsets", name))


def _split(conclusion: str) -> tuple[str, str]:
    tag, _, literal = conclusion.partition(" ")
    return tag, literal


@pytest.mark.parametrize("engine", engine_params())
@pytest.mark.parametrize(("spec", "scenario"), _scenarios())
def test_scenario(engine: str, spec: dict, scenario: dict) -> None:
    reasoner = Reasoner(_lawset(spec["lawset"]), engine=engine)
    for extra in scenario.get("amend", []):
        reasoner.amend(_lawset(extra))
    concl = reasoner.reason(spec["base_facts"] + scenario["facts"])
    for c in scenario.get("holds", []):
        tag, lit = _split(c)
        assert concl.holds(lit, tag), f"{c} expected, got {sorted(concl.tags(lit))} for {lit}"
    for c in scenario.get("not_holds", []):
        tag, lit = _split(c)
        assert not concl.holds(lit, tag), f"{c} must not hold"
    for lit in scenario.get("violated", []):
        assert lit in {v.literal for v in concl.violations()}
    # coherence on every key
    for k, tags in concl.proved.items():
        assert not ({"+d", "-d"} <= tags or {"+D", "-D"} <= tags), k


def test_scenarios_cover_the_table() -> None:
    names = {p.values[1]["name"] for p in _scenarios()}
    assert len(names) >= 9
