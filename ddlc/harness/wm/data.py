"""A ``ddlc.sim.dataset/1`` folder as arrays for training and evaluation."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.errors import DdlcError

DATASET_FORMAT = "ddlc.sim.dataset/1"
#: Share of episodes (the last ones by index) held out from training.
HELD_OUT = 0.1


def manifest_hash(manifest: dict[str, Any]) -> str:
    """sha256 of what determines the data: the config and the episode list (not timestamps)."""
    eps = sorted((int(e["index"]), str(e["file"]), int(e.get("bytes", 0))) for e in manifest["episodes"])
    blob = json.dumps({"format": manifest.get("format"), "config": manifest.get("config"), "episodes": eps},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


@dataclass
class Arrays:
    """Episodes stacked: E episodes of T strokes (T+1 frames)."""

    images: np.ndarray  # (E, T+1, S, S, 3) uint8
    actions: np.ndarray  # (E, T, 4) float32
    xy: np.ndarray  # (E, T+1, 2) float32
    sign: np.ndarray  # (E, T+1) int64
    index: np.ndarray  # (E,) episode indices

    def __len__(self) -> int:
        return len(self.index)

    def subset(self, mask: np.ndarray) -> Arrays:
        return Arrays(self.images[mask], self.actions[mask], self.xy[mask], self.sign[mask], self.index[mask])


@dataclass
class WMData:
    """A dataset folder read for the world model: its manifest, hash and arrays."""

    root: Path
    manifest: dict[str, Any]
    hash: str
    arrays: Arrays

    @property
    def image_size(self) -> int:
        return int(self.arrays.images.shape[2])

    @property
    def world(self) -> str | None:
        return self.manifest.get("config", {}).get("world")

    @property
    def embodiment(self) -> str:
        """What made the strokes (a paddle manifest has no ``config.embodiment``)."""
        return str(self.manifest.get("config", {}).get("embodiment", "paddle"))

    def split(self, held_out: float = HELD_OUT) -> tuple[Arrays, Arrays]:
        """(train, held-out): the last ``held_out`` share of episodes by index is held out."""
        n = len(self.arrays)
        k = max(1, int(round(n * held_out))) if n > 1 else 0
        order = np.argsort(self.arrays.index)
        held = np.zeros(n, dtype=bool)
        held[order[n - k :]] = True
        return self.arrays.subset(~held), self.arrays.subset(held)


def load_data(root: str | Path) -> WMData:
    """Read every episode of a dataset folder (``ddlc sim collect``); clean errors otherwise."""
    from ddlc.harness.sim.collect import load_dataset, read_manifest

    root = Path(root)
    if not (root / "manifest.json").exists():
        raise DdlcError(f"{root} is not a dataset folder (no manifest.json); collect one with "
                        "`ddlc sim collect --episodes N --out DIR`")
    m = read_manifest(root)
    if m.get("format") != DATASET_FORMAT:
        raise DdlcError(f"expected format {DATASET_FORMAT!r}, got {m.get('format')!r}",
                        where=str(root / "manifest.json"))
    ds = load_dataset(root)
    eps = list(ds)
    if not eps:
        raise DdlcError(f"{root} holds no episodes", where=str(root / "manifest.json"))
    if eps[0].images.size == 0:
        raise DdlcError(f"{root} was collected without images; the world model needs frames")
    lengths = {len(e.actions) for e in eps}
    if len(lengths) != 1:
        raise DdlcError(f"{root}: episodes of different lengths {sorted(lengths)}")
    arrays = Arrays(
        images=np.stack([e.images for e in eps]),
        actions=np.stack([e.actions for e in eps]).astype(np.float32),
        xy=np.stack([e.cube_xy for e in eps]).astype(np.float32),
        sign=np.stack([e.sign for e in eps]).astype(np.int64),
        index=np.array([e.index for e in eps]),
    )
    return WMData(root=root, manifest=m, hash=manifest_hash(m), arrays=arrays)
