"""The learned model's packed forward pass (oneDNN) against the reference torch path."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
torch = pytest.importorskip("torch")

from ddlc.harness.plan.rrt import PlannerConfig, candidate_strokes  # noqa: E402
from ddlc.harness.wm.model import LatentWorldModel  # noqa: E402
from ddlc.harness.wm.packed import PackedHead, agrees, has_onednn, onednn_is_faster  # noqa: E402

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


def test_packed_head_is_used_on_the_faster_kernel(models):
    fast, ref = models
    assert isinstance(fast._head(), PackedHead)
    assert fast._head().onednn == onednn_is_faster()  # oneDNN where the CPU has AVX-512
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


#: The heads' kernels this torch can run (oneDNN where it has it, the reference's F.linear always).
KERNELS = [pytest.param(True, id="onednn", marks=pytest.mark.skipif(not has_onednn(), reason="no oneDNN")),
           pytest.param(False, id="reference-kernels")]


@pytest.mark.parametrize("onednn", KERNELS)
def test_a_head_that_disagrees_is_refused(models, onednn):
    fast, _ = models
    head = PackedHead(fast.nets, onednn)
    assert agrees(head, fast.nets)
    w, b = head.hidden[0]
    head.hidden[0] = (w, b + 1e-3)  # one layer off by a little: caught by the probe batch
    assert not agrees(head, fast.nets)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_head_on_the_reference_kernels_is_the_reference_bit_for_bit(models, seed):
    """Without oneDNN's products (CPUs without AVX-512) the head makes the reference's own
    ``F.linear`` calls: the round is ``WMNets.step_blocks`` + ``WMNets.xy``, bit for bit."""
    fast, _ = models
    head = PackedHead(fast.nets, onednn=False)
    states, strokes = _round(fast, seed=seed)
    zn = torch.from_numpy(np.stack(states))
    a = torch.from_numpy(strokes.astype(np.float32))
    with torch.inference_mode():
        z1, xy = head.step_blocks_xy(zn, a)
        z_ref = fast.nets.step_blocks(zn, a)
        xy_ref = fast.nets.xy(z_ref)
    assert torch.equal(z1, z_ref) and torch.equal(xy, xy_ref)
    assert float(xy.std()) > 0.01


# -- the round as restructured (node xy without modules, broadcast features, in-place residual)
def _reference_round(head: PackedHead, zn, a):
    """The packed round composed the plain way: the node xy through ``WMNets.xy`` and repeated,
    ``stroke_features`` on the repeated rows, the residual on repeated latents (the same packed
    weights and kernels as ``PackedHead.step_blocks_xy``)."""
    from torch.nn import functional as F

    from ddlc.harness.wm.nets import POS_SCALE, stroke_features

    b, k = a.shape[:2]
    feats = stroke_features(head.nets.xy(zn).repeat_interleave(k, dim=0), a.reshape(b * k, 4))
    node = F.linear(zn, head.w_node, head.b_node).repeat_interleave(k, dim=0)
    h = torch.addmm(node, feats, head.w_feat_t).relu_()
    h = _products(head, h, head.hidden)
    z1 = zn.repeat_interleave(k, dim=0) + h
    return z1, _products(head, z1, head.probe) * POS_SCALE


def _products(head: PackedHead, x, layers):
    """The head's layers one call each on its kernel, a ReLU after all but the last."""
    from torch.nn import functional as F

    for i, (w, bias) in enumerate(layers):
        last = i + 1 == len(layers)
        if head.onednn:
            x = torch.ops.mkldnn._linear_pointwise(x, w, bias, "none" if last else "relu", [], "")
        else:
            x = F.linear(x, w, bias) if last else F.relu(F.linear(x, w, bias))
    return x


class _ReferenceHead(PackedHead):
    def step_blocks_xy(self, zn, actions):
        return _reference_round(self, zn, actions)


def _packed_or_skip(model: LatentWorldModel) -> PackedHead:
    head = model._head()
    if head is None:
        pytest.skip("this torch cannot run the packed round")
    return head


@pytest.mark.parametrize("onednn", KERNELS)
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_packed_round_is_the_plain_composition_bit_for_bit(models, seed, onednn):
    fast, _ = models
    head = PackedHead(fast.nets, onednn)
    states, strokes = _round(fast, seed=seed)
    zn = torch.from_numpy(np.stack(states))
    a = torch.from_numpy(strokes.astype(np.float32))
    with torch.inference_mode():
        z1, xy = head.step_blocks_xy(zn, a)
        z_ref, xy_ref = _reference_round(head, zn, a)
    assert torch.equal(z1, z_ref) and torch.equal(xy, xy_ref)
    assert float(xy.std()) > 0.01  # real answers, not a constant


