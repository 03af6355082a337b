"""``ddlc calibrate-noise``: the analytic noise fitted to the executed error (issue 20, item 3)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from typer.testing import CliRunner  # noqa: E402

from ddlc.cli import app  # noqa: E402
from ddlc.errors import DdlcError  # noqa: E402
from ddlc.experiments.noise import (  # noqa: E402
    PAPER_FIG4B,
    FitSettings,
    executed_error_at,
    executed_errors,
    fit_shape,
    loss,
    parse_target,
)

TINY = FitSettings(agents=("social",), tasks="0-8,3-5,1-7", variations=1)


def test_targets_parse_and_bad_ones_are_clean_errors() -> None:
    assert parse_target(None) == parse_target("paper") == PAPER_FIG4B
    assert parse_target("median=0.02, p90=0.05") == {"median": 0.02, "p90": 0.05}
    for bad, why in (("p95=0.1", "unknown quantile"), ("mean=x", "NAME=METRES"), ("mean=-1", "> 0")):
        with pytest.raises(DdlcError, match=why):
            parse_target(bad)
    assert loss({"mean": 0.031, "median": 0.019}, {"mean": 0.031, "median": 0.019}) == 0
    assert loss({"mean": 0.062}, {"mean": 0.031}) == pytest.approx(math.log(2) ** 2)


def test_executed_errors_are_prediction_vs_true_rest_pose() -> None:
    from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner

    ep = Runner(RunConfig(agent="social", noise=0.02, max_steps=3)).run(EpisodeSpec(0, 8, 0))
    e = executed_errors([ep])
    done = [s for s in ep.steps if s.action is not None]
    assert len(e) == len(done) > 0
    np.testing.assert_allclose(e, [np.hypot(*np.subtract(s.predicted_xy, s.xy_after)) for s in done])


@pytest.mark.slow
def test_the_fit_recovers_a_known_noise() -> None:
    """Target = the executed error at sd 0.04 (gauss): the fit, started at the target's median,
    moves the sd there and lowers the loss."""
    want = executed_error_at("gauss", 0.04, TINY)
    target = {k: want[k] for k in ("mean", "median", "p90")}
    fit = fit_shape("gauss", target, TINY, iterations=4)
    first, best = fit.trials[0], fit.best
    assert best.loss < first.loss
    assert abs(best.sigma - 0.04) < abs(first.sigma - 0.04)
    assert abs(best.sigma / 0.04 - 1) < 0.35


def test_cli_calibrate_noise_json_and_errors() -> None:
    r = CliRunner().invoke(app, ["calibrate-noise", "-a", "social", "-t", "0-8", "-n", "1",
                                 "--iterations", "1", "--noise-models", "t,gauss", "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["schema"] == "ddlc.noise-fit/1" and doc["target"] == PAPER_FIG4B
    assert sorted(f["noise_model"] for f in doc["fits"]) == ["gauss", "t"]
    assert [f["loss"] for f in doc["fits"]] == sorted(f["loss"] for f in doc["fits"])
    import subprocess
    import sys

    for args, msg in ((["--target", "p95=1"], "unknown quantile 'p95'"),
                      (["--noise-models", "cauchy", "-t", "0-8", "-n", "1"], "unknown noise model 'cauchy'")):
        p = subprocess.run([sys.executable, "-m", "ddlc", "calibrate-noise", *args], capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 1 and msg in p.stderr and "Traceback" not in p.stderr, p.stderr
