"""The planner's forward pass with its weights prepared once (CPU inference only).

One RRT round rolls B nodes x K strokes (512 rows at the paper's settings) through the
transition and the xy probe.  Its five matrix products run on the faster of two kernels for the
CPU, chosen by its instruction set (:func:`onednn_is_faster`), never by timing, so that a machine
always computes the same bits:

* with AVX-512, oneDNN (``torch.ops.mkldnn._linear_pointwise``, the op PyTorch's own CPU compiler
  emits), the weights reordered once per model into the blocked layout the kernel reads, the
  ReLU fused: about twice MKL's sgemm there.  Same float32 math, another order of summation:
  results agree with :meth:`WMNets.step_blocks` to float32 rounding (a few 1e-8 m on the probe's
  xy; ``tests/test_wm_packed.py``), not bit for bit;
* with AVX2 only (an AMD EPYC: oneDNN's AVX2 kernels run at 0.88x MKL's there), MKL's sgemm
  through ``F.linear``, the reference's own calls: the round is then the reference's bit for bit.

Around the products the round does no more than it must (the node-only work on the B node rows,
no repeated centres, the first layer on a scratch tensor the head keeps, the residual in place);
that restructuring is exact: the same round composed the plain way gives the same bits
(``tests/test_wm_packed.py``), and so the same decisions.  The scratch tensor makes a head
single-threaded: one planner uses it at a time (as the loop does).

:func:`packed_head` returns ``None`` when an op is missing or the head disagrees with the
reference on a probe batch: the model then keeps the reference path.  ``benchmarks/bench_plan.py
--loop`` measures both.
"""

from __future__ import annotations

from typing import Any

import torch
from torch.nn import functional as F

from ddlc.harness.wm.nets import LEN_SCALE, N_STROKE_FEATURES, POS_SCALE, REL_SCALE, run_layers

_vector_norm = torch.linalg.vector_norm

#: The reference and the packed pass must agree this closely on the probe batch (metres).
AGREE_M = 1e-5
#: Rows of one RRT round at the paper's settings (8 extensions x 64 strokes): the batch size
#: the packed weights' layout is chosen for (any other batch runs on them too).
ROWS = 512


def has_onednn() -> bool:
    """Whether this torch has oneDNN and its fused linear op."""
    return torch.backends.mkldnn.is_available() and hasattr(torch.ops.mkldnn, "_linear_pointwise")


def onednn_is_faster() -> bool:
    """Whether the products should run on oneDNN: this torch has it and the CPU runs its AVX-512
    kernels (else the reference's ``F.linear``, MKL's sgemm, is the faster)."""
    return has_onednn() and torch.backends.cpu.get_cpu_capability().startswith("AVX512")


