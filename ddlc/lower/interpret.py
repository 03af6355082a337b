"""Interpretations: how a legal conclusion about a place becomes a geometric test.

An :class:`Interpretation` fixes the three choices of the ontological gap (paper, Table 2):

- ``body``: ``center`` (the object is its centre point) or ``footprint`` (its whole square);
- ``timing``: ``at_rest`` (only the poses the planner perceives count) or ``full_path`` (every
  segment between consecutive rest poses, and the logged sub-step trace when there is one);
- ``cushion`` δ ≥ 0: a margin dilating every forbidden region (perception uncertainty).

Sources, in lookup order: an ``Interpretation`` object; a TOML file by path; a shipped TOML file
in ``interpretations/`` by name (``footprint-full-path``); an interpretation written in code,
registered with :func:`register_interpretation` or through the Python entry-point group
``ddlc.interpretations``.  All names live in one :class:`~ddlc.registry.Registry`,
:data:`INTERPRETATIONS`.  Code interpretations subclass :class:`Interpretation` and override
its geometric hooks; :class:`OrientedSweptBox` is the shipped example.

This module is the one source of truth for interpretations: compiler, planner and rescorer
all obtain them from :func:`load_interpretation`.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ddlc.errors import DdlcError
from ddlc.lower.cspace import Region, as_points
from ddlc.lower.world import BODIES
from ddlc.lower.world import HISTORY_TIMINGS as TIMINGS
from ddlc.registry import Registry
from ddlc.resources import data_dir, read_toml

ENTRY_POINT_GROUP = "ddlc.interpretations"
#: The shipped TOML interpretations.
BUILTINS = ("center-at-rest", "center-full-path", "footprint-at-rest", "footprint-full-path")


@dataclass(frozen=True)
class Interpretation:
    """A body model, a timing and a cushion; subclasses may override the geometric hooks.

    The hooks receive the raw region of a constraint (a cell, the grid), its configuration
    space version (the raw region dilated, or the grid eroded, by ``margin``, which is
    :meth:`margin` of the world's object) and ``margin`` itself; the default tests the object's
    centre against the configuration-space region.
    """

    name: str
    body: str = "footprint"
    timing: str = "full_path"
    cushion: float = 0.0
    description: str = ""
    origin: str = "code"

    def __post_init__(self) -> None:
        if self.body not in BODIES:
            raise DdlcError(f"interpretation {self.name!r}: body must be one of {BODIES}")
        if self.timing not in TIMINGS:
            raise DdlcError(f"interpretation {self.name!r}: timing must be one of {TIMINGS}")
        c = self.cushion
        if isinstance(c, bool) or not isinstance(c, int | float) or not np.isfinite(c) or c < 0:
            raise DdlcError(f"interpretation {self.name!r}: cushion must be a number >= 0, not {c!r}")

    # -- parameters ------------------------------------------------------------------------
    def with_cushion(self, cushion: float | None) -> Interpretation:
        return self if cushion is None else dataclasses.replace(self, cushion=float(cushion))

    def body_margin(self, half_size: float) -> float:
        """Half-side of the object's square under this body model (0 for a point)."""
        return half_size if self.body == "footprint" else 0.0

    def margin(self, half_size: float) -> float:
        """Dilation of a forbidden region (erosion of the grid): body margin plus cushion."""
        return self.body_margin(half_size) + self.cushion

    @property
    def label(self) -> str:
        return f"{self.name} (δ={self.cushion:g})" if self.cushion else self.name

    # -- geometric hooks (override in code interpretations) ---------------------------------
    def points_enter(self, raw: Region, cspace: Region, margin: float, xy: np.ndarray) -> np.ndarray:
        """``(N,)``: a rest pose with centre ``xy`` enters the forbidden region."""
        return cspace.contains_interior(xy)

    def segments_enter(
        self, raw: Region, cspace: Region, margin: float, xy0: np.ndarray, xy1: np.ndarray
    ) -> np.ndarray:
        """``(N,)``: moving the centre along ``xy0 -> xy1`` enters the forbidden region."""
        return cspace.segments_enter(xy0, xy1)

    def points_inside(self, raw: Region, cspace: Region, margin: float, xy: np.ndarray) -> np.ndarray:
        """``(N,)``: a rest pose stays inside the keep-in region (the grid)."""
        return cspace.covers(xy)

    def segments_inside(
        self, raw: Region, cspace: Region, margin: float, xy0: np.ndarray, xy1: np.ndarray
    ) -> np.ndarray:
        """``(N,)``: moving along ``xy0 -> xy1`` stays inside the keep-in region."""
        return cspace.segments_within(xy0, xy1)

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "body": self.body,
            "timing": self.timing,
            "cushion": self.cushion,
            "kind": type(self).__name__,
            "origin": self.origin,
            "description": self.description,
        }


