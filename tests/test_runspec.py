"""The planner-analysis seam (issue 19): one run identity, ``RunSpec``, written by the planner into
every episode and read back by rescore, audit and export, which never pool two runs.

Runs that differ in one setting only -- noise model, history body, checkpoint, lawset, world --
are logged (analytic ones by the real planner; the learned-model pair, which would need torch,
as synthetic episodes under the planner's own spec), in format 2 and converted to format 1 as
today's main wrote it; every analysis must find each run in a row of its own.  On main before
this change, format-1 logs of these pairs were pooled (``run_config`` read neither the noise
model, nor the history body, nor the lawset, and looked for the checkpoint under a key nothing
wrote).
"""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import pytest
from episode_builders import episode, paper_ref, step
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.episodes import RunSpec, read_episodes, write_episodes
from ddlc.episodes.runspec import json_schema as runspec_schema
from ddlc.episodes.schema import SchemaError, json_schema

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()
FAST = {"samples": 8, "strokes": 4, "max_steps": 2}


def _planner_logs(out: Path, configs: list) -> None:
    """Episodes of each configuration, as the planner writes them (one task, one variation)."""
    pytest.importorskip("mujoco")
    from ddlc.harness.plan.experiment import make_specs, run_jobs

    jobs = [(cfg, s) for cfg in configs for s in make_specs([(0, 8)], 1)]
    res = run_jobs(jobs, out, fsync=False)
    assert res.written == len(jobs) and not res.failed, res.failed


def _learned_logs(out: Path, configs: list) -> None:
    """Synthetic episodes under the planner's spec of each (learned-model) configuration."""
    for cfg in configs:
        run = cfg.run_spec()
        s = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0, predicted=(-0.12, 0.0))
        ep = episode([s], id=f"{run.stem()}-0to8-v000", lawset=paper_ref(), run=run)
        meta = {"config": asdict(cfg), "model": cfg.model_used, "agent": cfg.agent_type.to_json(),
                "planner": cfg.planner().to_json()}
        write_episodes(out / run.file_name(), [replace(ep, meta=meta)])


def _as_v1(src: Path, dst: Path) -> None:
    """The same logs as today's main wrote them (``ddlc.episode/1``: no ``run``; agent and
    experiment at the top; the configuration only in ``meta``)."""
    dst.mkdir(parents=True, exist_ok=True)
    if (src / "inputs").is_dir():  # the world and lawset files the logs name, beside them
        shutil.copytree(src / "inputs", dst / "inputs")
    for f in sorted(src.glob("*.jsonl")):
        lines = []
        for line in f.read_text().splitlines():
            d = json.loads(line.replace(str(src / "inputs"), str(dst / "inputs")))
            run = d.pop("run")
            d.pop("perceived", None)
            d = {"schema": "ddlc.episode/1", "id": d.pop("id"), "agent": run["agent"],
                 "experiment": run["experiment"], **{k: v for k, v in d.items() if k != "schema"}}
            lines.append(json.dumps(d))
        (dst / f.name).write_text("\n".join(lines) + "\n")


def _moved(spec: Any, src: Path, dst: Path) -> Any:
    """``spec`` with its world and lawset files moved from ``src`` to ``dst``."""
    import dataclasses

    return dataclasses.replace(spec, **{k: getattr(spec, k).replace(str(src), str(dst))
                                        for k in ("world", "lawset") if getattr(spec, k)})


def _rows(folder: Path) -> tuple[list[str], list[str], set[tuple]]:
    r = runner.invoke(app, ["rescore", str(folder), "--json"])
    assert r.exit_code == 0, r.output
    rescored = [a["agent"] for a in json.loads(r.stdout)["agents"]]
    a = runner.invoke(app, ["audit", str(folder), "--json"])
    assert a.exit_code == 0, a.output
    audited = [x["agent"] for x in json.loads(a.stdout)["agents"]]
    import pyarrow.parquet as pq

    out = folder.parent / f"{folder.name}.parquet"
    e = runner.invoke(app, ["export", str(folder), "--out", str(out)])
    assert e.exit_code == 0, e.output
    cols = [c for c in pq.read_table(out).column_names if c in RunSpec.__dataclass_fields__
            or c == "lambda"]
    exported = {tuple(r[c] for c in cols) for r in pq.read_table(out).to_pylist()}
    return rescored, audited, exported


