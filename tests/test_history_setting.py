"""The run's ``history`` setting: BODY or BODY-TIMING, applied to the scenario's [history]."""

from __future__ import annotations

import numpy as np
import pytest

from ddlc.errors import DdlcError
from ddlc.harness.plan.experiment import RunConfig
from ddlc.lower.world import parse_history
from ddlc.lower.world_file import load_world


@pytest.mark.parametrize(("text", "parsed"), [
    ("footprint", ("footprint", None)),
    ("center", ("center", None)),
    ("footprint-at-rest", ("footprint", "at_rest")),
    ("center-full-path", ("center", "full_path")),
])
def test_history_values(text: str, parsed: tuple[str, str | None]) -> None:
    assert parse_history(text) == parsed


@pytest.mark.parametrize("bad", ["", "foot", "footprint-at_rest", "footprint-swept", "at-rest"])
def test_bad_history_values_are_clean_errors(bad: str) -> None:
    with pytest.raises(DdlcError, match="history: expected one of"):
        parse_history(bad)
    with pytest.raises(DdlcError, match="history: expected one of"):
        RunConfig(agent="social", experiment="baseline", history=bad)


def test_the_timing_reaches_the_taint() -> None:
    """A stroke that crosses cell 4 and rests outside it taints the swept footprint, not the
    footprint at rest; the scenario's own timing is kept when only the body is given."""
    swept = RunConfig(agent="social", experiment="baseline", history="footprint").spec()
    rest = RunConfig(agent="social", experiment="baseline", history="footprint-at-rest").spec()
    assert (swept.history_body, rest.history_body) == ("footprint", "footprint")
    assert swept.history_timing == "full_path" and rest.history_timing == "at_rest"
    world = load_world(swept.world)
    a, b = world.cell_center(3), world.cell_center(5)  # across the middle cell, resting on either side
    path = np.linspace(a, b, 21)
    assert "visited(4)" in swept.history_of(world, [path])
    assert "visited(4)" not in rest.history_of(world, [path])
    assert RunConfig(agent="social", experiment="baseline", history="footprint-at-rest").run_spec().key() \
        .endswith("taint-footprint-at-rest")
