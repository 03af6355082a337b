"""Checkpoint format ``ddlc.wm/1`` and the scene fingerprint.

A checkpoint is one ``torch.save`` file holding a plain dict -- ``format``, ``header`` (a JSON
string) and ``state`` (the state dict of :class:`WMNets`) -- so it loads with
``torch.load(weights_only=True)``: nothing in it is executed.  The header records the training
arguments, the dataset's manifest hash, the torch version, the held-out metrics and the scene
fingerprint: hashes of the scene config (``sim/pusher.toml``) and of the world, plus a reference
frame rendered at a fixed pose.  Loading for a scene whose fingerprint differs is a
:class:`DdlcError`: a change in rendering must not silently stale the model.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from ddlc.errors import DdlcError
from ddlc.harness.wm.nets import MLP, POS_SCALE, Decoder, Encoder, Transition

FORMAT = "ddlc.wm/1"
#: The shipped checkpoints (``sim/wm/<name>.pt``): the two objectives on 1,000 episodes,
#: ``paper-error``, ``sup`` on 25 episodes, whose executed error is the closest to the paper's
#: (docs/world-model.md, "Training data and the grounding gap"), and ``franka``, ``sup`` on
#: Franka Panda frames (``--embodiment franka``; docs/world-model.md, "The Franka Panda").
SHIPPED = ("sup", "ae", "paper-error", "franka")
#: ``sim/franka.toml`` ``[control]`` keys that shape which strokes the planner and the collector try,
#: not the frames or the physics: not in the scene fingerprint (the dataset's hash has the strokes).
STROKE_GEOMETRY = frozenset({"pusher_radius", "clearance", "planner_gap"})
#: A reference frame may differ from the recorded one by this much (mean |diff| of the 16x16
#: block means, 0..255) before it counts as a change of rendering (GL drivers differ by ~0-1).
FRAME_TOLERANCE = 2.0


class WMNets(nn.Module):
    """Every network of one world model, in one state dict."""

    def __init__(self, keypoints: int = 16, features: int = 32, hidden: int = 256) -> None:
        super().__init__()
        self.encoder = Encoder(keypoints, features)
        d = self.encoder.dim
        self.decoder = Decoder(keypoints, features)
        self.xy_probe = MLP(d, 2, hidden=128)
        self.sign_probe = MLP(d, 4, hidden=64)
        self.transition = Transition(d, hidden=hidden, layers=2)
        self.state_mlp = Transition(2, hidden=128, layers=2)
        self.register_buffer("z_mean", torch.zeros(d))
        self.register_buffer("z_std", torch.ones(d))

    @property
    def dim(self) -> int:
        return self.encoder.dim

    def encode(self, images: torch.Tensor) -> torch.Tensor:
        """Images -> standardised latents ``zn``."""
        return (self.encoder(images) - self.z_mean) / self.z_std

    def xy(self, zn: torch.Tensor) -> torch.Tensor:
        """The xy probe (metres)."""
        return self.xy_probe(zn) * POS_SCALE

    def step(self, zn: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return self.transition(zn, actions, self.xy)

    def step_blocks(self, zn: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Block ``j`` of ``actions`` (B,K,4) from row ``j`` of ``zn`` (B,D): (B*K,D) latents."""
        return self.transition.forward_blocks(zn, actions, self.xy)

    def state_step(self, xy: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """The ``wm-state`` ablation: xy (metres) -> xy after the stroke."""
        return self.state_mlp(xy / POS_SCALE, actions, lambda s: s * POS_SCALE) * POS_SCALE


#: Bounds on the network sizes a checkpoint header (or ``wm train``) may ask for: a header is
#: data, and ``keypoints = 1e7`` would allocate gigabytes before any check.
MAX_KEYPOINTS, MAX_FEATURES = 1024, 4096


def nets_from_args(args: dict[str, Any]) -> WMNets:
    """The networks a header's ``args`` describe; a size of the wrong type or out of bounds is a
    :class:`DdlcError` naming it."""
    sizes = {}
    for key, default, top in (("keypoints", 16, MAX_KEYPOINTS), ("features", 32, MAX_FEATURES)):
        v = args.get(key, default) if isinstance(args, dict) else None
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= top:
            raise DdlcError(f"checkpoint args.{key}: expected an integer in 1..{top}, got {v!r}"[:200])
        sizes[key] = v
    return WMNets(**sizes)


# -- fingerprint ----------------------------------------------------------------------------
def _sha(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def _world_key(world: Any) -> dict[str, Any]:
    """What of the world the scene is built from: cell polygons, grid bounds, cube size (not
    its name, path or bindings)."""
    return {"cells": [np.round(np.asarray(c.exterior.coords), 9).ravel().tolist() for c in world.cells],
            "bounds": np.round(np.asarray(world.bounds, dtype=float), 9).tolist(),
            "half_size": round(float(world.half_size), 9),
            "cell_sets": {k: list(v) for k, v in sorted(world.cell_sets.items())}}


def reference_frame(world: Any = None, image_size: int = 64, embodiment: str = "paddle") -> np.ndarray:
    """The frame the fingerprint records: cube at cell 0's centre, paddle home (the arm parked),
    sign yellow."""
    from ddlc.harness.sim import make_env

    env = make_env(embodiment, world=world, render=True, image_size=image_size, max_steps=None)
    try:
        env.reset(options={"cube_xy": env.world.cell_center(0), "sign": "yellow"})
        return env.render().copy()
    finally:
        env.close()


def _blocks(frame: np.ndarray, n: int = 16) -> np.ndarray:
    s = frame.shape[0] // n
    return frame[: n * s, : n * s].reshape(n, s, n, s, 3).mean(axis=(1, 3))


def scene_fingerprint(world: Any = None, image_size: int = 64, embodiment: str = "paddle") -> dict[str, Any]:
    """Hashes of the scene config and the world, and the reference frame (16x16 block means).

    A paddle fingerprint is what it always was (the shipped paddle checkpoints keep matching);
    another embodiment's adds ``embodiment`` and hashes its own config (``sim/franka.toml``) too.
    """
    from ddlc.harness.sim.scene import check_embodiment

    return _fingerprint(_world_arg(world), int(image_size), check_embodiment(embodiment))


def _world_arg(world: Any) -> Any:
    from ddlc.harness.sim.scene import resolve_world

    return resolve_world(world)


_CACHE: dict[str, dict[str, Any]] = {}


def _fingerprint(world: Any, image_size: int, embodiment: str = "paddle") -> dict[str, Any]:
    from ddlc.harness.sim.scene import load_config

    cfg = load_config()
    scene: dict[str, Any] = {k: getattr(cfg, k) for k in ("physics", "paddle", "camera", "sign", "colours",
                                                           "sign_colours")}
    if embodiment != "paddle":
        from ddlc.harness.sim.franka import load_franka_config

        fc = load_franka_config()
        scene["embodiment"] = embodiment
        scene["franka"] = {k: getattr(fc, k) for k in ("base", "look", "cube", "dynamics")}
        scene["franka"]["control"] = {k: v for k, v in fc.control.items() if k not in STROKE_GEOMETRY}
    wkey = _world_key(world)
    key = _sha([scene, wkey, image_size])
    if key not in _CACHE:
        blocks = np.round(_blocks(reference_frame(world, image_size, embodiment)), 1)
        fp = {"scene": _sha(scene), "world": _sha(wkey), "image_size": image_size,
              "frame": _sha(np.round(blocks).astype(int).tolist()), "frame_blocks": blocks.tolist()}
        ident = [fp["scene"], fp["world"], fp["image_size"], fp["frame"]]
        if embodiment != "paddle":
            fp["embodiment"] = embodiment
            ident.append(embodiment)
        fp["id"] = _sha(ident)[:16]
        _CACHE[key] = fp
    return _CACHE[key]


def check_fingerprint(recorded: dict[str, Any], current: dict[str, Any], where: str) -> None:
    """Raise a :class:`DdlcError` naming what changed between the recorded and current scene."""
    changed = []
    was, now = recorded.get("embodiment", "paddle"), current.get("embodiment", "paddle")
    if was != now:
        hint = " -- the shipped franka model is --wm franka" if now == "franka" else ""
        changed.append(f"the embodiment (trained on {was} frames, now {now}{hint})")
    if recorded.get("image_size") != current["image_size"]:
        changed.append(f"image size {recorded.get('image_size')} px (now {current['image_size']})")
    if recorded.get("scene") != current["scene"] and was == now:
        files = "sim/pusher.toml" + (", sim/franka.toml" if now != "paddle" else "")
        changed.append(f"the scene config ({files})")
    if recorded.get("world") != current["world"]:
        changed.append("the world (grid, cells, cube size)")
    if not changed:
        try:
            old = np.asarray(recorded.get("frame_blocks"), dtype=float)
        except (TypeError, ValueError):  # a header field of the wrong shape or type
            raise DdlcError("broken scene fingerprint (frame_blocks is not a grid of numbers)",
                            where=where) from None
        new = np.asarray(current["frame_blocks"])
        diff = float(np.abs(old - new).mean()) if old.shape == new.shape else float("inf")
        if diff > FRAME_TOLERANCE:
            changed.append(f"the rendering (reference frame differs by {diff:.1f}/255 on average)")
    if changed:
        raise DdlcError(
            "scene fingerprint mismatch: the model was trained for another scene; changed: "
            + "; ".join(changed) + ". Retrain it (`ddlc wm train --data DIR --out FILE`) on data "
            "collected from this scene", where=where)


# -- save / load ----------------------------------------------------------------------------
def torch_save(obj: Any, path: Path) -> None:
    """``torch.save``, whose write failures (a full disk: torch's C++ writer raises
    RuntimeError) are an ``OSError``, as :func:`ddlc.files.atomic_path` expects of a write."""
    try:
        torch.save(obj, path)
    except RuntimeError as e:
        raise OSError(5, f"torch could not write the file: {str(e)[:120]}") from None


def save_checkpoint(path: str | Path, nets: WMNets, header: dict[str, Any]) -> Path:
    """Write ``ddlc.wm/1`` atomically (:func:`ddlc.files.atomic_path`: temporary, fsync, rename)."""
    from ddlc.files import atomic_path

    path = Path(path)
    header = {"format": FORMAT, "torch": torch.__version__, **header}
    state = {k: v.detach().clone().contiguous() for k, v in nets.state_dict().items()}
    with atomic_path(path) as tmp:
        torch_save({"format": FORMAT, "header": json.dumps(header, sort_keys=True), "state": state}, tmp)
    return path


def read_checkpoint(path: str | Path) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    """(header, state dict) of a ``ddlc.wm/1`` file; clean errors for anything else."""
    path = Path(path)
    if not path.is_file():
        raise DdlcError(f"no world-model checkpoint {path}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 -- torch raises many kinds for a bad file
        why = f"{type(e).__name__}: {str(e)[:120]}"
        raise DdlcError(f"not a ddlc.wm/1 checkpoint ({why})", where=str(path)) from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        fmt = blob.get("format") if isinstance(blob, dict) else type(blob).__name__
        raise DdlcError(f"expected format {FORMAT!r}, got {fmt!r}", where=str(path))
    try:
        header = json.loads(blob["header"])
        state = blob["state"]
    except (KeyError, TypeError, json.JSONDecodeError) as e:
        raise DdlcError(f"broken {FORMAT} header ({e})", where=str(path)) from None
    if not isinstance(header, dict):
        raise DdlcError(f"broken {FORMAT} header (a JSON {type(header).__name__}, not an object)",
                        where=str(path))
    return header, state


def load_checkpoint(path: str | Path, world: Any = None, check: bool = True,
                    embodiment: str = "paddle") -> tuple[dict[str, Any], WMNets]:
    """(header, networks in eval mode); with ``check`` the scene fingerprint must match the scene
    of ``world`` with ``embodiment``."""
    header, state = read_checkpoint(path)
    nets = nets_from_args(header.get("args", {}))
    try:
        nets.load_state_dict(state)
    except RuntimeError as e:
        raise DdlcError(f"checkpoint does not match the networks ({str(e)[:200]})", where=str(path)) from None
    nets.eval()
    if check:
        fp = header.get("fingerprint", {})
        size = fp.get("image_size", 64) if isinstance(fp, dict) else None
        if isinstance(size, bool) or not isinstance(size, int) or not 16 <= size <= 1024:
            raise DdlcError(f"broken scene fingerprint (image_size {size!r}: expected 16..1024 px)"[:200],
                            where=str(path))
        check_fingerprint(fp, scene_fingerprint(world, size, embodiment), str(path))
    return header, nets


@cache
def shipped_path(objective: str = "sup") -> Path:
    """The shipped checkpoint of ``objective`` (``sim/wm/<objective>.pt``)."""
    from ddlc.resources import data_path

    if objective not in SHIPPED:
        raise DdlcError(f"no shipped world model {objective!r}; expected one of {list(SHIPPED)}")
    return data_path("sim", f"wm/{objective}.pt")


def resolve_checkpoint(spec: str | Path | None) -> Path:
    """A checkpoint path, or the name of a shipped one (:data:`SHIPPED`; default ``sup``)."""
    if spec is None:
        return shipped_path("sup")
    if str(spec) in SHIPPED and not Path(spec).exists():
        return shipped_path(str(spec))
    return Path(spec)


@torch.no_grad()
def encode_all(nets: WMNets, images: np.ndarray, batch: int = 512, standardise: bool = True) -> torch.Tensor:
    """(E, T+1, S, S, 3) uint8 -> (E, T+1, D) latents (standardised with the nets' statistics)."""
    flat = images.reshape(-1, *images.shape[-3:])
    out = []
    for i in range(0, len(flat), batch):
        x = torch.from_numpy(np.ascontiguousarray(flat[i : i + batch]))
        out.append(nets.encode(x) if standardise else nets.encoder(x))
    return torch.cat(out).reshape(*images.shape[:2], -1)
