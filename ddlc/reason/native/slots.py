"""Slots and the array helpers the native engine's modules share.

A literal id is ``2 * atom + negated``; slot ``lit * L + layer`` holds one proof tag family of
one literal, with ``L = 7`` layers under ambiguity propagation and 4 otherwise.
"""

from __future__ import annotations

from array import array

import numpy as np

# layers (slot = lit * L + layer): Δ, ∂, ∂O, ∂P, and the support tags ∫, ∫O, ∫P
D, DF, OB, PE, SD, SO, SP = range(7)


def arr(x: np.ndarray) -> array:
    """A numpy integer vector as ``array('i')`` (fast to index from Python)."""
    return array("i", np.ascontiguousarray(x, dtype=np.int32).tobytes())


def group(keys: np.ndarray, vals: np.ndarray, n: int) -> tuple[array, array]:
    """CSR (offsets, data) of ``vals`` grouped by ``keys`` in ``0..n-1``, order kept per key."""
    keys = np.asarray(keys, dtype=np.int64)
    vals = np.asarray(vals, dtype=np.int32)
    order = np.argsort(keys, kind="stable")
    off = array("i", [0]) * (n + 1)
    if len(keys):
        np.cumsum(np.bincount(keys, minlength=n), out=i32(off)[1:], dtype=np.int32)
    return off, arr(vals[order])


def np64(a: array) -> np.ndarray:
    """An ``array('i')`` as an int64 numpy vector (a copy)."""
    return np.frombuffer(a, dtype=np.int32).astype(np.int64) if len(a) else np.zeros(0, np.int64)


def u8(b: bytearray) -> np.ndarray:
    """A byte array as a numpy view (no copy)."""
    return np.frombuffer(b, dtype=np.uint8)


def i32(a: array) -> np.ndarray:
    """An ``array('i')`` as a numpy view (no copy)."""
    return np.frombuffer(a, dtype=np.int32)
