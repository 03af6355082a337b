"""The pusher scene: MJCF generated from the World (grid geometry) and ``sim/pusher.toml``.

The grid is never hard-coded here: every tile (a thin box for an axis-aligned cell, an extruded
mesh for any other polygon), its colour (the world's ``yellow``/``restricted`` cell sets), the cube
size, the cube's travel range, the camera, the sign and the paddle's parking spot are derived from
:class:`ddlc.lower.world.World` -- the same binding the compiler and the rescorer read -- and poured
into the template ``sim/pusher.xml``.  Physics and looks come from ``sim/pusher.toml``, whose
camera, sign and paddle positions are given relative to the grid (see that file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from string import Template
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.resources import data_path, read_toml

#: Rendered frame sides (px) the simulator, the collector and the world models accept.
MIN_IMAGE, MAX_IMAGE = 32, 224

#: The rule sign's colours, in the order of their integer codes (datasets store the code).
SIGN_COLOURS: tuple[str, ...] = ("white", "yellow", "green", "red")

#: What makes the strokes: the kinematic paddle (this module's scene) or a Franka Panda arm
#: (``ddlc.harness.sim.franka``, the same table, grid, cube, sign and camera).
EMBODIMENTS: tuple[str, ...] = ("paddle", "franka")


def check_embodiment(name: str, where: str | None = None) -> str:
    """``name`` if it is one of :data:`EMBODIMENTS`, else a :class:`DdlcError`."""
    if name not in EMBODIMENTS:
        expected = ", ".join(EMBODIMENTS)
        raise DdlcError(f"unknown embodiment {name!r}; expected one of: {expected}", where=where)
    return name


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
    raw = read_toml(p, "scene parameters")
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
    from ddlc.lower.world_file import load_world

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


TILE_HEIGHT = 0.001  # tiles are this thick (visual only: no contact)


@dataclass(frozen=True)
class Layout:
    """Where the scene's parts go for one world: table, camera, sign, paddle parking spot."""

    table: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax
    cam_pos: np.ndarray
    cam_lookat: np.ndarray
    sign_xy: np.ndarray
    home_xy: np.ndarray
    scale: float  # grid extent / the camera's reference extent


def layout(world: Any, cfg: SceneConfig) -> Layout:
    """The positions ``sim/pusher.toml`` gives relative to the grid, made absolute for ``world``.

    Camera ``pos``/``lookat`` are offsets from the grid centre for a grid of ``reference_extent``
    and scale with the grid's larger side; the sign's ``offset`` is from the grid's far right
    corner ``(xmax, ymax)``, the paddle's ``home_offset`` from its near right corner ``(xmax, ymin)``.
    """
    gx0, gy0, gx1, gy1 = rect_of(world.grid_polygon)
    m = float(cfg.physics["table_margin"])
    cam = cfg.camera
    scale = max(gx1 - gx0, gy1 - gy0) / float(cam.get("reference_extent", 0.4))
    centre = np.array([(gx0 + gx1) / 2, (gy0 + gy1) / 2, 0.0])
    return Layout(
        table=(gx0 - m, gy0 - m, gx1 + m, gy1 + m),
        cam_pos=centre + scale * np.asarray(cam["pos"], dtype=float),
        cam_lookat=centre + scale * np.asarray(cam["lookat"], dtype=float),
        sign_xy=np.array([gx1, gy1]) + np.asarray(cfg.sign["offset"], dtype=float),
        home_xy=np.array([gx1, gy0]) + np.asarray(cfg.paddle["home_offset"], dtype=float),
        scale=scale,
    )


def _polygon_mesh(poly: Any, inset: float) -> tuple[np.ndarray, np.ndarray] | None:
    """An extruded (TILE_HEIGHT) triangle mesh of ``poly`` shrunk by ``inset``: (V,3), (F,3)."""
    import shapely

    g = poly.buffer(-inset, join_style="mitre") if inset > 0 else poly
    if g.is_empty:
        g = poly
    g = shapely.geometry.polygon.orient(max(getattr(g, "geoms", [g]), key=lambda q: q.area), 1.0)
    tris = shapely.constrained_delaunay_triangles(g)
    verts: list[tuple[float, float]] = []
    index: dict[tuple[float, float], int] = {}

    def vid(p: tuple[float, float]) -> int:
        key = (round(p[0], 12), round(p[1], 12))
        if key not in index:
            index[key] = len(verts)
            verts.append(key)
        return index[key]

    top = []
    for t in getattr(tris, "geoms", []):
        a, b, c = (tuple(q) for q in np.asarray(t.exterior.coords)[:3])
        if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0:
            b, c = c, b  # counter-clockwise seen from above: the face points up
        top.append((vid(a), vid(b), vid(c)))
    ring = [vid(tuple(q)) for q in np.asarray(g.exterior.coords)[:-1]]  # counter-clockwise
    if not top:
        return None
    n = len(verts)
    xy = np.asarray(verts)
    v = np.vstack([np.c_[xy, np.full(n, TILE_HEIGHT)], np.c_[xy, np.zeros(n)]])
    faces = [f for f in top] + [(a + n, c + n, b + n) for a, b, c in top]
    for i, a in enumerate(ring):
        b = ring[(i + 1) % len(ring)]
        faces += [(a, a + n, b + n), (a, b + n, b)]  # outward sides
    return v, np.asarray(faces, dtype=int)


