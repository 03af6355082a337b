"""The analytic model's noise shapes (``--noise-model gauss|t|mixture``, issue 11 item 6)."""

from __future__ import annotations

import numpy as np
import pytest

from ddlc.errors import DdlcError
from ddlc.harness.plan.models import AnalyticPushModel, ModelContext, make_model
from ddlc.lower.world_file import load_world


def _errors(noise_model: str, n: int = 20000) -> np.ndarray:
    m = AnalyticPushModel(load_world(), noise=0.01, seed=3, noise_model=noise_model)
    strokes = np.tile([-0.1, 0.0, 0.0, 0.0], (n, 1))  # a miss: the noise-free answer is the start
    return np.linalg.norm(m.predict(np.zeros(2), strokes).xy, axis=1)


def test_tail_shapes():
    ratios = {}
    for name in ("gauss", "t", "mixture"):
        e = _errors(name)
        ratios[name] = np.quantile(e, 0.99) / np.median(e)
    assert 2.3 < ratios["gauss"] < 2.9  # Rayleigh: 2.58
    assert 8.0 < ratios["t"] < 12.0 and 8.0 < ratios["mixture"] < 12.0  # the paper's ~10


def test_gauss_draws_are_unchanged():
    m = AnalyticPushModel(load_world(), noise=0.02, seed=5)
    strokes = np.tile([-0.1, 0.0, 0.0, 0.0], (7, 1))
    expected = np.random.default_rng(5).normal(size=(7, 2)) * 0.02
    np.testing.assert_allclose(m.predict(np.zeros(2), strokes).xy, expected)


def test_from_context_and_errors():
    ctx = ModelContext(world=load_world(), noise=0.01, options={"noise_model": "t"})
    assert make_model("analytic", ctx).noise_model == "t"
    assert make_model("analytic", ModelContext(world=load_world())).noise_model == "gauss"
    with pytest.raises(DdlcError, match="unknown noise model 'cauchy'"):
        AnalyticPushModel(load_world(), noise_model="cauchy")
