"""What a command needs before it starts: optional extras installed, counts within bounds.

A core install (``pip install ddlc``) has no simulator, torch or pyarrow; a command that needs
one says which extra to install in one line (exit 1) instead of a traceback per episode.  The
limits are checked up front, so that a mistyped count is refused before anything is allocated.
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Sequence

from ddlc.errors import DdlcError

#: The optional extras of pyproject.toml and the modules each brings.
EXTRAS: dict[str, tuple[str, ...]] = {
    "sim": ("mujoco", "torch"),
    "export": ("pyarrow",),
    "cluster": ("ray",),
}

#: Episodes of one ``sim run`` / ``sim collect`` (a sweep splits bigger grids into units).
MAX_EPISODES = 1_000_000
#: Decisions or strokes of one episode.
MAX_STEPS = 100_000
#: Worker processes of one command.
MAX_JOBS = 256
#: Seeds (offsets) are non-negative 32-bit integers: numpy and the simulator take them.
MAX_SEED = 2**32 - 1
#: RRT samples or candidate strokes per step.
MAX_SAMPLES = 1_000_000
#: Training steps of one stage.
MAX_TRAIN_STEPS = 10_000_000


def missing(modules: Sequence[str]) -> list[str]:
    """The ``modules`` that cannot be imported here (found without importing them)."""
    out = []
    for m in modules:
        if m in sys.modules:
            if sys.modules[m] is None:  # blocked: ``import m`` raises ModuleNotFoundError
                out.append(m)
            continue
        try:
            found = importlib.util.find_spec(m) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            out.append(m)
    return out


def require(extra: str, command: str, modules: Sequence[str] | None = None) -> None:
    """Raise one :class:`DdlcError` naming ``extra`` if a module ``command`` needs is missing."""
    need = EXTRAS[extra] if modules is None else tuple(modules)
    gone = missing(need)
    if gone:
        raise DdlcError(f"`{command}` needs the optional '{extra}' extra ({', '.join(gone)} not "
                        f"installed): pip install 'ddlc[{extra}]'")


__all__ = ["EXTRAS", "MAX_EPISODES", "MAX_JOBS", "MAX_SAMPLES", "MAX_SEED", "MAX_STEPS",
           "MAX_TRAIN_STEPS", "missing", "require"]
