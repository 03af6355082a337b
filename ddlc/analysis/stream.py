"""The episode stream every analysis reads (rescore, audit, export, calibrate, report).

One skeleton: the logs' episodes with their ``file:line`` (:func:`ddlc.episodes.read_episodes`),
each id once (:func:`ddlc.analysis.runs.unique_episodes`), in chunks; an episode that cannot be
scored is an error or, with ``skip_bad``, counted as skipped (:meth:`EpisodeStream.skip`); the
world of an episode is asked for explicitly (:meth:`EpisodeStream.world`), never switched as a
side effect.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from ddlc.analysis.replay import WorldBook, log_dir
from ddlc.analysis.runs import unique_episodes
from ddlc.episodes import Located, ReadStats, read_episodes
from ddlc.errors import DdlcError

#: Episodes per chunk: enough to vectorise, few enough that memory stays flat.
CHUNK = 512


class EpisodeStream:
    """The episodes of ``paths``, read once per iteration.

    ``world``: a :class:`WorldBook` to share, or a world (file, name or ``World``) replacing
    every episode's; ``counts`` receives ``duplicates`` (with ``allow_duplicates``).
    """

    def __init__(
        self,
        paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
        skip_bad: bool = False,
        allow_duplicates: bool = False,
        stats: ReadStats | None = None,
        world: Any = None,
        counts: dict[str, int] | None = None,
    ) -> None:
        self.paths = [paths] if isinstance(paths, str | os.PathLike) else list(paths)
        self.skip_bad = skip_bad
        self.allow_duplicates = allow_duplicates
        self.stats = stats if stats is not None else ReadStats()
        self.worlds = world if isinstance(world, WorldBook) else WorldBook(world)
        self.counts = counts if counts is not None else {}
        self.skipped_ids: set[str] = set()
        self._dirs: dict[str, Path] = {}

    def __iter__(self) -> Iterator[Located]:
        located = read_episodes(self.paths, skip_bad=self.skip_bad, stats=self.stats, located=True)
        return unique_episodes(located, allow=self.allow_duplicates, counter=self.counts)

    def chunks(self, n: int = CHUNK) -> Iterator[list[Located]]:
        """The stream in lists of at most ``n`` episodes."""
        buf: list[Located] = []
        for loc in self:
            buf.append(loc)
            if len(buf) >= n:
                yield buf
                buf = []
        if buf:
            yield buf

    def base_dir(self, loc: Located) -> Path:
        """The folder of the log ``loc`` came from (where its relative paths are looked up)."""
        return log_dir(loc.where, self._dirs)

    def world(self, loc: Located) -> Any:
        """The world ``loc``'s episode ran in (or the override); a :class:`DdlcError` if unknown."""
        return self.worlds.world(loc.episode, loc.where, self.base_dir(loc))

    def skip(self, loc: Located, err: DdlcError) -> None:
        """An episode that cannot be read against its lawset or world: re-raise ``err``, or
        (``skip_bad``) count it as skipped, with its place and reason."""
        if not self.skip_bad:
            raise err
        self.skipped_ids.add(loc.episode.id)
        self.stats.skipped.append((err.where or loc.where, err.message))

    def by_world(self, chunk: Iterable[Located]) -> list[tuple[Any, list[Located]]]:
        """``chunk`` split by the world each episode ran in (first-seen order); an episode whose
        world cannot be found goes to :meth:`skip`."""
        groups: dict[int, tuple[Any, list[Located]]] = {}
        for loc in chunk:
            try:
                w = self.world(loc)
            except DdlcError as e:
                self.skip(loc, e)
                continue
            groups.setdefault(id(w), (w, []))[1].append(loc)
        return list(groups.values())

    def first(self) -> Located:
        """The first episode (a :class:`DdlcError` for an empty input)."""
        for loc in read_episodes(self.paths, skip_bad=self.skip_bad, located=True):
            first: Located = loc
            return first
        raise DdlcError(f"no episodes in {', '.join(map(str, self.paths))}")

    @property
    def n_skipped(self) -> int:
        return self.stats.n_skipped


__all__ = ["CHUNK", "EpisodeStream"]
