"""The learned world model: an image encoder, probes and a latent transition (torch, CPU).

See ``docs/world-model.md``.  Importing this package imports torch (the ``sim`` extra).
"""

from __future__ import annotations

from typing import Any

_LAZY = {
    "LatentWorldModel": "ddlc.harness.wm.model",
    "StateWorldModel": "ddlc.harness.wm.model",
    "Percept": "ddlc.harness.wm.model",
    "make_model": "ddlc.harness.wm.model",
    "TrainArgs": "ddlc.harness.wm.train",
    "train": "ddlc.harness.wm.train",
    "evaluate": "ddlc.harness.wm.evaluate",
    "load_checkpoint": "ddlc.harness.wm.checkpoint",
    "save_checkpoint": "ddlc.harness.wm.checkpoint",
    "scene_fingerprint": "ddlc.harness.wm.checkpoint",
    "load_data": "ddlc.harness.wm.data",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ddlc.harness.wm' has no attribute {name!r}")


__all__ = sorted(_LAZY)