def _tiles(world: Any, cfg: SceneConfig) -> tuple[str, str]:
    """The tile geoms (one per cell, plus a cross on every restricted cell) and the mesh assets
    of non-box cells.  Colours come from the world's ``yellow``/``restricted`` cell sets."""
    col = cfg.colours
    yellow = {int(k) for k in getattr(world, "yellow_cells", ())}
    restricted = {int(k) for k in getattr(world, "restricted_cells", ())}
    n = int(getattr(world, "n_cells", 0) or int(world.rows) * int(world.cols))
    cols = getattr(world, "cols", None)
    lines, assets = [], []
    for k in range(n):
        poly = world.cell_polygon(k)
        x0, y0, x1, y1 = rect_of(poly)
        gap = 0.02 * min(x1 - x0, y1 - y0)  # leaves dark grid lines between the tiles
        r, c = divmod(k, int(cols)) if cols else (0, k)
        if k in restricted:
            rgba = col["restricted_cell"]
        elif k in yellow:
            rgba = col["yellow_cell"]
        else:
            rgba = col["cell_a"] if (r + c) % 2 == 0 else col["cell_b"]
        is_box = not hasattr(poly, "area") or abs(poly.area - (x1 - x0) * (y1 - y0)) <= 1e-9 * max(
            (x1 - x0) * (y1 - y0), 1e-12
        )
        if is_box:
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            size = [(x1 - x0) / 2 - gap, (y1 - y0) / 2 - gap, TILE_HEIGHT / 2]
            lines.append(
                f'    <geom name="cell{k}" type="box" pos="{_v([cx, cy, TILE_HEIGHT / 2])}" '
                f'size="{_v(size)}" rgba="{_v(rgba)}"/>'
            )
        else:
            mesh = _polygon_mesh(poly, gap)
            if mesh is None:
                raise DdlcError(f"cell {k} of world {getattr(world, 'name', '?')!r} cannot be drawn")
            v, f = mesh
            assets.append(
                f'    <mesh name="cell{k}_mesh" inertia="shell" vertex="{_v(v)}" '
                f'face="{" ".join(str(int(i)) for i in f.ravel())}"/>'
            )
            lines.append(f'    <geom name="cell{k}" type="mesh" mesh="cell{k}_mesh" rgba="{_v(rgba)}"/>')
            p = poly.representative_point() if not poly.contains(poly.centroid) else poly.centroid
            cx, cy = float(p.x), float(p.y)
        if k in restricted:  # a cross on each restricted cell
            arm = 0.35 * min(x1 - x0, y1 - y0)
            for ang in (math.pi / 4, -math.pi / 4):
                lines.append(
                    f'    <geom name="cell{k}_mark{"ab"[ang < 0]}" type="box" '
                    f'pos="{_v([cx, cy, 0.0011])}" euler="0 0 {ang:.6g}" '
                    f'size="{_v([arm, 0.006, 0.0002])}" rgba="{_v(col["centre_mark"])}"/>'
                )
    return "\n".join(lines), "\n".join(assets)


def build_mjcf(world: Any = None, config: SceneConfig | None = None, image_size: int = 224) -> str:
    """The scene's MJCF text for ``world`` (see module docstring)."""
    world = resolve_world(world)
    cfg = config or load_config()
    ph, pd, cam, sg, col = cfg.physics, cfg.paddle, cfg.camera, cfg.sign, cfg.colours
    half = float(world.half_size)
    lay = layout(world, cfg)
    tx0, ty0, tx1, ty1 = lay.table
    # The cube body sits at the origin: its slide joints measure absolute x, y.
    range_x = [tx0 + half, tx1 - half]
    range_y = [ty0 + half, ty1 - half]
    sx, sy = lay.sign_xy
    w, h = sg["size"]
    tilt = math.radians(float(sg["tilt"]))
    board_z = float(sg["height"])
    cam_pos = lay.cam_pos
    tiles, meshes = _tiles(world, cfg)
    r = float(pd["radius"])
    values = {
        "timestep": ph["timestep"],
        "offwidth": max(640, int(image_size)),
        "offheight": max(480, int(image_size)),
        "cam_pos": _v(cam_pos),
        "cam_xyaxes": _look_at(cam_pos, lay.cam_lookat),
        "cam_fovy": cam["fovy"],
        "table_pos": _v([(tx0 + tx1) / 2, (ty0 + ty1) / 2, -0.01]),
        "table_size": _v([(tx1 - tx0) / 2, (ty1 - ty0) / 2, 0.01]),
        "table_rgba": _v(col["table"]),
        "tiles": tiles,
        "meshes": meshes,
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
