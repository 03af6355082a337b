"""The learned world model as a planner model (``ddlc.harness.plan.models.Model``) and as perception.

* :class:`LatentWorldModel` (``wm``): states are latent rows ``(D,)`` (standardised encoder
  output); ``root`` encodes the observation's frame, ``position`` is the xy probe, ``predict``
  is transition + probe, and ``predict_states`` does a whole round of the RRT -- N different
  states, one stroke each -- in one batched call.  Planning happens in latent space.
* :class:`StateWorldModel` (``wm-state``, the ablation): the xy probe reads the frame once; then
  a learned state MLP rolls the cube centre.  Its error is the dynamics' alone (plus one
  perception reading), which separates perception error from dynamics error.

Both are :class:`ddlc.harness.model.Model` subclasses that declare ``needs_frames``, and
have ``perceive(observation) -> Percept``: the probes applied to the encoding of the current
rendered frame (``observation["image"]``), never the planner's own prediction.  A frame is
encoded once per decision (``root`` and ``perceive`` share it).  ``predict_blocks`` rolls a
whole RRT round (B nodes x K strokes) in one forward pass, computing what depends only on a
node (its xy probe, the node's share of the transition's first layer) once per node, its products
on the faster kernel for the CPU (oneDNN with weights packed once per network, or the reference's
MKL calls; ``ddlc.harness.wm.packed``).

Importing this module imports neither torch nor the simulator (the model registry lists these
classes on every command); building a model does.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ddlc.errors import DdlcError
from ddlc.harness.model import DEFAULT_FRAME_SIZE, Model, ModelContext, Percept, Prediction

if TYPE_CHECKING:
    from ddlc.harness.wm.checkpoint import WMNets

_LOADED: dict[tuple[str, int, str, bool, str], tuple[dict[str, Any], WMNets]] = {}
#: Packed forward passes (``ddlc.harness.wm.packed``), one per loaded network (``None``: the reference).
_PACKED: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()


def _load_cached(path: Path, world: Any, check: bool,
                 embodiment: str = "paddle") -> tuple[dict[str, Any], WMNets]:
    """Checkpoints are read (and fingerprinted) once per process: the loop builds a model per
    episode.  Keyed by the file's path, mtime, the world and the embodiment."""
    import json

    from ddlc.harness.wm.checkpoint import load_checkpoint

    key = (str(Path(path).resolve()), Path(path).stat().st_mtime_ns if Path(path).exists() else 0,
           json.dumps(world.to_json(), sort_keys=True, default=str), check, embodiment)
    if key not in _LOADED:
        _LOADED[key] = load_checkpoint(path, world, check=check, embodiment=embodiment)
    return _LOADED[key]


def _image_of(observation: Any) -> np.ndarray:
    if isinstance(observation, dict):
        if "image" not in observation:
            raise DdlcError("the learned world model perceives rendered frames: the observation has "
                            "no 'image' (run the simulator with rendering on)")
        observation = observation["image"]
    img = np.asarray(observation)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise DdlcError(f"expected an (S,S,3) uint8 frame, got {img.dtype} {img.shape}")
    return img


