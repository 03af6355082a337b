"""Where the shipped data lives: grammar, lawsets, interpretations, simulator assets.

In a wheel they sit in ``ddlc/_data/<kind>``; in a source checkout (or an editable install)
they are the top-level folders of the repository.  Every consumer asks here.
"""

from __future__ import annotations

from pathlib import Path

_PKG = Path(__file__).resolve().parent
KINDS = ("grammars", "lawsets", "interpretations", "sim")


def data_dir(kind: str) -> Path:
    """The folder holding shipped data of ``kind`` (one of :data:`KINDS`)."""
    if kind not in KINDS:
        raise ValueError(f"unknown data kind {kind!r}; expected one of {KINDS}")
    for candidate in (_PKG / "_data" / kind, _PKG.parent / kind):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"ddlc data folder {kind!r} not found (broken install?)")


def data_path(kind: str, name: str) -> Path:
    """A shipped file, e.g. ``data_path("lawsets", "paper.ddl")``."""
    return data_dir(kind) / name
