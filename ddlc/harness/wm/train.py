"""The training recipe: encoder (``ae`` or ``sup``), probes and transitions on frozen latents.

Stages, in order (each resumable from the last saved step):

1. ``encoder`` -- ``ae``: reconstruct the frame (32x32) from the keypoints and pooled features,
   pixels weighted by how much they vary across the dataset (label-free); ``sup``: regress the
   cube centre and classify the sign colour from z with throw-away heads (labels shape z).
2. ``probes`` -- freeze the encoder, encode every frame once, standardise the latents, and train
   the xy probe (MSE) and the sign probe (cross-entropy) on the frozen latents.
3. ``transition`` -- the residual latent transition on frozen latents, rolled ``rollout`` steps
   from each start frame: latent MSE plus the frozen xy probe's error on each predicted latent.
4. ``state`` -- the ``wm-state`` ablation's MLP on the true cube centres (same rollout loss).

Batches are drawn from ``SeedSequence([seed, stage, step])``, so a resumed run draws the same
batches as an uninterrupted one.  Progress goes to ``progress(stage, step, total, loss)``.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.nn import functional as F

from ddlc.errors import DdlcError
from ddlc.harness.wm.checkpoint import (
    WMNets,
    encode_all,
    nets_from_args,
    save_checkpoint,
    scene_fingerprint,
    torch_save,
)
from ddlc.harness.wm.data import Arrays, WMData, load_data
from ddlc.harness.wm.nets import DECODER_SIZE, POS_SCALE, images_to_float

OBJECTIVES = ("ae", "sup")
STAGES = ("encoder", "probes", "transition", "state")
#: Centimetres: the xy losses are in squared centimetres.
CM = 0.01
Progress = Callable[[str, int, int, float], None]


@dataclass(frozen=True)
class TrainArgs:
    """Everything that determines a trained model (with the dataset)."""

    objective: str = "sup"
    seed: int = 0
    steps: int = 0  # encoder steps; 0: the objective's default
    probe_steps: int = 1500
    transition_steps: int = 2000
    state_steps: int = 1500
    batch: int = 32
    dyn_batch: int = 256
    rollout: int = 3
    lr: float = 2e-3
    keypoints: int = 16
    features: int = 32
    probe_weight: float = 1.0  # weight of the xy probe's loss in the rollout loss

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise DdlcError(f"unknown objective {self.objective!r}; expected one of {list(OBJECTIVES)}")
        if self.rollout < 1:
            raise DdlcError("rollout must be at least 1 step")

    def encoder_steps(self) -> int:
        return self.steps or {"sup": 1500, "ae": 1500}[self.objective]

    def total(self, stage: str) -> int:
        return {"encoder": self.encoder_steps(), "probes": self.probe_steps,
                "transition": self.transition_steps, "state": self.state_steps}[stage]

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["steps"] = self.encoder_steps()
        return d


def cache_key(args: TrainArgs, data_hash: str, fingerprint: str) -> str:
    """The hash a trained checkpoint is cached by (arguments, dataset, scene)."""
    blob = json.dumps([args.to_json(), data_hash, fingerprint], sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _rng(seed: int, stage: str, step: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, STAGES.index(stage), step]))


class _Partial:
    """The resumable state next to the output: ``OUT.partial`` (same format as checkpoints)."""

    def __init__(self, out: Path, key: str) -> None:
        self.path = out.with_name(out.name + ".partial")
        self.key = key

    def load(self) -> dict[str, Any] | None:
        if not self.path.exists():
            return None
        try:
            blob = torch.load(self.path, map_location="cpu", weights_only=True)
        except Exception:  # noqa: BLE001 -- an unreadable partial is started over
            return None
        return blob if isinstance(blob, dict) and blob.get("key") == self.key else None

    def save(self, nets: WMNets, stage: str, step: int, opt: torch.optim.Optimizer | None,
             heads: torch.nn.Module | None, extra: dict[str, Any] | None = None) -> None:
        from ddlc.files import atomic_path

        blob = {"key": self.key, "stage": stage, "step": step, "nets": nets.state_dict(),
                "opt": opt.state_dict() if opt is not None else {},
                "heads": heads.state_dict() if heads is not None else {},
                "extra": json.dumps(extra or {})}
        with atomic_path(self.path) as tmp:
            torch_save(blob, tmp)

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)


def _cosine(opt: torch.optim.Optimizer, total: int, start: int) -> torch.optim.lr_scheduler.LambdaLR:
    """Cosine decay of the learning rate over ``total`` steps, advanced to ``start``."""
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda s: 0.5 * (1 + float(np.cos(np.pi * min(s, total) / max(total, 1)))))
    import warnings

    with warnings.catch_warnings():  # advancing a resumed schedule before any optimiser step
        warnings.simplefilter("ignore", UserWarning)
        for _ in range(start):
            sched.step()
    return sched


def _to_decoder(x: torch.Tensor, size: int = DECODER_SIZE) -> torch.Tensor:
    """Frames (B,3,H,W) in [0,1] averaged down to the decoder's ``size`` (64 px: 2x2 blocks)."""
    if x.shape[-1] % size == 0:
        return F.avg_pool2d(x, x.shape[-1] // size) if x.shape[-1] != size else x
    return F.adaptive_avg_pool2d(x, size)


def _pixel_weights(images: np.ndarray) -> torch.Tensor:
    """1 + 10 x the per-pixel standard deviation over frames (label-free emphasis on what moves)."""
    sample = images.reshape(-1, *images.shape[-3:])[:: max(1, images.shape[0] // 4)][:2000]
    small = _to_decoder(images_to_float(torch.from_numpy(np.ascontiguousarray(sample))))
    std = small.std(dim=0).mean(dim=0, keepdim=True)
    return 1.0 + 10.0 * std / std.max().clamp_min(1e-6)


def _windows(n_ep: int, t: int, rollout: int) -> np.ndarray:
    """(episode, start) pairs of every rollout window."""
    return np.array([(e, s) for e in range(n_ep) for s in range(t - rollout + 1)], dtype=int)


def _rollout_loss(step: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], z: torch.Tensor,
                  a: torch.Tensor, xy: torch.Tensor, position: Callable[[torch.Tensor], torch.Tensor],
                  probe_weight: float, latent_weight: float = 1.0) -> torch.Tensor:
    """z (B, R+1, D) targets, a (B, R, 4), xy (B, R+1, 2): mean over the R predicted steps."""
    cur = z[:, 0]
    loss = z.new_zeros(())
    r = a.shape[1]
    for k in range(r):
        cur = step(cur, a[:, k])
        loss = loss + latent_weight * F.mse_loss(cur, z[:, k + 1])
        loss = loss + probe_weight * ((position(cur) - xy[:, k + 1]) / CM).pow(2).sum(dim=1).mean()
    return loss / r


def train(
    data: WMData | str | Path,
    out: str | Path,
    args: TrainArgs | None = None,
    progress: Progress | None = None,
    save_every: int = 250,
    stop_after: int | None = None,
    threads: int | None = 1,
) -> dict[str, Any]:
    """Train a world model on ``data`` and write the ``ddlc.wm/1`` checkpoint ``out``.

    Returns the header.  An existing ``out`` with the same cache key is kept (returned as is);
    an interrupted run resumes from ``out.partial``.  ``stop_after`` (tests): stop after that
    many optimisation steps in total, leaving the partial state behind.
    """
    from ddlc.harness.wm.checkpoint import read_checkpoint
    from ddlc.harness.wm.evaluate import evaluate

    args = args or TrainArgs()
    if args.objective not in OBJECTIVES:
        raise DdlcError(f"unknown objective {args.objective!r}; expected one of {list(OBJECTIVES)}")
    if args.rollout < 1:
        raise DdlcError("rollout must be at least 1 step")
    if threads:
        torch.set_num_threads(int(threads))
    out = Path(out)
    wd = data if isinstance(data, WMData) else load_data(data)
    if wd.arrays.actions.shape[1] < args.rollout:
        raise DdlcError(f"episodes have {wd.arrays.actions.shape[1]} strokes; rollout needs {args.rollout}")
    fp = scene_fingerprint(wd.world, wd.image_size, wd.embodiment)
    key = cache_key(args, wd.hash, fp["id"])
    if out.exists():
        try:
            old, _ = read_checkpoint(out)
        except DdlcError:
            old = {}
        if old.get("cache_key") == key:
            return old
    torch.manual_seed(args.seed)
    nets = nets_from_args(args.to_json())
    partial = _Partial(out, key)
    resume = partial.load()
    start_stage, start_step = "encoder", 0
    if resume is not None:
        try:
            nets.load_state_dict(resume["nets"])
            start_stage, start_step = str(resume["stage"]), int(resume["step"])
        except (RuntimeError, KeyError):
            resume = None  # written by other code: start over
            torch.manual_seed(args.seed)
            nets = nets_from_args(args.to_json())
    train_set, held = wd.split()
    t0 = time.perf_counter()
    c0 = time.process_time()
    done = 0
    timings: dict[str, float] = json.loads(resume["extra"]).get("timings", {}) if resume else {}

    def budget() -> bool:
        return stop_after is not None and done >= stop_after

    # -- 1. encoder ---------------------------------------------------------------------------
    stage_order = list(STAGES)
    first = stage_order.index(start_stage)
    if first == 0:
        ts = time.perf_counter()
        heads = torch.nn.ModuleDict({"xy": torch.nn.Linear(nets.dim, 2),
                                     "sign": torch.nn.Linear(nets.dim, 4)})
        decoder = nets.decoder
        params = list(nets.encoder.parameters())
        params += list(decoder.parameters()) if args.objective == "ae" else list(heads.parameters())
        opt = torch.optim.Adam(params, lr=args.lr)
        if resume is not None and resume["stage"] == "encoder":
            if resume.get("opt"):
                opt.load_state_dict(resume["opt"])
            if args.objective == "sup" and resume.get("heads"):
                heads.load_state_dict(resume["heads"])
        frames = train_set.images.reshape(-1, *train_set.images.shape[-3:])
        xy_f = train_set.xy.reshape(-1, 2)
        sign_f = train_set.sign.reshape(-1)
        weights = _pixel_weights(train_set.images) if args.objective == "ae" else None
        total = args.encoder_steps()
        sched = _cosine(opt, total, start_step)
        for step in range(start_step, total):
            idx = _rng(args.seed, "encoder", step).integers(0, len(frames), args.batch)
            x = torch.from_numpy(frames[idx])
            z = nets.encoder(x)
            if args.objective == "ae":
                target = _to_decoder(images_to_float(x), decoder.size)
                loss = ((decoder(z) - target) ** 2 * weights).mean() * 100.0
            else:
                pxy = heads["xy"](z) * POS_SCALE
                loss = ((pxy - torch.from_numpy(xy_f[idx])) / CM).pow(2).sum(dim=1).mean()
                loss = loss + F.cross_entropy(heads["sign"](z), torch.from_numpy(sign_f[idx]))
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            done += 1
            if progress:
                progress("encoder", step + 1, total, float(loss.detach()))
            if (step + 1) % save_every == 0 or budget():
                partial.save(nets, "encoder", step + 1, opt, heads if args.objective == "sup" else None,
                             {"timings": timings})
            if budget():
                return {}
        timings["encoder"] = timings.get("encoder", 0.0) + time.perf_counter() - ts
        start_step = 0
    # -- frozen latents -----------------------------------------------------------------------
    ts = time.perf_counter()
    nets.encoder.eval()
    raw = encode_all(nets, train_set.images, standardise=False)
    flat = raw.reshape(-1, raw.shape[-1])
    nets.z_mean.copy_(flat.mean(dim=0))
    nets.z_std.copy_(flat.std(dim=0).clamp_min(1e-4))
    zn = (raw - nets.z_mean) / nets.z_std
    timings["encode"] = time.perf_counter() - ts
    xy = torch.from_numpy(train_set.xy)
    acts = torch.from_numpy(train_set.actions)
    sign = torch.from_numpy(train_set.sign)

    def run_stage(stage: str, params: list[torch.nn.Parameter],
                  loss_fn: Callable[[np.random.Generator], torch.Tensor]) -> bool:
        nonlocal start_step, done
        if stage_order.index(stage) < stage_order.index(start_stage):
            return True  # trained before the interruption (its weights came with the partial)
        ts = time.perf_counter()
        total = args.total(stage)
        opt = torch.optim.Adam(params, lr=args.lr)
        s0 = start_step if stage == start_stage else 0
        if resume is not None and resume["stage"] == stage and resume.get("opt") and s0 > 0:
            opt.load_state_dict(resume["opt"])
        sched = _cosine(opt, total, s0)
        for step in range(s0, total):
            loss = loss_fn(_rng(args.seed, stage, step))
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            done += 1
            if progress:
                progress(stage, step + 1, total, float(loss.detach()))
            if (step + 1) % save_every == 0 or budget():
                partial.save(nets, stage, step + 1, opt, None, {"timings": timings})
            if budget():
                return False
        timings[stage] = timings.get(stage, 0.0) + time.perf_counter() - ts
        nxt = stage_order.index(stage) + 1
        if nxt < len(stage_order):
            partial.save(nets, stage_order[nxt], 0, None, None, {"timings": timings})
        return True

    # -- 2. probes ----------------------------------------------------------------------------
    zf = zn.reshape(-1, zn.shape[-1])
    xyf = xy.reshape(-1, 2)
    signf = sign.reshape(-1)

    def probe_loss(rng: np.random.Generator) -> torch.Tensor:
        idx = torch.from_numpy(rng.integers(0, len(zf), 256))
        lxy = ((nets.xy(zf[idx]) - xyf[idx]) / CM).pow(2).sum(dim=1).mean()
        return lxy + F.cross_entropy(nets.sign_probe(zf[idx]), signf[idx])

    probe_params = list(nets.xy_probe.parameters()) + list(nets.sign_probe.parameters())
    if not run_stage("probes", probe_params, probe_loss):
        return {}
    for p in probe_params:
        p.requires_grad_(False)

    # -- 3. latent transition; 4. the wm-state ablation ---------------------------------------
    r = args.rollout
    win = _windows(len(train_set), train_set.actions.shape[1], r)

    def batch_of(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        w = win[rng.integers(0, len(win), args.dyn_batch)]
        steps = w[:, 1:2] + np.arange(r + 1)[None, :]
        return w[:, :1], steps

    def transition_loss(rng: np.random.Generator) -> torch.Tensor:
        e, s = batch_of(rng)
        e_t, s_t = torch.from_numpy(e), torch.from_numpy(s)
        return _rollout_loss(nets.step, zn[e_t, s_t], acts[e_t, s_t[:, :-1]], xy[e_t, s_t], nets.xy,
                             args.probe_weight)

    def state_loss(rng: np.random.Generator) -> torch.Tensor:
        e, s = batch_of(rng)
        e_t, s_t = torch.from_numpy(e), torch.from_numpy(s)
        x = xy[e_t, s_t]
        return _rollout_loss(nets.state_step, x, acts[e_t, s_t[:, :-1]], x, lambda v: v, 1.0, 0.0)

    if not run_stage("transition", list(nets.transition.parameters()), transition_loss):
        return {}
    if not run_stage("state", list(nets.state_mlp.parameters()), state_loss):
        return {}

    # -- held-out metrics and the checkpoint ----------------------------------------------------
    nets.eval()
    for p in nets.parameters():
        p.requires_grad_(False)
    ts = time.perf_counter()
    metrics = evaluate(nets, held, wd.manifest)
    timings["evaluate"] = time.perf_counter() - ts
    timings["total_this_run"] = time.perf_counter() - t0
    timings["cpu_total"] = time.process_time() - c0
    header = {
        "args": args.to_json(),
        "cache_key": key,
        "dataset": {"root": str(wd.root), "manifest_hash": wd.hash, "config": wd.manifest.get("config"),
                    "episodes": len(wd.arrays), "held_out": [int(i) for i in held.index]},
        "fingerprint": fp,
        "metrics": metrics,
        "timings_s": {k: round(v, 1) for k, v in timings.items()},
    }
    save_checkpoint(out, nets, header)
    partial.remove()
    return header


def held_out_arrays(wd: WMData, header: dict[str, Any]) -> Arrays:
    """The episodes to evaluate on: the held-out ones for the training data, else all."""
    if wd.hash == header.get("dataset", {}).get("manifest_hash"):
        return wd.split()[1]
    return wd.arrays