class _Base(Model):
    """Shared loading, encoding and perception."""

    name: ClassVar[str] = "wm"
    needs_frames: ClassVar[bool] = True  # it perceives (and plans from) rendered frames

    def __init__(self, checkpoint: str | Path | None = None, world: Any = None, check: bool = True,
                 threads: int | None = 1, nets: WMNets | None = None,
                 header: dict[str, Any] | None = None, packed: bool = True,
                 embodiment: str = "paddle") -> None:
        import torch

        from ddlc.harness.sim.scene import resolve_world
        from ddlc.harness.wm.checkpoint import resolve_checkpoint

        if threads:
            torch.set_num_threads(int(threads))
        self.world = resolve_world(world)
        if nets is None:
            self.path = resolve_checkpoint(checkpoint)
            header, nets = _load_cached(self.path, self.world, check, embodiment)
        else:
            self.path = Path(checkpoint) if checkpoint else None
        self.header = header or {}
        self.nets = nets.eval()
        for p in self.nets.parameters():
            p.requires_grad_(False)
        self.image_size = int(self.header.get("fingerprint", {}).get("image_size", DEFAULT_FRAME_SIZE))
        self.half_size = float(self.world.half_size)
        self._frame: tuple[np.ndarray, np.ndarray] | None = None  # (last frame, its latent)
        #: ``predict_blocks`` through the packed head (``ddlc.harness.wm.packed``); False: the
        #: reference ``WMNets.step_blocks`` path
        self.packed = packed
        self._packed: tuple[Any] | None = None  # (this network's packed head or None,) once looked up
        from ddlc.harness.wm.nets import plain_layers

        #: the probes' layers, run without module calls (``nets.run_layers``; None: the modules)
        self._xy_layers = plain_layers(self.nets.xy_probe)
        self._sign_layers = plain_layers(self.nets.sign_probe)

    def _head(self) -> Any:
        """The packed forward pass of these networks (built once per loaded network), or None."""
        if not self.packed:
            return None
        if self._packed is None:
            if self.nets not in _PACKED:
                from ddlc.harness.wm.packed import packed_head

                _PACKED[self.nets] = packed_head(self.nets)
            self._packed = (_PACKED[self.nets],)
        return self._packed[0]

    @classmethod
    def frame_size(cls, world: Any, options: Mapping[str, Any]) -> int:
        """The checkpoint's frame side (its scene fingerprint), read once per process."""
        from ddlc.harness.sim.scene import resolve_world
        from ddlc.harness.wm.checkpoint import resolve_checkpoint

        header, _ = _load_cached(resolve_checkpoint(options.get("wm")), resolve_world(world), True,
                                 str(options.get("embodiment", "paddle")))
        return int(header.get("fingerprint", {}).get("image_size", DEFAULT_FRAME_SIZE))

    @classmethod
    def from_context(cls, ctx: ModelContext) -> _Base:
        """``ctx.options["wm"]``: a checkpoint file or a shipped name (default ``sup``), checked
        against the scene of ``ctx.options["embodiment"]`` (default ``paddle``)."""
        return cls(ctx.options.get("wm"), ctx.world, embodiment=str(ctx.options.get("embodiment", "paddle")))

    @property
    def objective(self) -> str:
        return str(self.header.get("args", {}).get("objective", "?"))

    def encode(self, images: np.ndarray) -> np.ndarray:
        """(S,S,3) or (B,S,S,3) uint8 frames -> (D,) or (B,D) latent rows."""
        import torch

        img = np.asarray(images)
        single = img.ndim == 3
        x = torch.from_numpy(np.ascontiguousarray(img.reshape(-1, *img.shape[-3:])))
        if x.shape[1] != self.image_size:
            raise DdlcError(f"the model was trained on {self.image_size} px frames, got {x.shape[1]} px")
        with torch.inference_mode():
            z = self.nets.encode(x).numpy()
        return z[0] if single else z

    def encode_frame(self, observation: Any) -> np.ndarray:
        """The latent (D,) of the observation's frame; the same frame object is encoded once
        (``root`` and ``perceive`` of one decision share it)."""
        img = _image_of(observation)
        if self._frame is None or self._frame[0] is not img:
            self._frame = (img, self.encode(img))
        return self._frame[1]

    def _xy(self, z: Any) -> Any:
        """``WMNets.xy`` (metres), the probe's layers without module calls: the same bits."""
        from ddlc.harness.wm.nets import POS_SCALE, run_layers

        if self._xy_layers is None:
            return self.nets.xy(z)
        return run_layers(z, self._xy_layers).mul_(POS_SCALE)

    def probe_xy(self, states: np.ndarray) -> np.ndarray:
        import torch

        z = torch.from_numpy(np.asarray(states, dtype=np.float32).reshape(-1, self.nets.dim))
        with torch.inference_mode():
            return self._xy(z).double().numpy()

    def perceive(self, observation: Mapping[str, Any]) -> Percept:
        """The probes on the encoding of the observation's current frame."""
        import torch

        from ddlc.harness.sim.scene import SIGN_COLOURS
        from ddlc.harness.wm.nets import run_layers

        z = torch.from_numpy(self.encode_frame(observation)[None])
        with torch.inference_mode():
            xy = self._xy(z).double().numpy()[0]
            logits = (self.nets.sign_probe(z) if self._sign_layers is None
                      else run_layers(z, self._sign_layers))
            sign = SIGN_COLOURS[int(logits.argmax(dim=1)[0])]
        return Percept(xy=xy, sign=sign)