def test_block_features_are_stroke_features_of_the_repeated_centres(models):
    from ddlc.harness.wm.nets import stroke_features
    from ddlc.harness.wm.packed import block_features

    fast, _ = models
    for seed in range(5, 11):
        states, strokes = _round(fast, seed=seed)
        if seed % 2:  # zero-length, tiny and long pushes: the clamped and the far lengths
            scale = np.random.default_rng(seed).choice([0.0, 1e-7, 1.0, 30.0], size=(*strokes.shape[:2], 1))
            strokes[..., 2:] *= scale
        a = torch.from_numpy(strokes.astype(np.float32))
        xy = torch.from_numpy(fast.probe_xy(np.stack(states)).astype(np.float32))
        b, k = a.shape[:2]
        assert torch.equal(block_features(xy, a),
                           stroke_features(xy.repeat_interleave(k, dim=0), a.reshape(b * k, 4)))


def _episode_runs(monkeypatch, heads):
    """Whole paper-protocol episodes on the learned model, once per head (``heads(nets)`` yields
    each; ``None``: the model's own): their steps (actions, verdicts, predictions) and outcomes."""
    from ddlc.harness.plan.experiment import RunConfig, Runner, make_specs, parse_tasks
    from ddlc.harness.wm import model as wm_model

    cfg = RunConfig(agent="social", model="wm", wm="paper-error", interp="footprint-at-rest",
                    history="footprint", max_steps=6)
    runner = Runner(cfg)
    specs = make_specs(parse_tasks("0-8,3-5", runner.world, runner.scenario), 1)
    nets = runner.model_for(0).nets
    _packed_or_skip(runner.model_for(0))

    def steps(ep):
        return [(s.action, s.frozen, s.conclusions, s.predicted_xy, s.perceived_xy, s.xy_after)
                for s in ep.steps], ep.outcome

    runs = []
    for head in heads(nets):
        if head is not None:
            monkeypatch.setitem(wm_model._PACKED, nets, head)
        runs.append([steps(runner.run(s)) for s in specs])
    assert sum(a is not None for ep, _ in runs[0] for a, *_ in ep) >= 4  # the episodes act
    return runs


def test_episodes_decide_the_same_as_the_plain_round(monkeypatch):
    """The restructured round and the plain composition give the same decisions, step for step."""
    fast, plain = _episode_runs(monkeypatch, lambda nets: [None, _ReferenceHead(nets)])
    assert fast == plain


@pytest.mark.skipif(not has_onednn(), reason="no oneDNN")
def test_episodes_decide_the_same_on_either_kernel(monkeypatch):
    """oneDNN's products and the reference's (another order of summation, float32 rounding
    apart): the same actions, verdicts and outcomes, step for step."""
    runs = _episode_runs(monkeypatch, lambda nets: [PackedHead(nets, onednn=o) for o in (True, False)])
    decided = [[([s[:3] for s in ep], out) for ep, out in run] for run in runs]
    assert decided[0] == decided[1]


def test_a_round_keeps_nothing_of_the_one_before(models):
    """The round's scratch tensor is rewritten by the next round: what a round returned (the
    tree keeps its latents) stays as it was, and equals a fresh head's answer."""
    fast, _ = models
    _packed_or_skip(fast)
    first = fast.predict_blocks(*_round(fast, seed=8))
    kept = first.states.copy(), first.xy.copy()
    fast.predict_blocks(*_round(fast, seed=9))
    assert np.array_equal(first.states, kept[0]) and np.array_equal(first.xy, kept[1])
    fresh = PackedHead(fast.nets)
    states, strokes = _round(fast, seed=8)
    with torch.inference_mode():
        z1, xy = fresh.step_blocks_xy(torch.from_numpy(np.stack(states)),
                                      torch.from_numpy(strokes.astype(np.float32)))
    assert np.array_equal(z1.numpy(), kept[0]) and np.array_equal(xy.numpy().astype(np.float64), kept[1])


def test_probes_without_modules_are_the_modules_bit_for_bit(models):
    """``probe_xy`` and the sign probe run the probes' layers without module calls: the same
    bits as ``WMNets.xy`` and ``sign_probe`` through the modules, on latents of every scale."""
    fast, _ = models
    assert fast._xy_layers is not None and fast._sign_layers is not None  # the plain shape
    from ddlc.harness.wm.nets import run_layers

    z = torch.from_numpy((np.random.default_rng(3).normal(size=(64, fast.nets.dim)) *
                          np.geomspace(0.01, 10.0, 64)[:, None]).astype(np.float32))
    with torch.inference_mode():
        assert np.array_equal(fast.probe_xy(z.numpy()), fast.nets.xy(z).double().numpy())
        logits = run_layers(z, fast._sign_layers)
        assert torch.equal(logits, fast.nets.sign_probe(z))
        assert len(set(logits.argmax(dim=1).tolist())) > 1  # the probe tells signs apart here