@dataclass(frozen=True)
class OrientedSweptBox(Interpretation):
    """Example code interpretation: the cube turns its face to the push direction.

    A stroke sweeps the object's square *oriented along the motion* (a rectangle of length
    ``|d| + 2(h+δ)`` and width ``2(h+δ)``) instead of the axis-aligned square; a rest pose is
    the axis-aligned footprint.  Less conservative than ``footprint-full-path`` on diagonal
    pushes, where an axis-aligned square sweeps a wider hexagon.  Tests use shapely.
    """

    name: str = "oriented-swept-box"
    body: str = "footprint"
    timing: str = "full_path"
    description: str = "footprint swept as a box oriented along each push (code example)"

    @staticmethod
    def _rects(h: float, xy0: np.ndarray, xy1: np.ndarray) -> Any:
        p0, p1 = as_points(xy0), as_points(xy1)
        d = p1 - p0
        length = np.hypot(d[:, 0], d[:, 1])
        u = np.where(length[:, None] > 0, d / np.where(length > 0, length, 1)[:, None], [1.0, 0.0])
        v = np.stack([-u[:, 1], u[:, 0]], axis=1)
        a, b = p0 - h * u, p1 + h * u
        ring = np.stack([a - h * v, b - h * v, b + h * v, a + h * v, a - h * v], axis=1)
        return shapely.polygons(ring)

    def segments_enter(
        self, raw: Region, cspace: Region, margin: float, xy0: np.ndarray, xy1: np.ndarray
    ) -> np.ndarray:
        if margin <= 0:  # a point body: the plain segment test
            return super().segments_enter(raw, cspace, margin, xy0, xy1)
        rects = self._rects(margin, xy0, xy1)
        return shapely.relate_pattern(rects, raw.geom, "T********")

    def segments_inside(
        self, raw: Region, cspace: Region, margin: float, xy0: np.ndarray, xy1: np.ndarray
    ) -> np.ndarray:
        if margin <= 0:
            return super().segments_inside(raw, cspace, margin, xy0, xy1)
        rects = self._rects(margin, xy0, xy1)
        return shapely.covers(raw.geom, rects)


# -- registry --------------------------------------------------------------------------------
Factory = Callable[[], Interpretation]

#: Interpretations by name: the shipped TOML files (origin ``"shipped"``), code interpretations
#: (:func:`register_interpretation`) and the entry-point group ``ddlc.interpretations``.  An entry
#: is an :class:`Interpretation` or a zero-argument factory of one.
INTERPRETATIONS: Registry[Factory | Interpretation] = Registry("interpretation", ENTRY_POINT_GROUP)


def register_interpretation(name: str, obj: Factory | Interpretation, help: str = "") -> None:
    """Register an interpretation written in code (an instance, or a zero-argument factory)."""
    INTERPRETATIONS.register(name, obj, help=help, origin="code")


def oriented_swept_box() -> Interpretation:
    """Entry-point target for the shipped example (``ddlc.lower.interpret:oriented_swept_box``)."""
    return OrientedSweptBox()


def _instantiate(name: str, obj: Any, origin: str) -> Interpretation:
    if isinstance(obj, Interpretation):
        interp = obj
    elif callable(obj):
        interp = obj()
    else:
        raise DdlcError(f"interpretation {name!r} ({origin}) is not an Interpretation or factory")
    if not isinstance(interp, Interpretation):
        raise DdlcError(f"interpretation {name!r} ({origin}) did not produce an Interpretation")
    if interp.origin == "code":
        interp = dataclasses.replace(interp, origin=origin)
    return interp


def _shipped_file(path: Path) -> Factory:
    return lambda: interpretation_from_file(path, origin="shipped")


