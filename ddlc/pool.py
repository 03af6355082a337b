"""Worker processes for the resumable parallel runs: sweeps (and so ``sim run --jobs``) and
``sim collect``.

- :class:`WorkerPool`: ``jobs`` *spawned* processes (a fresh interpreter each: never a forked GL
  context or lock) that end with the driver even when it is SIGKILLed (:func:`die_with_parent`),
  ignore Ctrl-C (the driver handles it and terminates them at once), and are replaced when one
  dies: the pool is rebuilt on the next submit, and the tasks it lost fail with
  ``BrokenProcessPool`` for the caller to retry.  ``in_process=True`` runs the same tasks in the
  driver, one per :meth:`WorkerPool.wait`, with the same interface.
- :func:`per_process`: state a worker builds once and reuses across tasks (a runner, a simulator).
- :func:`drive`: the driver loop (a window of tasks in flight, each result handed to a callback
  that may queue retries first).
- :func:`remaining`: resume, the units not yet finished.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Container, Hashable, Iterable, Mapping
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from types import TracebackType
from typing import Any, TypeVar

T = TypeVar("T")
H = TypeVar("H")
K = TypeVar("K")

PR_SET_PDEATHSIG = 1  # linux/prctl.h

#: What a worker process holds across tasks (see :func:`per_process`).
_STATE: dict[Hashable, Any] = {}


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


def per_process(key: Hashable, make: Callable[[], T]) -> T:
    """The value this process built for ``key`` (``make()`` on first use, then kept)."""
    if key not in _STATE:
        _STATE[key] = make()
    value: T = _STATE[key]
    return value


def _init_worker(driver: int, env: Mapping[str, str], init: Callable[..., None] | None,
                 initargs: tuple[Any, ...]) -> None:
    die_with_parent(driver)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for k, v in env.items():
        os.environ.setdefault(k, v)
    if init is not None:
        init(*initargs)


class WorkerPool:
    """A pool of ``jobs`` spawned worker processes (or, ``in_process``, the driver itself).

    ``env`` is set (unless already set) in each worker before ``initializer(*initargs)`` runs.
    Use it as a context manager: leaving it with tasks still running waits for them; leaving it
    by ``KeyboardInterrupt`` (Ctrl-C, or SIGTERM through ``ddlc.cli``), or with every task done,
    terminates the workers now (an idle worker's clean exit, its interpreter's teardown, takes
    about 0.6 s under load: nothing is left for it to do).
    """

    def __init__(self, jobs: int, *, env: Mapping[str, str] | None = None,
                 initializer: Callable[..., None] | None = None, initargs: tuple[Any, ...] = (),
                 in_process: bool = False) -> None:
        self.jobs = max(1, jobs)
        self.in_process = in_process
        self._init = (os.getpid(), dict(env or {}), initializer, initargs)
        self._pool: ProcessPoolExecutor | None = None
        self._lazy: dict[Future[Any], tuple[Callable[..., Any], tuple[Any, ...]]] = {}
        self._issued: list[Future[Any]] = []
        self.rebuilt = 0  # pools replaced after a worker died

    def __enter__(self) -> WorkerPool:
        if not self.in_process:
            self._start()
        return self

    def _start(self) -> None:
        driver, env, init, initargs = self._init
        self._pool = ProcessPoolExecutor(self.jobs, mp_context=get_context("spawn"),
                                         initializer=_init_worker, initargs=(driver, env, init, initargs))

    def submit(self, fn: Callable[..., T], /, *args: Any) -> Future[T]:
        """Queue ``fn(*args)``; a pool broken by a dead worker is replaced first."""
        if self.in_process:
            fut: Future[T] = Future()
            self._lazy[fut] = (fn, args)
            return fut
        if self._pool is None:
            raise RuntimeError("WorkerPool.submit outside its with-block")
        self._issued = [f for f in self._issued if not f.done()]
        try:
            fut = self._pool.submit(fn, *args)
        except BrokenProcessPool:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self.rebuilt += 1
            self._start()
            fut = self._pool.submit(fn, *args)
        self._issued.append(fut)
        return fut

    def wait(self, futures: Iterable[Future[T]]) -> list[tuple[Future[T], T | None, BaseException | None]]:
        """At least one finished future of ``futures``: (future, value, exception)."""
        futures = list(futures)
        if self.in_process:
            fut = next((f for f in futures if f in self._lazy), None)
            if fut is not None:
                fn, args = self._lazy.pop(fut)
                try:
                    fut.set_result(fn(*args))
                except Exception as e:  # noqa: BLE001 -- the caller decides (Ctrl-C is not caught)
                    fut.set_exception(e)
            done = [f for f in futures if f.done()]
        else:
            done = list(wait(futures, return_when=FIRST_COMPLETED)[0])
        out: list[tuple[Future[T], T | None, BaseException | None]] = []
        for f in done:
            err = f.exception()
            out.append((f, None if err is not None else f.result(), err))
        return out

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._lazy.clear()
        pool, self._pool = self._pool, None
        if pool is None:
            return
        idle = all(f.done() for f in self._issued)
        self._issued = []
        if idle or (exc_type is not None and issubclass(exc_type, KeyboardInterrupt)):
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join(5)
        else:
            pool.shutdown(wait=True, cancel_futures=True)


def drive(
    tasks: Iterable[T],
    submit: Callable[[T], H],
    wait_any: Callable[[list[H]], Iterable[tuple[H, Any, BaseException | None]]],
    handle: Callable[[T, Any, BaseException | None], Iterable[T]],
    window: int = 64,
) -> None:
    """Run ``tasks`` with at most ``window`` in flight: ``submit(task)`` gives a handle,
    ``wait_any(handles)`` the finished ones, and ``handle(task, value, exception)`` the tasks to
    run next (a retry), ahead of the queue.  An exception ``handle`` raises ends the loop."""
    queue = deque(tasks)
    inflight: dict[H, T] = {}
    while queue or inflight:
        while queue and len(inflight) < window:
            t = queue.popleft()
            inflight[submit(t)] = t
        for h, value, exc in wait_any(list(inflight)):
            again = list(handle(inflight.pop(h), value, exc))
            queue.extendleft(reversed(again))


def remaining(wanted: Iterable[K], done: Container[K]) -> tuple[list[K], int]:
    """Resume: the units of ``wanted`` not in ``done`` (in order), and how many were."""
    wanted = list(wanted)
    todo = [k for k in wanted if k not in done]
    return todo, len(wanted) - len(todo)