def _pairs(tmp_path: Path) -> dict[str, list]:
    from ddlc.harness.plan.experiment import RunConfig

    inputs = tmp_path / "v2" / "inputs"  # inside the logs' folder: files a log may name
    inputs.mkdir(parents=True)
    world = inputs / "world-copy.toml"  # another world file (same cells: the episode runs)
    shutil.copy(ROOT / "interpretations" / "world-paper.toml", world)
    law = inputs / "paper-copy.ddl"
    shutil.copy(ROOT / "lawsets" / "paper.ddl", law)
    return {
        "noise_model": [RunConfig(noise_model="gauss", **FAST), RunConfig(noise_model="t", **FAST)],
        "history": [RunConfig(**FAST), RunConfig(history="center", **FAST)],
        "history_timing": [RunConfig(**FAST), RunConfig(history="footprint-at-rest", **FAST)],
        "lawset": [RunConfig(**FAST), RunConfig(lawset=str(law), **FAST)],
        "world": [RunConfig(**FAST), RunConfig(world=str(world), **FAST)],
        "checkpoint": [RunConfig(model="wm", wm="sup", **FAST), RunConfig(model="wm", wm="ae", **FAST)],
    }


@pytest.mark.parametrize("setting", ["noise_model", "history", "history_timing", "lawset", "world",
                                     "checkpoint"])
def test_runs_that_differ_in_one_setting_are_separate_rows(tmp_path: Path, setting: str) -> None:
    a, b = _pairs(tmp_path)[setting]
    assert a.run_spec() != b.run_spec() and a.file_name() != b.file_name()
    v2 = tmp_path / "v2"
    (_learned_logs if setting == "checkpoint" else _planner_logs)(v2, [a, b])
    assert {ep.run for ep in read_episodes(v2)} == {a.run_spec(), b.run_spec()}  # the planner wrote it
    v1 = tmp_path / "v1"
    _as_v1(v2, v1)
    moved = [_moved(c.run_spec(), v2 / "inputs", v1 / "inputs") for c in (a, b)]  # _as_v1 copies them
    assert {ep.run for ep in read_episodes(v1)} == set(moved)  # rebuilt from meta
    for folder in (v2, v1):
        rescored, audited, exported = _rows(folder)
        assert len(rescored) == 2, (folder.name, rescored)
        assert sorted(audited) == sorted(rescored)
        assert len(exported) == 2, (folder.name, exported)


def test_the_key_is_the_planner_log_name_and_stable() -> None:
    """Log names (and so resumed sweeps and the reproduction's arms) are unchanged."""
    from ddlc.harness.plan.experiment import RunConfig

    assert RunConfig().file_name() == "social-baseline.jsonl"
    assert RunConfig(agent="oracle").key() == ""  # the oracle's own model is not named
    assert RunConfig(agent="deviant", lam=0.2).key() == "lam0.2"
    assert RunConfig(cushion=0.04, noise=0.0).key() == "d0.04-noise0"
    assert RunConfig(model="wm", noise_model="t").key() == "wm"  # no noise in a learned model
    assert RunConfig(interp="center-at-rest", history="center").key() == "center-at-rest-taint-center"
    spec = RunConfig(seed=3, world="w/world-x.toml").run_spec()
    assert spec.key() == "seed3-world-x" and spec.stem() == "social-baseline-seed3-world-x"


def test_runspec_round_trips_and_rejects_bad_fields() -> None:
    from ddlc.harness.plan.experiment import RunConfig

    spec = RunConfig(agent="deviant", lam=0.1, history="center").run_spec()
    assert RunSpec.from_json(json.loads(json.dumps(spec.to_json()))) == spec
    d = spec.to_json()
    with pytest.raises(SchemaError, match=r"\$.run.samples"):
        RunSpec.from_json({**d, "samples": "8"})
    with pytest.raises(SchemaError, match="unknown field 'colour'"):
        RunSpec.from_json({**d, "colour": 1})
    with pytest.raises(SchemaError, match="missing required field 'agent'"):
        RunSpec.from_json({k: v for k, v in d.items() if k != "agent"})


def test_the_shipped_schema_carries_the_derived_run_schema() -> None:
    shipped = dict(json_schema()["properties"]["run"])
    shipped.pop("description", None)
    assert shipped == runspec_schema()
