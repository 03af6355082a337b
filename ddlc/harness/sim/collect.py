"""Random-stroke datasets for world models and probes: collect (resumable, parallel) and load.

One compressed ``.npz`` per episode plus ``manifest.json`` (format in ``docs/simulator.md``).
Episode ``i`` depends only on ``(seed, i)``, so the number of workers and interruptions never
change the data.  Every file (episodes and the manifest) is written to a temporary name,
``fsync``-ed and moved into place with ``os.replace``; a rerun verifies every episode file (it
must load, with the right index and settings) and collects again what is broken.  Workers die
with the collecting process (``PR_SET_PDEATHSIG`` on Linux, and a parent-pid watchdog), so a
killed ``collect`` leaves nothing behind that writes into the folder.  A failed write (disk
full) is a :class:`DdlcError`, and the episodes already written stay safe.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import signal
import sys
import threading
import time
import zipfile
import zlib
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.harness.sim.scene import MAX_IMAGE, MIN_IMAGE, SIGN_COLOURS, check_embodiment

FORMAT = "ddlc.sim.dataset/1"
MANIFEST = "manifest.json"
#: Arrays every episode file holds (T strokes, T+1 frames); see docs/simulator.md.
EPISODE_KEYS = (
    "images",
    "proprio",
    "actions",
    "cube_xy",
    "cells",
    "sign",
    "aimed",
    "blocked",
    "touched",
)


@dataclass(frozen=True)
class CollectConfig:
    """What determines the data (everything but the episode count and the worker count)."""

    steps: int = 12
    image_size: int = 64
    seed: int = 0
    p_aimed: float = 0.5
    push_length: tuple[float, float] = (0.05, 0.09)
    max_gap: float = 0.02
    random_radius: float = 0.12
    world: str | None = None  # a world file/name for ddlc.lower.world_file.load_world (None: the paper's)
    embodiment: str = "paddle"  # what makes the strokes (ddlc.harness.sim.scene.EMBODIMENTS)

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["push_length"] = list(self.push_length)
        if self.embodiment == "paddle":  # paddle datasets keep their manifest (and resume) as before
            del d["embodiment"]
        return d


@dataclass(frozen=True)
class Episode:
    """One episode's arrays (T strokes, T+1 frames) and its index in the dataset."""

    index: int
    images: np.ndarray  # (T+1, S, S, 3) uint8; empty (T+1, 0, 0, 3) if collected unrendered
    proprio: np.ndarray  # (T+1, 3) float32: paddle x, y, z
    actions: np.ndarray  # (T, 4) float64: x_start, y_start, dx, dy
    cube_xy: np.ndarray  # (T+1, 2) float64: ground-truth cube centre
    cells: np.ndarray  # (T+1,) int8: World.cell_of(cube_xy), -1 off grid
    sign: np.ndarray  # (T+1,) int8: index into SIGN_COLOURS
    aimed: np.ndarray  # (T,) bool: stroke aimed through the cube centre
    blocked: np.ndarray  # (T,) bool: paddle could not come down (start on the cube)
    touched: np.ndarray  # (T,) bool: the paddle touched the cube

    @property
    def sign_colours(self) -> list[str]:
        return [SIGN_COLOURS[int(k)] for k in self.sign]

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in EPISODE_KEYS}


@dataclass
class Dataset:
    """A loaded dataset: the manifest and its episodes in index order."""

    root: Path
    manifest: dict[str, Any]
    episodes: list[Episode] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.episodes)

    def __iter__(self) -> Iterator[Episode]:
        return iter(self.episodes)

    def __getitem__(self, i: int) -> Episode:
        return self.episodes[i]

    @property
    def config(self) -> CollectConfig:
        return config_from_json(self.manifest["config"])

    def transitions(self) -> dict[str, np.ndarray]:
        """All strokes stacked: ``image``, ``proprio``, ``cube_xy`` before, ``action``, and the
        ``next_*`` after, ``sign`` -- the (s, a, s') triples a world model trains on."""
        eps = self.episodes
        if not eps:
            return {}
        return {
            "image": np.concatenate([e.images[:-1] for e in eps]),
            "next_image": np.concatenate([e.images[1:] for e in eps]),
            "proprio": np.concatenate([e.proprio[:-1] for e in eps]),
            "next_proprio": np.concatenate([e.proprio[1:] for e in eps]),
            "cube_xy": np.concatenate([e.cube_xy[:-1] for e in eps]),
            "next_cube_xy": np.concatenate([e.cube_xy[1:] for e in eps]),
            "action": np.concatenate([e.actions for e in eps]),
            "sign": np.concatenate([e.sign[:-1] for e in eps]),
        }


