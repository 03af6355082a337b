"""The learned model's packed forward pass (oneDNN) against the reference torch path."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
torch = pytest.importorskip("torch")

from ddlc.harness.plan.rrt import PlannerConfig, candidate_strokes  # noqa: E402
from ddlc.harness.wm.model import LatentWorldModel  # noqa: E402
from ddlc.harness.wm.packed import PackedHead, agrees  # noqa: E402

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module", params=["sup", "paper-error"])
def models(request):
    return LatentWorldModel(request.param), LatentWorldModel(request.param, packed=False)


def _round(model: LatentWorldModel, b: int = 8, k: int = 64, seed: int = 0):
    """One RRT round as the planner asks it: B latent nodes (standardised, so about N(0, 1)),
    K strokes from behind each node's probed cube."""
    rng = np.random.default_rng(seed)
    states = rng.normal(size=(b, model.nets.dim)).astype(np.float32)
    xy = model.probe_xy(states)
    targets = rng.uniform(-0.2, 0.2, (b, 2))
    strokes = candidate_strokes(xy, targets, k, model.half_size, PlannerConfig(), rng)
    return list(states), strokes


def test_packed_head_is_used_where_onednn_runs(models):
    fast, ref = models
    if not torch.backends.mkldnn.is_available():
        pytest.skip("this torch has no oneDNN: the reference path is the only one")
    assert isinstance(fast._head(), PackedHead)
    assert ref._head() is None
    # one head per loaded network, shared by the models built from it (a model per episode)
    assert LatentWorldModel(fast.path)._head() is fast._head()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_packed_round_matches_reference_and_row_wise(models, seed):
    fast, ref = models
    states, strokes = _round(fast, seed=seed)
    packed = fast.predict_blocks(states, strokes)
    blocks = ref.predict_blocks(states, strokes)
    b, k = strokes.shape[:2]
    rows = ref.predict_states(np.repeat(np.stack(states), k, axis=0), strokes.reshape(-1, 4))
    assert packed.xy.shape == (b * k, 2) and packed.states.shape == (b * k, fast.nets.dim)
    # batched (reference) vs unbatched: the node-only work shared, same map
    np.testing.assert_allclose(blocks.xy, rows.xy, atol=1e-6)
    np.testing.assert_allclose(blocks.states, rows.states, atol=1e-5)
    # packed (oneDNN) vs reference: float32 rounding only (metres on xy)
    np.testing.assert_allclose(packed.xy, blocks.xy, atol=1e-6)
    np.testing.assert_allclose(packed.states, blocks.states, atol=1e-5)
    assert np.abs(packed.xy - blocks.xy).max() < 1e-6 and np.ptp(packed.xy) > 0.05  # real answers


def test_a_head_that_disagrees_is_refused(models):
    fast, _ = models
    if not torch.backends.mkldnn.is_available():
        pytest.skip("this torch has no oneDNN")
    head = PackedHead(fast.nets)
    assert agrees(head, fast.nets)
    w, b = head.hidden[0]
    head.hidden[0] = (w, b + 1e-3)  # one packed layer off by a little: caught by the probe batch
    assert not agrees(head, fast.nets)
