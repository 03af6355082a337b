"""``ddlc calibrate``: split conformal on synthetic errors with a known law, and on real logs."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from ddlc.analysis.calibrate import (
    EpisodeErrors,
    calibrate,
    conformal_delta,
    conformal_rank,
    coverage_bound,
    episode_errors,
    linf_point_segment,
)
from ddlc.errors import DdlcError
from ddlc.lower.interpret import load_interpretation

SCALE = 0.02  # exponential errors: the q-quantile is -SCALE * ln(1 - q)


def _known_quantile(q: float) -> float:
    return -SCALE * math.log(1 - q)


def test_rank_is_the_conformal_one():
    assert conformal_rank(99, 0.9) == 90  # (n+1)(1-alpha) exactly an integer
    assert conformal_rank(100, 0.9) == 91
    assert conformal_rank(9, 0.9) == 9
    with pytest.raises(DdlcError, match="too few"):
        conformal_delta(np.arange(8.0), 0.9)
    with pytest.raises(DdlcError, match="strictly between"):
        conformal_delta(np.arange(8.0), 1.0)


def test_large_sample_returns_the_known_quantile():
    rng = np.random.default_rng(1)
    n = 40_000
    s = rng.exponential(SCALE, n)
    for q in (0.5, 0.9, 0.95):
        d = conformal_delta(s, q)
        # DKW: the empirical CDF is within eps of the true one w.p. 1 - 2exp(-2 n eps^2) (~1e-9)
        eps = 0.016
        assert _known_quantile(q - eps) < d < _known_quantile(q + eps)
        assert abs(d - _known_quantile(q)) < 0.05 * _known_quantile(q)


@pytest.mark.parametrize("n", [19, 50])
def test_coverage_guarantee_on_fresh_draws(n):
    """E[F(δ)] over many calibration sets lies in [1-α, 1-α + 1/(n+1)], F the true CDF."""
    rng = np.random.default_rng(n)
    reps, target = 4000, 0.9
    cov = np.empty(reps)
    for i in range(reps):
        d = conformal_delta(rng.exponential(SCALE, n), target)
        cov[i] = 1 - math.exp(-d / SCALE)  # exact coverage of δ on a fresh draw
    lo, hi = coverage_bound(n, target)
    se = cov.std() / math.sqrt(reps)
    assert lo - 4 * se <= cov.mean() <= hi + 4 * se
    assert hi < target + 1 / (n + 1) + 1e-12
    # and measured on fresh draws directly (not through the CDF)
    d = conformal_delta(rng.exponential(SCALE, 2000), target)
    fresh = rng.exponential(SCALE, 200_000)
    assert (fresh <= d).mean() >= target - 0.01


def test_split_by_episode_and_record():
    rng = np.random.default_rng(3)
    errs = EpisodeErrors(ids=[f"e{i}" for i in range(200)],
                         scores=[rng.exponential(SCALE, 6) for _ in range(200)],
                         agents={"social"}, models={"synthetic"}, files=["x.jsonl"])
    cal = calibrate(errs, 0.9, holdout=0.5, seed=0)
    assert cal.n_calibration + cal.n_holdout == 1200 and cal.n_calibration == 600
    assert abs(cal.delta - _known_quantile(0.9)) < 0.15 * _known_quantile(0.9)
    assert cal.holdout_interval[0] <= 0.9 <= cal.holdout_interval[1] or cal.holdout_coverage >= 0.9
    assert calibrate(errs, 0.9, holdout=0.5, seed=0) == cal  # deterministic split
    assert calibrate(errs, 0.9, holdout=0.5, seed=1).delta != cal.delta


def test_linf_point_segment_matches_dense_sampling():
    rng = np.random.default_rng(0)
    p, a, b = (rng.normal(0, 0.1, (300, 2)) for _ in range(3))
    b[:20] = a[:20]  # degenerate segments
    s = np.linspace(0, 1, 4001)
    q = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    dense = np.abs(p[:, None, :] - q).max(axis=2).min(axis=1)
    exact = linf_point_segment(p, a, b)
    assert np.all(exact <= dense + 1e-12)
    assert np.allclose(exact, dense, atol=1e-4)


@pytest.mark.sim
def test_real_logs_validate_on_fresh_episodes(tmp_path):
    """Calibrate on one batch of `sim run` episodes, check the coverage on a fresh batch."""
    pytest.importorskip("mujoco")
    from ddlc.cli import app
    from ddlc.experiments.sweep import run_pairs
    from ddlc.harness.plan.experiment import RunConfig, make_specs

    specs = make_specs([(0, 8), (3, 5), (2, 6), (7, 1)], 3)
    for seed, where in ((0, "cal"), (1, "fresh")):
        cfg = RunConfig(agent="social", samples=64, strokes=32, seed=seed)
        res = run_pairs([(cfg, s) for s in specs], tmp_path / where, fsync=False)
        assert not res.failed
    errs = episode_errors([tmp_path / "cal"], "path")
    rest = episode_errors([tmp_path / "cal"], "rest")
    assert errs.n_actions >= 20
    assert all(np.all(p >= r) for p, r in zip(errs.scores, rest.scores, strict=True))
    out = tmp_path / "interp.toml"
    runner = CliRunner()
    r = runner.invoke(app, ["calibrate", str(tmp_path / "cal"), "--coverage", "0.9", "--out", str(out)])
    assert r.exit_code == 0, r.output
    interp = load_interpretation(out)
    rec = tomllib.loads(out.read_text())["calibration"]
    assert interp.cushion == rec["delta"] > 0 and interp.body == "footprint"
    assert rec["n_calibration"] + rec["n_holdout"] == errs.n_actions
    # the cushion is the conformal quantile of the calibration half, so bigger than most errors
    assert (errs.pooled() <= interp.cushion).mean() >= 0.75
    r = runner.invoke(app, ["calibrate", str(tmp_path / "fresh"), "--check", str(out)])
    assert r.exit_code == 0, r.output
    assert "consistent" in r.output and "NOT" not in r.output
    # a cushion far too small is caught by the check
    bad = tmp_path / "bad.toml"
    bad.write_text(out.read_text().replace(f"delta = {rec['delta']!r}", "delta = 0.001"))
    r = runner.invoke(app, ["calibrate", str(tmp_path / "fresh"), "--check", str(bad)])
    assert r.exit_code == 1 and "NOT consistent" in r.output
    # --body center writes a centre interpretation with the same delta
    out2 = tmp_path / "c.toml"
    r = runner.invoke(app, ["calibrate", str(tmp_path / "cal"), "--body", "center", "--out", str(out2)])
    assert r.exit_code == 0 and load_interpretation(out2).body == "center"
    assert load_interpretation(out2).cushion == interp.cushion


def test_no_predictions_is_a_clear_error(tmp_path):
    with pytest.raises(DdlcError, match="no such episode log"):
        episode_errors([tmp_path / "missing.jsonl"])
    with pytest.raises(DdlcError, match="no executed action"):
        calibrate(EpisodeErrors(), 0.9)