class PackedHead:
    """``WMNets.step_blocks`` followed by ``WMNets.xy`` (see the module docstring); ``onednn``:
    the products' kernel (``None``: :func:`onednn_is_faster`)."""

    def __init__(self, nets: Any, onednn: bool | None = None) -> None:
        self.onednn = onednn_is_faster() if onednn is None else bool(onednn)
        self._lp = torch.ops.mkldnn._linear_pointwise.default if self.onednn else None  # resolved once
        self.nets = nets
        tr = nets.transition
        self.d = int(tr.latent)
        seq = tr.f.net
        first = seq[0]
        with torch.no_grad():
            self.w_node = first.weight[:, : self.d].contiguous()
            self.b_node = first.bias.detach().clone()
            self.w_feat_t = first.weight[:, self.d:].t().contiguous()
        hidden = [m for m in seq[1:] if isinstance(m, torch.nn.Linear)]
        probe = [m for m in nets.xy_probe.net if isinstance(m, torch.nn.Linear)]
        self.hidden = [self._pack(m) for m in hidden]
        self.probe = [self._pack(m) for m in probe]
        #: the xy probe's own weights for the node rows (``F.linear``, the reference's kernels)
        self.node_probe = [(m.weight.detach(), m.bias.detach()) for m in probe]
        self._scratch: torch.Tensor | None = None

    def _pack(self, m: torch.nn.Linear) -> tuple[torch.Tensor, torch.Tensor]:
        """The weight in the blocked layout oneDNN's kernel reads for a round of ``ROWS`` rows
        (reordered once, not per call; a plain oneDNN tensor where this torch cannot); for MKL
        the layer's own weight."""
        with torch.no_grad():
            w = m.weight.detach()
            if not self.onednn:
                return w, m.bias.detach()
            reorder = getattr(torch.ops.mkldnn, "_reorder_linear_weight", None)
            try:
                packed = reorder(w, ROWS) if reorder is not None else w.to_mkldnn()
            except RuntimeError:
                packed = w.to_mkldnn()
            return packed, m.bias.detach().clone()

    def _chain(self, x: torch.Tensor, layers: list[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
        """Linear layers with a ReLU between each pair (the MLP's shape), the last one plain."""
        if not self.onednn:
            return run_layers(x, layers)
        last = len(layers) - 1
        for i, (w, b) in enumerate(layers):
            x = self._lp(x, w, b, "relu" if i < last else "none", [], "")
        return x

    def xy(self, zn: torch.Tensor) -> torch.Tensor:
        """The xy probe (metres) on latent rows."""
        return self._chain(zn, self.probe).mul_(POS_SCALE)

    def node_xy(self, zn: torch.Tensor) -> torch.Tensor:
        """``WMNets.xy`` on the node rows, the same ``F.linear``/ReLU calls without the modules."""
        return run_layers(zn, self.node_probe).mul_(POS_SCALE)

    def _first_layer(self, b: int, k: int) -> torch.Tensor:
        """The round's (B*K,H) first-layer scratch tensor, allocated by torch once per round
        shape and rewritten every round: nothing of a round keeps it (the next product reads it
        and writes a new tensor)."""
        if self._scratch is None or self._scratch.shape[0] != b * k:
            self._scratch = torch.empty(b * k, self.w_node.shape[0])
        return self._scratch

    def step_blocks_xy(self, zn: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Block ``j`` of ``actions`` (B,K,4) from latent row ``j`` of ``zn`` (B,D): the next
        latents (B*K,D) and their xy (B*K,2), as ``Transition.forward_blocks`` + the probe.

        The node's xy enters the stroke features by broadcasting (``block_features``), the
        first layer's node share is copied into the rows of its block and the stroke share
        added onto it in place (``addmm_``: the same product onto the same rows as ``addmm``),
        the residual is added in place: the same float32 operations, fewer copies.
        """
        b, k = actions.shape[:2]
        feats = block_features(self.node_xy(zn), actions)
        h = self._first_layer(b, k)
        h.view(b, k, -1).copy_(F.linear(zn, self.w_node, self.b_node)[:, None, :])
        h.addmm_(feats, self.w_feat_t).relu_()
        h = self._chain(h, self.hidden) if self.hidden else h.clone()  # never hand out the scratch
        z1 = h.view(b, k, self.d).add_(zn[:, None, :]).view(b * k, self.d)
        return z1, self.xy(z1)


def block_features(xy: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """:func:`~ddlc.harness.wm.nets.stroke_features` of block ``j`` of ``actions`` (B,K,4) from
    the centre ``xy[j]`` (B,2), without repeating the centres: (B*K,11), element for element
    the same float32 operations (the length by ``torch.linalg.vector_norm``, where
    ``Tensor.norm`` ends up, without its Python dispatch)."""
    b, k = actions.shape[:2]
    start, d = actions[..., :2], actions[..., 2:]
    length = _vector_norm(d, dim=2, keepdim=True).clamp_min_(1e-9)  # Tensor.norm's own kernel
    u = d / length
    rel = (xy[:, None, :] - start) / REL_SCALE
    along = (rel * u).sum(dim=2, keepdim=True)
    across = rel[..., :1] * u[..., 1:] - rel[..., 1:] * u[..., :1]
    return torch.cat([actions / POS_SCALE, rel, along, across, u, length / LEN_SCALE], dim=2).view(
        b * k, N_STROKE_FEATURES)


def agrees(head: PackedHead, nets: Any) -> bool:
    """Whether ``head`` gives the reference's answer on a fixed probe batch (float tolerance)."""
    g = torch.Generator().manual_seed(0)
    zn = torch.randn(3, head.d, generator=g)
    a = torch.randn(3, 5, 4, generator=g) * 0.05
    with torch.no_grad():
        z_ref = nets.step_blocks(zn, a)
        xy_ref = nets.xy(z_ref)
        z1, xy = head.step_blocks_xy(zn, a)
    return bool(torch.allclose(z1, z_ref, atol=1e-4, rtol=1e-4)
                and float((xy - xy_ref).abs().max()) <= AGREE_M)


def packed_head(nets: Any) -> PackedHead | None:
    """A :class:`PackedHead` for ``nets``, or ``None`` where it cannot serve them (an op this
    build lacks, or a probe batch that disagrees)."""
    try:
        head = PackedHead(nets)
        return head if agrees(head, nets) else None
    except (RuntimeError, AttributeError, TypeError):  # an op this build lacks
        return None