def config_from_json(d: dict[str, Any]) -> CollectConfig:
    d = dict(d)
    d["push_length"] = tuple(d["push_length"])
    return CollectConfig(**d)


def episode_name(index: int) -> str:
    return f"episode_{index:06d}.npz"


# -- strokes --------------------------------------------------------------------------------
def aimed_stroke(env: Any, rng: np.random.Generator, cfg: CollectConfig) -> np.ndarray:
    """A stroke through the cube centre in a random direction (towards the grid when off it)."""
    c = env.cube_xy
    theta = rng.uniform(0.0, 2 * np.pi)
    x0, y0, x1, y1 = env.world.bounds
    if not (x0 <= c[0] <= x1 and y0 <= c[1] <= y1):  # off the grid: head back, +-60 degrees
        home = np.array([(x0 + x1) / 2, (y0 + y1) / 2]) - c
        theta = np.arctan2(home[1], home[0]) + rng.uniform(-np.pi / 3, np.pi / 3)
    u = np.array([np.cos(theta), np.sin(theta)])
    gap = rng.uniform(0.0, cfg.max_gap)
    return stroke_through(env, u, gap, rng.uniform(*cfg.push_length))


def stroke_through(env: Any, u: np.ndarray, gap: float, length: float) -> np.ndarray:
    """A stroke of ``length`` along the unit vector ``u`` through the cube centre, starting
    ``gap`` beyond the point where the pusher (radius plus clearance, with a 50 % margin) would
    meet the cube's bounding square."""
    c = env.cube_xy
    back = env.half_size / np.abs(u).max() + 1.5 * (env.pusher_radius + env._clearance)
    start = c - u * (back + gap)
    return np.concatenate([start, u * length])


def random_stroke(env: Any, rng: np.random.Generator, cfg: CollectConfig) -> np.ndarray:
    """A stroke from a random point near the cube (clear of it) in a random direction."""
    c = env.cube_xy
    for _ in range(20):
        r = cfg.random_radius * np.sqrt(rng.uniform())
        phi = rng.uniform(0.0, 2 * np.pi)
        start = c + r * np.array([np.cos(phi), np.sin(phi)])
        if env._clear_of_cube(start):
            break
    theta = rng.uniform(0.0, 2 * np.pi)
    length = rng.uniform(*cfg.push_length)
    return np.concatenate([start, length * np.array([np.cos(theta), np.sin(theta)])])


