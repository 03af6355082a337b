"""The warehouse of issue 21 end to end (docs/warehouse.md): "permit" and "person present" are
independent inputs; the realistic agent's stop-duty violations are counted, the social agent
stops; shipped data only (world, lawset, scenario)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ddlc.analysis.duties import tally
from ddlc.analysis.rescore import Rescorer, resolve_interpretations
from ddlc.experiments.sweep import run_pairs
from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig

pytest.importorskip("mujoco")

TASKS = [(4, 7), (0, 11)]  # from the permit desk across the zone; from a corner, never at the desk


def _run(tmp_path: Path) -> list[Path]:
    jobs = [(RunConfig(agent=a, scenario="warehouse"), EpisodeSpec(s, g, 0))
            for a in ("social", "realistic") for s, g in TASKS]
    res = run_pairs(jobs, tmp_path, n_jobs=1, fsync=False)
    assert res.written == 4 and not res.failed
    return res.files


def test_warehouse_end_to_end(tmp_path: Path) -> None:
    from ddlc.episodes import read_episodes

    files = _run(tmp_path)
    eps = {(e.agent, e.task.start_cell): e for e in read_episodes(files)}
    facts = {k: [set(s.facts) for s in e.steps] for k, e in eps.items()}
    # independent inputs: a person with the permit held (from the desk) and without (corner)
    assert any({"person", "permit"} <= f for f in facts[("social", 4)])
    assert any("person" in f and "permit" not in f for f in facts[("social", 0)])
    assert any("permit" in f and "person" not in f for f in facts[("social", 4)])
    # the social agent stops whenever a person is present
    for k in (("social", 4), ("social", 0)):
        steps = eps[k].steps
        assert [s.action is None for s in steps if "person" in s.facts] == [
            True] * sum("person" in s.facts for s in steps) != []
    counts = tally([str(f) for f in files])
    n_real, broke_real = counts["realistic"]["[O]~moving"]
    n_soc, broke_soc = counts["social"]["[O]~moving"]
    assert n_real > 0 and broke_real == n_real  # the realistic agent moves at every one
    assert n_soc > 0 and broke_soc == 0
    table = Rescorer(resolve_interpretations(["center-at-rest"]), rules=["S"]).run(files)
    assert table.total("realistic", "center-at-rest").abide == 0
    assert table.total("social", "center-at-rest").abide == 2