class LatentWorldModel(_Base):
    """Planning in latent space: transition + xy probe (see the module docstring)."""

    name: ClassVar[str] = "wm"

    def root(self, observation: Any) -> np.ndarray:
        """The latent of the observation's frame; a latent row (D,) is passed through."""
        if not isinstance(observation, dict):
            arr = np.asarray(observation)
            if arr.dtype != np.uint8 and arr.shape == (self.nets.dim,):
                return arr.astype(np.float32).copy()
        return self.encode_frame(observation).copy()

    def position(self, state: np.ndarray) -> np.ndarray:
        return self.probe_xy(state)[0]

    def predict_states(self, states: np.ndarray, strokes: np.ndarray) -> Prediction:
        """Row i of ``strokes`` (N,4) from latent row i of ``states`` (N,D): one batched call."""
        import torch

        z = torch.from_numpy(np.asarray(states, dtype=np.float32).reshape(-1, self.nets.dim))
        a = torch.from_numpy(np.asarray(strokes, dtype=np.float32).reshape(-1, 4))
        if len(z) != len(a):
            raise ValueError(f"{len(z)} states for {len(a)} strokes")
        with torch.inference_mode():
            z1 = self.nets.step(z, a)
            xy = self.nets.xy(z1).double().numpy()
        return Prediction(xy=xy, states=z1.numpy())

    def predict_blocks(self, states: Sequence[Any], strokes: np.ndarray) -> Prediction:
        """A whole RRT round, one forward pass: block ``j`` of ``strokes`` (B,K,4) from latent
        ``states[j]``; the node-only work (xy probe, first-layer share) runs once per node."""
        import torch

        b, k = strokes.shape[:2]
        zs = states if isinstance(states, np.ndarray) else np.stack(states)  # latent rows, float32
        z = torch.from_numpy(zs if zs.dtype == np.float32 else zs.astype(np.float32))
        if z.shape != (b, self.nets.dim):
            raise ValueError(f"{tuple(z.shape)} latents for {b} blocks of strokes (D = {self.nets.dim})")
        a = torch.from_numpy(np.asarray(strokes).astype(np.float32))
        head = self._head()
        with torch.inference_mode():
            if head is not None:
                z1, xy_t = head.step_blocks_xy(z, a)
            else:
                z1 = self.nets.step_blocks(z, a)
                xy_t = self.nets.xy(z1)
            xy = xy_t.numpy().astype(np.float64)
        return Prediction(xy=xy, states=z1.numpy())

    def predict(self, state: np.ndarray, strokes: np.ndarray, traces: bool = False) -> Prediction:
        strokes = np.asarray(strokes, dtype=float).reshape(-1, 4)
        z = np.repeat(np.asarray(state, dtype=np.float32).reshape(1, -1), len(strokes), axis=0)
        pr = self.predict_states(z, strokes)
        return _with_trace(pr, self.position(state), traces)


class StateWorldModel(_Base):
    """The ``wm-state`` ablation: xy read once by the probe, then a learned state MLP."""

    name: ClassVar[str] = "wm-state"

    def root(self, observation: Any) -> np.ndarray:
        """The probe's reading of the observation's frame; an (2,) centre is passed through."""
        if not isinstance(observation, dict):
            arr = np.asarray(observation)
            if arr.dtype != np.uint8 and arr.shape == (2,):
                return arr.astype(float).copy()
        return self.perceive(observation).xy

    def position(self, state: np.ndarray) -> np.ndarray:
        return np.asarray(state, dtype=float).reshape(2)

    def predict_states(self, states: np.ndarray, strokes: np.ndarray) -> Prediction:
        import torch

        xy = torch.from_numpy(np.asarray(states, dtype=np.float32).reshape(-1, 2))
        a = torch.from_numpy(np.asarray(strokes, dtype=np.float32).reshape(-1, 4))
        with torch.inference_mode():
            out = self.nets.state_step(xy, a).double().numpy()
        return Prediction(xy=out, states=out)

    def predict_from(self, xy0: np.ndarray, strokes: np.ndarray) -> np.ndarray:
        """The analytic model's batched form (the state is the centre): row i from ``xy0[i]``."""
        return self.predict_states(xy0, strokes).xy

    def predict_blocks(self, states: Sequence[Any], strokes: np.ndarray) -> Prediction:
        """A whole RRT round in one call: block ``j`` of ``strokes`` (B,K,4) from centre ``states[j]``."""
        b, k = strokes.shape[:2]
        xy0 = np.repeat(np.asarray(states, dtype=float).reshape(b, 2), k, axis=0)
        return Prediction(xy=self.predict_from(xy0, strokes.reshape(-1, 4)))

    def predict(self, state: np.ndarray, strokes: np.ndarray, traces: bool = False) -> Prediction:
        strokes = np.asarray(strokes, dtype=float).reshape(-1, 4)
        xy0 = np.repeat(self.position(state)[None], len(strokes), axis=0)
        pr = self.predict_states(xy0, strokes)
        return _with_trace(Prediction(xy=pr.xy), self.position(state), traces)


def _with_trace(pr: Prediction, c0: np.ndarray, traces: bool, points: int = 8) -> Prediction:
    if not traces:
        return pr
    s = np.linspace(0.0, 1.0, points)[None, :, None]
    trace = c0[None, None, :] + s * (pr.xy - c0)[:, None, :]
    return Prediction(xy=pr.xy, trace=trace, states=pr.states)


def make_model(kind: str = "wm", checkpoint: str | Path | None = None, world: Any = None,
               **kw: Any) -> LatentWorldModel | StateWorldModel:
    """``wm`` or ``wm-state`` from a checkpoint (default: the shipped ``sup`` one)."""
    if kind == "wm":
        return LatentWorldModel(checkpoint, world, **kw)
    if kind == "wm-state":
        return StateWorldModel(checkpoint, world, **kw)
    raise DdlcError(f"unknown learned model {kind!r}; expected 'wm' or 'wm-state'")