def run_episode(env: Any, cfg: CollectConfig, index: int) -> Episode:
    """Collect episode ``index`` with ``env`` (deterministic in ``(cfg.seed, index)``)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(cfg.seed), int(index)]))
    sign = SIGN_COLOURS[int(rng.integers(len(SIGN_COLOURS)))]
    reset_seed = int(rng.integers(2**31))
    obs, info = env.reset(seed=reset_seed, options={"sign": sign})
    T = cfg.steps
    size = cfg.image_size if "image" in obs else 0
    images = np.zeros((T + 1, size, size, 3), dtype=np.uint8)
    proprio = np.zeros((T + 1, 3), dtype=np.float32)
    actions = np.zeros((T, 4))
    cube = np.zeros((T + 1, 2))
    cells = np.zeros(T + 1, dtype=np.int8)
    aimed = np.zeros(T, dtype=bool)
    blocked = np.zeros(T, dtype=bool)
    touched = np.zeros(T, dtype=bool)

    def record(t: int, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        if size:
            images[t] = obs["image"]
        proprio[t] = obs["proprio"]
        cube[t] = info["cube_xy"]
        cells[t] = info["cell"]

    record(0, obs, info)
    for t in range(T):
        aimed[t] = rng.uniform() < cfg.p_aimed
        a = aimed_stroke(env, rng, cfg) if aimed[t] else random_stroke(env, rng, cfg)
        actions[t] = a
        obs, _, _, _, info = env.step(a)
        blocked[t], touched[t] = info["blocked"], info["touched"]
        record(t + 1, obs, info)
    codes = np.full(T + 1, SIGN_COLOURS.index(sign), dtype=np.int8)
    return Episode(index, images, proprio, actions, cube, cells, codes, aimed, blocked, touched)


# -- files ----------------------------------------------------------------------------------
def write_episode(out: Path, ep: Episode, cfg: CollectConfig) -> Path:
    """Write ``ep`` as ``episode_<index>.npz`` atomically (temp file + ``os.replace``)."""
    final = out / episode_name(ep.index)
    tmp = out / f".{final.stem}.{os.getpid()}.tmp.npz"
    meta = json.dumps({"format": FORMAT, "index": ep.index, "config": cfg.to_json()})
    try:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, meta=np.array(meta), **ep.arrays())
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, final)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise DdlcError(_write_failed(final, e)) from None
    return final


def _write_failed(path: Path, e: OSError) -> str:
    full = e.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
    why = "the disk is full" if full else "write failed"
    return (
        f"{path}: {why} ({e.strerror or e}); the episodes already written are safe, "
        "free space and rerun the same command to resume"
    )


def load_episode(path: str | Path) -> Episode:
    """Read one episode file (raises :class:`DdlcError` if it is not one)."""
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in EPISODE_KEYS}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as e:
        raise DdlcError(f"not a ddlc episode file (truncated or corrupt?): {e}", where=str(p)) from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        fmt = meta.get("format") if isinstance(meta, dict) else None
        raise DdlcError(f"format {fmt!r}, expected {FORMAT!r}", where=str(p))
    try:
        ep = Episode(index=int(meta["index"]), **arrays)
    except (KeyError, TypeError, ValueError) as e:
        raise DdlcError(f"not a ddlc episode file: bad meta ({e})", where=str(p)) from None
    T = len(ep.actions)
    lengths = {k: len(getattr(ep, k)) for k in EPISODE_KEYS}
    want = {k: T if k in ("actions", "aimed", "blocked", "touched") else T + 1 for k in EPISODE_KEYS}
    if lengths != want or ep.actions.shape[1:] != (4,):
        raise DdlcError(f"inconsistent arrays {lengths} for {T} strokes", where=str(p))
    return ep


def _write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``path`` atomically and durably: temp file, ``fsync``, ``os.replace``, folder ``fsync``."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(json.dumps(data, indent=1) + "\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise DdlcError(_write_failed(path, e)) from None
    _fsync_dir(path.parent)


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # not possible everywhere (Windows): the rename is still atomic
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_manifest(root: str | Path) -> dict[str, Any]:
    p = Path(root) / MANIFEST
    try:
        m = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DdlcError(f"no dataset here: {p} does not exist") from None
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError, ValueError) as e:
        line = f":{e.lineno}" if isinstance(e, json.JSONDecodeError) else ""
        msg = e.msg if isinstance(e, json.JSONDecodeError) else str(e)[:120]
        raise DdlcError(f"corrupt manifest: {msg}", where=f"{p}{line}") from None
    if not isinstance(m, dict) or not isinstance(m.get("episodes"), list) or m.get("format") != FORMAT:
        if isinstance(m, dict) and m.get("format") == FORMAT:
            raise DdlcError("corrupt manifest: no 'episodes' list", where=str(p))
        m = m if isinstance(m, dict) else {}
        raise DdlcError(f"format {m.get('format')!r}, expected {FORMAT!r}", where=str(p))
    return m


def load_dataset(root: str | Path) -> Dataset:
    """Load every episode the manifest lists (in index order)."""
    root = Path(root)
    m = read_manifest(root)
    eps = []
    try:
        for e in sorted(m["episodes"], key=lambda e: int(e["index"])):
            eps.append(load_episode(root / str(e["file"])))
    except DdlcError as e:
        raise DdlcError(
            f"{e.message}; rerun 'ddlc sim collect' with the same settings to collect it again", e.where
        ) from None
    except (KeyError, TypeError, ValueError) as e:
        raise DdlcError(f"corrupt manifest entry ({e})", where=str(root / MANIFEST)) from None
    return Dataset(root=root, manifest=m, episodes=eps)


# -- collection -----------------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _make_env(cfg: CollectConfig) -> Any:
    from ddlc.harness.sim import make_env
    from ddlc.lower.world_file import load_world

    world = load_world(cfg.world) if cfg.world else None
    return make_env(cfg.embodiment, world=world, render=True, image_size=cfg.image_size, max_steps=None)


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """End this process when process ``parent`` ends (even by SIGKILL).

    On Linux the kernel sends SIGKILL (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon thread
    also checks every ``poll_s`` that the parent pid is unchanged and exits if it is not."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(poll_s)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="ddlc-parent-watchdog", daemon=True).start()


def _worker_init(cfg: CollectConfig, parent: int | None = None) -> None:
    if parent is not None:
        die_with_parent(parent)
    # Several workers share the CPUs: Mesa's software rasteriser should not add threads.
    os.environ.setdefault("LP_NUM_THREADS", "0")
    _WORKER["env"] = _make_env(cfg)
    _WORKER["cfg"] = cfg


def _worker_run(out: str, index: int) -> dict[str, Any]:
    env, cfg = _WORKER["env"], _WORKER["cfg"]
    ep = run_episode(env, cfg, index)
    path = write_episode(Path(out), ep, cfg)
    return _entry(ep, path)


def _entry(ep: Episode, path: Path) -> dict[str, Any]:
    return {
        "index": ep.index,
        "file": path.name,
        "strokes": int(len(ep.actions)),
        "sign": SIGN_COLOURS[int(ep.sign[0])],
        "bytes": path.stat().st_size,
    }


@dataclass(frozen=True)
class CollectReport:
    """What a :func:`collect` call did."""

    root: Path
    written: int
    skipped: int
    strokes: int
    seconds: float
    broken: tuple[str, ...] = ()  # files found broken on resume and collected again

    @property
    def strokes_per_s(self) -> float:
        return self.strokes / self.seconds if self.seconds > 0 else float("nan")


def _verified(f: Path, idx: int) -> dict[str, Any] | None:
    """The manifest entry of episode file ``f`` if it loads whole as episode ``idx``, else None."""
    try:
        ep = load_episode(f)
    except DdlcError:
        return None
    return _entry(ep, f) if ep.index == idx else None


def _resume(root: Path, cfg: CollectConfig, broken: list[str] | None = None) -> dict[int, dict[str, Any]]:
    """Finished episodes already in ``root`` (checked against ``cfg``, every file verified:
    broken ones are removed and listed in ``broken``, to be collected again); stale temp files go."""
    broken = broken if broken is not None else []
    for tmp in root.glob(".*.tmp*"):
        tmp.unlink(missing_ok=True)
    done: dict[int, dict[str, Any]] = {}
    if (root / MANIFEST).exists():
        m = read_manifest(root)
        old = m.get("config") if isinstance(m.get("config"), dict) else {}
        if old != cfg.to_json():
            diff = {k: (old.get(k), v) for k, v in cfg.to_json().items() if old.get(k) != v}
            raise DdlcError(
                f"{root} holds a dataset collected with other settings {diff} (old, new); "
                "resume with the same settings or choose another --out",
                where=str(root / MANIFEST),
            )
    # Every episode file, listed in the manifest or not (interrupted in between), is verified.
    for f in sorted(root.glob("episode_*.npz")):
        try:
            idx = int(f.stem.split("_")[1])
        except (IndexError, ValueError):
            continue
        if f.name != episode_name(idx):
            continue
        entry = _verified(f, idx)
        if entry is None:
            broken.append(f.name)
            f.unlink()
        else:
            done[idx] = entry
    return done


def collect(
    out: str | Path,
    episodes: int,
    config: CollectConfig | None = None,
    workers: int = 1,
    progress: bool | Callable[[int, int], None] = True,
) -> CollectReport:
    """Collect episodes ``0..episodes-1`` into ``out``, skipping those already there."""
    cfg = config or CollectConfig()
    if episodes < 1 or cfg.steps < 1:
        raise DdlcError(f"need episodes >= 1 and steps >= 1, got {episodes} and {cfg.steps}")
    if not MIN_IMAGE <= cfg.image_size <= MAX_IMAGE:
        raise DdlcError(f"image size must be {MIN_IMAGE}..{MAX_IMAGE} px, got {cfg.image_size}")
    if workers < 1:
        raise DdlcError(f"workers must be >= 1, got {workers}")
    check_embodiment(cfg.embodiment)
    if cfg.embodiment == "franka":  # a missing robot model fails here, not inside a worker
        from ddlc.harness.sim.franka import franka_assets

        franka_assets()
    if cfg.world:  # a bad world file fails here, cleanly, not inside a worker
        from ddlc.lower.world_file import load_world

        load_world(cfg.world)
    root = Path(out)
    if root.exists() and not root.is_dir():
        raise DdlcError(f"{root} is a file, not a dataset folder")
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise DdlcError(f"{root}: cannot create the dataset folder ({e.strerror or e})") from None
    with _dir_lock(root):
        return _collect(root, episodes, cfg, workers, progress)


@contextmanager
def _dir_lock(root: Path) -> Iterator[None]:
    """Hold ``root/.lock`` exclusively: two collectors never write one dataset at once."""
    f = open(root / ".lock", "a+")
    try:
        try:
            import fcntl

            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # not POSIX: no lock
            pass
        except OSError:
            raise DdlcError(f"another 'ddlc sim collect' is writing {root} right now") from None
        yield
    finally:
        f.close()


def _collect(
    root: Path,
    episodes: int,
    cfg: CollectConfig,
    workers: int,
    progress: bool | Callable[[int, int], None],
) -> CollectReport:
    broken: list[str] = []
    done = _resume(root, cfg, broken)
    todo = [i for i in range(episodes) if i not in done]
    skipped = episodes - len(todo)
    manifest = {
        "format": FORMAT,
        "config": cfg.to_json(),
        "sign_colours": list(SIGN_COLOURS),
        "episode_keys": list(EPISODE_KEYS),
        "episodes": [],
    }

    def save() -> None:
        manifest["episodes"] = [done[i] for i in sorted(done)]
        manifest["updated"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        _write_json(root / MANIFEST, manifest)

    save()
    t0 = time.perf_counter()
    with _progress(progress, episodes, skipped) as tick:
        if workers == 1 or len(todo) <= 1:
            env = _make_env(cfg)
            try:
                for i in todo:
                    ep = run_episode(env, cfg, i)
                    done[i] = _entry(ep, write_episode(root, ep, cfg))
                    save()
                    tick(1)
            finally:
                env.close()
        else:
            ctx = get_context("spawn")  # a fresh GL context per worker, never a forked one
            with ProcessPoolExecutor(
                min(workers, len(todo)),
                mp_context=ctx,
                initializer=_worker_init,
                initargs=(cfg, os.getpid()),
            ) as pool:
                pending = {pool.submit(_worker_run, str(root), i) for i in todo}
                try:
                    while pending:
                        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for fut in finished:
                            e = fut.result()
                            done[e["index"]] = e
                            tick(1)
                        save()
                except BrokenProcessPool:
                    save()
                    raise DdlcError(
                        f"a collection worker died; {len(done)} episodes are safe in {root}, "
                        "rerun the same command to resume"
                    ) from None
                except BaseException:
                    for fut in pending:
                        fut.cancel()
                    try:
                        save()
                    except DdlcError:
                        pass
                    raise
    seconds = time.perf_counter() - t0
    return CollectReport(root, len(todo), skipped, len(todo) * cfg.steps, seconds, tuple(broken))


class _progress:
    """A rich progress bar (or a callback, or nothing) counting finished episodes."""

    def __init__(self, mode: bool | Callable[[int, int], None], total: int, start: int) -> None:
        self.mode, self.total, self.n = mode, total, start
        self.bar: Any = None

    def __enter__(self) -> Callable[[int], None]:
        if self.mode is True:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(
                "[progress.description]{task.description}",
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                TimeRemainingColumn(),
            )
            self.bar.start()
            self.task = self.bar.add_task("episodes", total=self.total, completed=self.n)
        return self.tick

    def tick(self, k: int) -> None:
        self.n += k
        if self.bar is not None:
            self.bar.update(self.task, completed=self.n)
        elif callable(self.mode):
            self.mode(self.n, self.total)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()
