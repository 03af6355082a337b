"""Held-out metrics of a world model: probe errors (m) of the encoded frame and of 1- and
3-step predicted latents, the ``wm-state`` ablation, cell and sign accuracy, and the no-motion
baseline (the true centre before the strokes, as if nothing moved)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from ddlc.harness.wm.checkpoint import WMNets
from ddlc.harness.wm.data import Arrays

#: Paper: WM + probe error per executed action (m).
PAPER = {"mean": 0.031, "median": 0.019, "iqr": 0.020, "p90": 0.067, "p99": 0.190}
QUANTILE_KEYS = ("n", "mean", "median", "iqr", "p90", "p99")


def quantiles(err: np.ndarray) -> dict[str, float]:
    """n, mean, median, IQR, p90, p99 of a vector of errors."""
    e = np.asarray(err, dtype=float).ravel()
    if e.size == 0:
        return {k: float("nan") for k in QUANTILE_KEYS} | {"n": 0}
    q25, q50, q75, q90, q99 = np.quantile(e, [0.25, 0.5, 0.75, 0.9, 0.99])
    return {"n": int(e.size), "mean": float(e.mean()), "median": float(q50), "iqr": float(q75 - q25),
            "p90": float(q90), "p99": float(q99)}


def _world(manifest: dict[str, Any] | None) -> Any:
    from ddlc.harness.sim.scene import resolve_world

    return resolve_world((manifest or {}).get("config", {}).get("world"))


@torch.no_grad()
def evaluate(nets: WMNets, arrays: Arrays, manifest: dict[str, Any] | None = None,
             horizons: tuple[int, ...] = (1, 3)) -> dict[str, Any]:
    """Every metric of ``docs/world-model.md`` on ``arrays`` (usually held-out episodes)."""
    from ddlc.harness.wm.checkpoint import encode_all

    world = _world(manifest)
    zn = encode_all(nets, arrays.images)  # (E, T+1, D)
    e_, t1, d = zn.shape
    xy = torch.from_numpy(arrays.xy).double()
    acts = torch.from_numpy(arrays.actions)
    enc_xy = nets.xy(zn.reshape(-1, d)).reshape(e_, t1, 2).double()
    sign_hat = nets.sign_probe(zn.reshape(-1, d)).argmax(dim=1).numpy()
    out: dict[str, Any] = {"episodes": int(e_), "frames": int(e_ * t1)}
    enc_err = (enc_xy - xy).norm(dim=2).numpy()
    out["encoded"] = quantiles(enc_err)
    cells_true = world.cell_of(arrays.xy.reshape(-1, 2).astype(float))
    cells_hat = world.cell_of(enc_xy.reshape(-1, 2).numpy())
    out["cell_accuracy"] = float((cells_true == cells_hat).mean())
    out["sign_accuracy"] = float((sign_hat == arrays.sign.reshape(-1)).mean())
    moved_1 = None
    for h in horizons:
        if h > t1 - 1:
            continue
        n0 = t1 - h
        cur = zn[:, :n0].reshape(-1, d)
        cur_s = enc_xy[:, :n0].reshape(-1, 2).float()
        for k in range(h):
            a = acts[:, k : k + n0].reshape(-1, 4)
            cur = nets.step(cur, a)
            cur_s = nets.state_step(cur_s, a)
        target = xy[:, h : h + n0].reshape(-1, 2)
        pred = nets.xy(cur).double()
        err = (pred - target).norm(dim=1).numpy()
        base = (xy[:, :n0].reshape(-1, 2) - target).norm(dim=1).numpy()
        st = (cur_s.double() - target).norm(dim=1).numpy()
        moved = base > 1e-3
        key = f"step{h}"
        out[key] = quantiles(err)
        out[f"{key}_moved"] = quantiles(err[moved])
        out[f"{key}_state"] = quantiles(st)
        out[f"{key}_no_motion"] = quantiles(base)
        out[f"{key}_no_motion_moved"] = quantiles(base[moved])
        out[f"{key}_cell_accuracy"] = float(
            (world.cell_of(pred.numpy()) == world.cell_of(target.numpy())).mean())
        if h == 1:
            moved_1 = float(moved.mean())
    out["moved_share"] = moved_1
    return out


def rows(metrics: dict[str, Any]) -> list[tuple[str, dict[str, float]]]:
    """(label, quantiles) rows in the order ``ddlc wm eval`` prints them."""
    labels = [("encoded frame", "encoded")]
    for h in (1, 3):
        labels += [(f"{h}-step predicted latent", f"step{h}"),
                   (f"{h}-step, strokes that moved the cube", f"step{h}_moved"),
                   (f"{h}-step wm-state (xy read once)", f"step{h}_state"),
                   (f"{h}-step no-motion baseline", f"step{h}_no_motion"),
                   (f"{h}-step no-motion, strokes that moved", f"step{h}_no_motion_moved")]
    return [(lab, metrics[k]) for lab, k in labels if k in metrics]
