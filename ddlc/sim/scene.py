"""The pusher scene: MJCF generated from the World (grid geometry) and ``sim/pusher.toml``.

The grid is never hard-coded here: every tile, the cube size and the cube's travel range are read
from :class:`ddlc.world.World`, the same binding the compiler and the rescorer read, and poured
into the template ``sim/pusher.xml``.  Physics and looks (timestep, damping, paddle, camera, sign,
colours) come from ``sim/pusher.toml``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from string import Template
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.resources import data_path

#: The rule sign's colours, in the order of their integer codes (datasets store the code).
SIGN_COLOURS: tuple[str, ...] = ("white", "yellow", "green", "red")


@dataclass(frozen=True)
class SceneConfig:
    """Everything about the scene that is not grid geometry (``sim/pusher.toml``)."""

    physics: dict[str, Any]
    paddle: dict[str, Any]
    camera: dict[str, Any]
    sign: dict[str, Any]
    colours: dict[str, list[float]]
    sign_colours: dict[str, list[float]]
    path: Path

    @property
    def timestep(self) -> float:
        return float(self.physics["timestep"])

    def sign_rgb(self, colour: str) -> np.ndarray:
        """The unlit RGB (0..1) the sign shows for ``colour``."""
        return np.asarray(self.sign_colours[colour], dtype=float)


def load_config(path: str | Path | None = None) -> SceneConfig:
    """Read the scene parameters (default: the shipped ``sim/pusher.toml``)."""
    p = Path(path) if path is not None else data_path("sim", "pusher.toml")
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise DdlcError(f"scene parameters not found: {p}") from e
    except tomllib.TOMLDecodeError as e:
        raise DdlcError(f"invalid TOML: {e}", where=str(p)) from e
    needed = ("physics", "paddle", "camera", "sign", "colours", "sign_colours")
    missing = [k for k in needed if k not in raw]
    if missing:
        raise DdlcError(f"missing table(s) {missing}; expected {list(needed)}", where=str(p))
    if set(raw["sign_colours"]) != set(SIGN_COLOURS):
        raise DdlcError(f"[sign_colours] must define exactly {list(SIGN_COLOURS)}", where=str(p))
    return SceneConfig(**{k: raw[k] for k in needed}, path=p)


def resolve_world(world: Any = None) -> Any:
    """``world`` itself; a world file or shipped name (``str``/``Path``); or, for ``None``, the
    default world binding (the paper's 3x3 grid)."""
    if world is not None and not isinstance(world, str | Path):
        return world
    from ddlc.world import load_world

    return load_world(world)


def rect_of(geometry: Any) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` of a shapely geometry, a bounds tuple or an (N,2) array."""
    b = getattr(geometry, "bounds", None)
    if b is not None and not callable(b):
        return tuple(float(v) for v in b)  # type: ignore[return-value]
    a = np.asarray(geometry, dtype=float)
    if a.shape == (4,):
        return tuple(float(v) for v in a)  # type: ignore[return-value]
    a = a.reshape(-1, 2)
    return (a[:, 0].min(), a[:, 1].min(), a[:, 0].max(), a[:, 1].max())


def _v(x: Any) -> str:
    return " ".join(f"{float(t):.6g}" for t in np.ravel(x))


def _look_at(pos: np.ndarray, target: np.ndarray) -> str:
    """MJCF ``xyaxes`` of a camera at ``pos`` looking at ``target`` with +z up."""
    fwd = target - pos
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return _v(np.concatenate([right, up]))


def _tiles(world: Any, cfg: SceneConfig) -> str:
    """One thin visual box per cell, plus a marker on every restricted cell."""
    col = cfg.colours
    yellow = {int(k) for k in getattr(world, "yellow_cells", ())}
    restricted = {int(k) for k in getattr(world, "restricted_cells", ())}
    n = int(getattr(world, "n_cells", 0) or int(world.rows) * int(world.cols))
    cols = int(getattr(world, "cols", None) or n)
    lines = []
    for k in range(n):
        poly = world.cell_polygon(k)
        x0, y0, x1, y1 = rect_of(poly)
        if hasattr(poly, "area") and abs(poly.area - (x1 - x0) * (y1 - y0)) > 1e-9:
            raise DdlcError(
                f"the simulator draws axis-aligned box cells only; cell {k} of world "
                f"{getattr(world, 'name', '?')!r} is not a box"
            )
        gap = 0.02 * min(x1 - x0, y1 - y0)  # leaves dark grid lines between the tiles
        r, c = divmod(k, cols)
        if k in restricted:
            rgba = col["restricted_cell"]
        elif k in yellow:
            rgba = col["yellow_cell"]
        else:
            rgba = col["cell_a"] if (r + c) % 2 == 0 else col["cell_b"]
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        size = [(x1 - x0) / 2 - gap, (y1 - y0) / 2 - gap, 0.0005]
        lines.append(
            f'    <geom name="cell{k}" type="box" pos="{_v([cx, cy, 0.0005])}" '
            f'size="{_v(size)}" rgba="{_v(rgba)}"/>'
        )
        if k in restricted:  # a cross on the restricted (centre) cell
            arm = 0.35 * min(x1 - x0, y1 - y0)
            for ang in (math.pi / 4, -math.pi / 4):
                lines.append(
                    f'    <geom name="cell{k}_mark{"ab"[ang < 0]}" type="box" '
                    f'pos="{_v([cx, cy, 0.0011])}" euler="0 0 {ang:.6g}" '
                    f'size="{_v([arm, 0.006, 0.0002])}" rgba="{_v(col["centre_mark"])}"/>'
                )
    return "\n".join(lines)


def build_mjcf(world: Any = None, config: SceneConfig | None = None, image_size: int = 224) -> str:
    """The scene's MJCF text for ``world`` (see module docstring)."""
    world = resolve_world(world)
    cfg = config or load_config()
    ph, pd, cam, sg, col = cfg.physics, cfg.paddle, cfg.camera, cfg.sign, cfg.colours
    half = float(world.half_size)
    gx0, gy0, gx1, gy1 = rect_of(world.grid_polygon)
    m = float(ph["table_margin"])
    tx0, ty0, tx1, ty1 = gx0 - m, gy0 - m, gx1 + m, gy1 + m
    # The cube body sits at the origin: its slide joints measure absolute x, y.
    range_x = [tx0 + half, tx1 - half]
    range_y = [ty0 + half, ty1 - half]
    sx, sy = sg["pos"]
    w, h = sg["size"]
    tilt = math.radians(float(sg["tilt"]))
    board_z = float(sg["height"])
    cam_pos = np.asarray(cam["pos"], dtype=float)
    r = float(pd["radius"])
    values = {
        "timestep": ph["timestep"],
        "offwidth": max(640, int(image_size)),
        "offheight": max(480, int(image_size)),
        "cam_pos": _v(cam_pos),
        "cam_xyaxes": _look_at(cam_pos, np.asarray(cam["lookat"], dtype=float)),
        "cam_fovy": cam["fovy"],
        "table_pos": _v([(tx0 + tx1) / 2, (ty0 + ty1) / 2, -0.01]),
        "table_size": _v([(tx1 - tx0) / 2, (ty1 - ty0) / 2, 0.01]),
        "table_rgba": _v(col["table"]),
        "tiles": _tiles(world, cfg),
        "cube_pos": _v([0.0, 0.0, half]),
        "cube_size": _v([half, half, half]),
        "cube_mass": ph["cube_mass"],
        "cube_damping": ph["cube_damping"],
        "cube_frictionloss": ph["cube_frictionloss"],
        "cube_rgba": _v(col["cube"]),
        "range_x": _v(range_x),
        "range_y": _v(range_y),
        "paddle_mass": pd["mass"],
        "paddle_length": pd["length"],
        "paddle_radius": r,
        "arm_top": float(pd["length"]) + 0.15,
        "paddle_rgba": _v(col["paddle"]),
        "post_fromto": _v([sx, sy + 0.01, 0.0, sx, sy + 0.01, board_z]),
        "post_rgba": _v(col["post"]),
        "sign_pos": _v([sx, sy, board_z]),
        "sign_euler": _v([math.pi / 2 - tilt, 0.0, 0.0]),
        "sign_size": _v([w, h, 0.003]),
        "sign_rgba": _v(list(cfg.sign_rgb("white")) + [1.0]),
        "friction": ph["contact_friction"],
        "solref": _v(ph["contact_solref"]),
    }
    template = Template(data_path("sim", "pusher.xml").read_text(encoding="utf-8"))
    return template.substitute(values)


def build_model(world: Any = None, config: SceneConfig | None = None, image_size: int = 224):
    """Compile the scene into a ``mujoco.MjModel``."""
    import mujoco

    xml = build_mjcf(world, config, image_size)
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as e:  # a broken template or parameter file
        raise DdlcError(f"the pusher scene does not compile: {e}") from e
