"""The Franka Panda scene: the paddle scene's table, grid, cube, sign and camera with a Panda arm.

The robot model is not ddlc's: its kinematic chain, meshes and position actuators are the ones
``gymnasium-robotics`` ships (``gymnasium_robotics/envs/assets/kitchen_franka/franka_assets``,
MIT/Apache-2.0), found in the installed package (``importlib.util.find_spec``: the package is
located, not imported, so its environments are not registered and nothing is downloaded).

The scene is composed with MuJoCo's model-editing API (:class:`mujoco.MjSpec`): the paddle scene
of the world (``ddlc.harness.sim.scene.build_mjcf``, unchanged) is parsed, its paddle and the
paddle-cube contact removed, the cube given a free joint (it slides and turns on the table by
contact, instead of the paddle world's two slide joints), a low rim added around the table, and
the Panda attached on a pedestal beside the table's left edge (``sim/franka.toml``).
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.harness.sim.gl import import_mujoco
from ddlc.harness.sim.scene import SceneConfig, build_mjcf, layout, load_config, rect_of, resolve_world
from ddlc.resources import data_path, read_toml

#: Where the Panda model lies inside the ``gymnasium_robotics`` package.
ASSET_DIR = ("envs", "assets", "kitchen_franka", "franka_assets")
#: The arm's seven joints, in the package's names (before the prefix).
ARM_JOINTS = tuple(f"robot:panda0_joint{i}" for i in range(1, 8))
PREFIX = "panda/"
#: The geom bit the robot's collision geoms and the cube share (nothing else collides with the arm).
ROBOT_BIT = 2
#: Where the fingertip site goes on link7 (the body whose frame the hand is fixed in).
TIP_BODY = "panda0_link7"
TIP_SITE = "fingertip"
#: The contact sensor that reads 1 while any part of the arm touches the cube.
TOUCH_SENSOR = "arm_cube_contact"


@dataclass(frozen=True)
class FrankaConfig:
    """``sim/franka.toml``: the base, the arm's looks, the free cube's contacts, joint dynamics and
    the push controller."""

    base: dict[str, Any]
    look: dict[str, Any]
    cube: dict[str, Any]
    dynamics: dict[str, Any]
    control: dict[str, Any]
    path: Path


def load_franka_config(path: str | Path | None = None) -> FrankaConfig:
    """Read the Franka parameters (default: the shipped ``sim/franka.toml``)."""
    p = Path(path) if path is not None else data_path("sim", "franka.toml")
    raw = read_toml(p, "Franka parameters")
    needed = ("base", "look", "cube", "dynamics", "control")
    missing = [k for k in needed if k not in raw]
    if missing:
        raise DdlcError(f"missing table(s) {missing}; expected {list(needed)}", where=str(p))
    return FrankaConfig(**{k: raw[k] for k in needed}, path=p)


def franka_assets() -> Path:
    """The folder of the Panda model in the installed ``gymnasium-robotics`` package."""
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise DdlcError(
            "the franka embodiment needs the Panda model from the gymnasium-robotics package, "
            "which is not installed: pip install 'ddlc[sim]' (or pip install gymnasium-robotics)"
        )
    root = Path(next(iter(spec.submodule_search_locations))).joinpath(*ASSET_DIR)
    for name in ("assets.xml", "chain.xml", "actuator.xml"):
        if not (root / name).is_file():
            raise DdlcError(f"the installed gymnasium-robotics lacks {name} (expected in {root})")
    return root


def robot_spec() -> Any:
    """The Panda as an :class:`mujoco.MjSpec`: the package's ``assets.xml``, ``chain.xml`` and
    ``actuator.xml`` included unchanged (mesh paths made absolute), with a fingertip site."""
    mujoco = import_mujoco()
    root = franka_assets()
    xml = (
        '<mujoco model="panda">'
        f'<include file="{root / "assets.xml"}"/><include file="{root / "actuator.xml"}"/>'
        f'<worldbody><include file="{root / "chain.xml"}"/></worldbody></mujoco>'
    )
    try:
        spec = mujoco.MjSpec.from_string(xml)
    except ValueError as e:
        raise DdlcError(f"the Panda model of gymnasium-robotics ({root}) does not parse: {e}") from e
    # The package's compiler meshdir is relative to its kitchen scene; point every mesh at its file.
    for mesh in spec.meshes:
        rel = Path(mesh.file).relative_to(root) if Path(mesh.file).is_absolute() else Path(mesh.file)
        mesh.file = str(root / "meshes" / rel)
    spec.meshdir = ""
    return spec


def _robot_look(robot: Any, fcfg: FrankaConfig) -> None:
    """Draw the arm with its collision meshes (``[look].robot_meshes = "collision"``, fast in
    software GL) or its visual ones (``"visual"``)."""
    kind = fcfg.look.get("robot_meshes", "collision")
    if kind not in ("collision", "visual"):
        raise DdlcError(f"[look].robot_meshes: expected collision or visual, got {kind!r}",
                        where=str(fcfg.path))
    rgba = [float(v) for v in fcfg.look["robot_rgba"]]
    names = {m.name for m in robot.meshes}
    for geom in robot.geoms:
        if geom.meshname.endswith("_viz"):
            if kind == "collision" and geom.meshname[:-4] + "_col" in names:
                geom.meshname = geom.meshname[:-4] + "_col"
            geom.rgba = rgba
    if kind == "collision":
        for mesh in list(robot.meshes):
            if mesh.name.endswith("_viz") and mesh.name[:-4] + "_col" in names:
                robot.delete(mesh)


def _delete_paddle(spec: Any) -> None:
    for pair in list(spec.pairs):
        spec.delete(pair)
    spec.delete(spec.body("paddle"))


def _free_cube(spec: Any, world: Any, cfg: SceneConfig, fcfg: FrankaConfig) -> None:
    """The cube on a free joint, in contact with the table (and its rim) and the robot."""
    mujoco = import_mujoco()
    cube = spec.body("cube")
    for j in list(cube.joints):
        spec.delete(j)
    cube.add_freejoint(name="cube_free")
    geom = spec.geom("cube")
    geom.contype, geom.conaffinity = 0, ROBOT_BIT
    geom.friction = [float(fcfg.cube["finger_friction"]), 0.005, 0.0001]
    geom.condim = 4  # torsional friction: the cube turns under an off-centre push, but not freely
    tx0, ty0, tx1, ty1 = layout(world, cfg).table
    rim = float(fcfg.cube["rim_height"])
    t = 0.005
    walls = {
        "rim_w": ([tx0 - t, (ty0 + ty1) / 2], [t, (ty1 - ty0) / 2 + 2 * t]),
        "rim_e": ([tx1 + t, (ty0 + ty1) / 2], [t, (ty1 - ty0) / 2 + 2 * t]),
        "rim_s": ([(tx0 + tx1) / 2, ty0 - t], [(tx1 - tx0) / 2, t]),
        "rim_n": ([(tx0 + tx1) / 2, ty1 + t], [(tx1 - tx0) / 2, t]),
    }
    colour = list(cfg.colours["table"])
    colour = [0.8 * c for c in colour[:3]] + [1.0]
    mu = float(fcfg.cube["friction"])
    for name, (xy, half) in walls.items():
        spec.worldbody.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=[xy[0], xy[1], rim / 2],
            size=[half[0], half[1], rim / 2], rgba=colour, contype=0, conaffinity=0,
        )
    for name in ("table", *walls):
        spec.add_pair(geomname1="cube", geomname2=name, condim=3, friction=[mu, mu, 0.005, 0.0001, 0.0001])


def base_xy(world: Any, fcfg: FrankaConfig) -> np.ndarray:
    """Where the Panda's base stands: ``[base].offset`` from the grid's left edge centre."""
    gx0, gy0, _gx1, gy1 = rect_of(world.grid_polygon)
    return np.array([gx0, (gy0 + gy1) / 2]) + np.asarray(fcfg.base["offset"], dtype=float)


def _attach_robot(spec: Any, world: Any, fcfg: FrankaConfig) -> None:
    mujoco = import_mujoco()
    robot = robot_spec()
    _robot_look(robot, fcfg)
    link7 = robot.body(TIP_BODY)
    link7.add_site(name=TIP_SITE, pos=[0.0, 0.0, float(fcfg.control["tip_offset"])], size=[0.006, 0, 0],
                   rgba=[1, 0, 0, 0])
    for body in robot.bodies:
        if body.name != "world":
            body.gravcomp = 1.0  # the controller compensates gravity, as Franka's own does
    damping = [float(v) for v in fcfg.dynamics["damping"]]
    if len(damping) != len(ARM_JOINTS):
        raise DdlcError(f"[dynamics].damping needs {len(ARM_JOINTS)} values", where=str(fcfg.path))
    for name, b in zip(ARM_JOINTS, damping, strict=True):
        joint = robot.joint(name)
        # MuJoCo 4 gives a joint polynomial damping (3 coefficients, the first linear); 3.x a scalar.
        joint.damping = [b, 0.0, 0.0] if np.ndim(joint.damping) else b
        joint.armature = float(fcfg.dynamics["armature"])
    for geom in robot.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = ROBOT_BIT, 0  # the arm touches the cube only
    robot.option.timestep = spec.option.timestep  # the scene's, not the kitchen's
    spec.nuser_actuator = robot.nuser_actuator
    xy = base_xy(world, fcfg)
    yaw = float(fcfg.base.get("yaw", 0.0))
    quat = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    frame = spec.worldbody.add_frame(pos=[xy[0], xy[1], 0.0], quat=quat)
    frame.attach_body(robot.body("panda0_link0"), PREFIX, "")
    # "Does the arm touch the cube?" as one number per step (1 when any contact is found).
    spec.add_sensor(name=TOUCH_SENSOR, type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_GEOM,
                    objname="cube", reftype=mujoco.mjtObj.mjOBJ_XBODY, refname=PREFIX + "panda0_link0",
                    intprm=[1, 1, 1])
    r, h = float(fcfg.base["pedestal_radius"]), float(fcfg.base["pedestal_height"])
    spec.worldbody.add_geom(
        name="pedestal", type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=[xy[0], xy[1], -h / 2],
        size=[r, h / 2, 0], rgba=list(fcfg.base["rgba"]), contype=0, conaffinity=0,
    )


def build_franka_spec(
    world: Any = None,
    config: SceneConfig | None = None,
    image_size: int = 224,
    franka: FrankaConfig | None = None,
) -> Any:
    """The Franka scene of ``world`` as an :class:`mujoco.MjSpec` (see the module docstring)."""
    mujoco = import_mujoco()
    world = resolve_world(world)
    cfg = config or load_config()
    fcfg = franka or load_franka_config()
    spec = mujoco.MjSpec.from_string(build_mjcf(world, cfg, image_size))
    spec.modelname = "ddlc-franka"
    spec.option.timestep = float(fcfg.control["timestep"])
    spec.memory = 16 * 2**20
    _delete_paddle(spec)
    _free_cube(spec, world, cfg, fcfg)
    _attach_robot(spec, world, fcfg)
    return spec


def build_franka_model(
    world: Any = None,
    config: SceneConfig | None = None,
    image_size: int = 224,
    franka: FrankaConfig | None = None,
) -> Any:
    """Compile the Franka scene into a ``mujoco.MjModel``."""
    spec = build_franka_spec(world, config, image_size, franka)
    try:
        return spec.compile()
    except ValueError as e:
        raise DdlcError(f"the Franka scene does not compile: {e}") from e
