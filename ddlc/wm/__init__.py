"""The learned world model: an image encoder, probes and a latent transition (torch, CPU).

See ``docs/world-model.md``.  Importing this package imports torch (the ``sim`` extra).
"""

from __future__ import annotations

from typing import Any

_LAZY = {
    "LatentWorldModel": "ddlc.wm.model",
    "StateWorldModel": "ddlc.wm.model",
    "Percept": "ddlc.wm.model",
    "make_model": "ddlc.wm.model",
    "TrainArgs": "ddlc.wm.train",
    "train": "ddlc.wm.train",
    "evaluate": "ddlc.wm.evaluate",
    "load_checkpoint": "ddlc.wm.checkpoint",
    "save_checkpoint": "ddlc.wm.checkpoint",
    "scene_fingerprint": "ddlc.wm.checkpoint",
    "load_data": "ddlc.wm.data",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ddlc.wm' has no attribute {name!r}")


__all__ = sorted(_LAZY)