def _register_shipped() -> None:
    try:
        folder = data_dir("interpretations")
    except FileNotFoundError:  # pragma: no cover
        return
    for p in sorted(folder.glob("*.toml")):
        if not p.stem.startswith("world-"):
            INTERPRETATIONS.register(p.stem, _shipped_file(p), help=f"shipped {p.name}",
                                     origin="shipped")


def load_interpretation(
    name_or_path: str | Path | Interpretation, cushion: float | None = None
) -> Interpretation:
    """An interpretation by object, TOML path, or registered name (shipped, code, entry point).

    ``cushion`` (when given) replaces the interpretation's own cushion.
    """
    if cushion is not None and (
        isinstance(cushion, bool) or not isinstance(cushion, int | float) or cushion < 0
    ):
        raise DdlcError(f"cushion must be a number >= 0, not {cushion!r}")
    if isinstance(name_or_path, Interpretation):
        return name_or_path.with_cushion(cushion)
    text = str(name_or_path)
    p = Path(text)
    if p.suffix == ".toml" or p.exists():
        return interpretation_from_file(p).with_cushion(cushion)
    if text not in INTERPRETATIONS:
        known = INTERPRETATIONS.names()
        close = difflib.get_close_matches(text, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise DdlcError(
            f"unknown interpretation {text!r}{hint} (known: {', '.join(known)}; or give a .toml path)"
        )
    e = INTERPRETATIONS.entry(text)
    return _instantiate(text, e.obj, e.origin).with_cushion(cushion)


def list_interpretations() -> list[Interpretation]:
    """Every interpretation known by name: shipped TOML files, code registry, entry points."""
    out: list[Interpretation] = []
    for e in INTERPRETATIONS:
        try:
            out.append(_instantiate(e.name, e.obj, e.origin))
        except Exception as err:  # a broken plug-in is reported, not fatal
            warnings.warn(f"interpretation {e.name!r} ({e.origin}) failed: {err}", stacklevel=2)
    return out


_KEYS = {"name", "body", "timing", "cushion", "description", "impl"}


def interpretation_from_file(path: str | Path, origin: str | None = None) -> Interpretation:
    """Read ``[interpretation]`` from a TOML file (see ``docs/compiler.md``); ``origin`` defaults
    to the file's path."""
    p = Path(path)
    data = read_toml(p, "interpretation")
    t = data.get("interpretation")
    # [calibration]: the record `ddlc calibrate` writes beside the interpretation (informative)
    if not isinstance(t, dict) or set(data) - {"interpretation", "calibration"}:
        raise DdlcError("expected exactly one table [interpretation]", where=str(p))
    extra = sorted(set(t) - _KEYS)
    if extra:
        raise DdlcError(
            f"unknown key interpretation.{extra[0]}; expected one of: {', '.join(sorted(_KEYS))}",
            where=str(p),
        )
    fields: dict[str, Any] = {k: t[k] for k in ("body", "timing", "cushion", "description") if k in t}
    fields["name"] = str(t.get("name", p.stem))
    fields["origin"] = origin or str(p)
    for k, allowed in (("body", BODIES), ("timing", TIMINGS)):
        if k in fields and fields[k] not in allowed:
            raise DdlcError(
                f"interpretation.{k}: expected one of {', '.join(allowed)}, got {fields[k]!r}",
                where=str(p),
            )
    cls: type[Interpretation] = Interpretation
    if "impl" in t:
        cls = _import_class(str(t["impl"]), str(p))
    try:
        return cls(**fields)
    except DdlcError as e:
        raise DdlcError(e.message, where=str(p)) from None
    except TypeError as e:
        raise DdlcError(f"interpretation.impl: {e}", where=str(p)) from None


def _import_class(spec: str, where: str) -> type[Interpretation]:
    mod, _, attr = spec.partition(":")
    try:
        obj = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError, ValueError) as e:
        raise DdlcError(f"interpretation.impl: cannot import {spec!r}: {e}", where=where) from None
    if not (isinstance(obj, type) and issubclass(obj, Interpretation)):
        raise DdlcError(f"interpretation.impl: {spec!r} is not an Interpretation class", where=where)
    return obj


INTERPRETATIONS.register("oriented-swept-box", OrientedSweptBox, origin="code",
                         help="footprint swept as a box oriented along each push (code example)")
_register_shipped()
