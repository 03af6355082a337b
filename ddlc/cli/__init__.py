"""The ``ddlc`` command line.  Each command lives in its own module and registers on ``app``.

A command runs with only its own module imported (``ddlc reason`` never loads the simulator's,
the analysis' or the language server's imports); ``ddlc --help``, a word that names no command
and shell completion register them all.  ``from ddlc.cli import app`` gives the app with every
command registered.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
from collections.abc import Callable
from typing import Any

from ddlc.errors import DdlcError

#: Command modules, in the order their commands appear in ``ddlc --help``, each with the words
#: it registers at the top level (``sim`` and ``wm`` are groups); importing a module registers
#: its commands on ``app`` / ``sim_app``.  tests/test_cli_lazy.py checks this table against what
#: each module registers.
COMMAND_MODULES: dict[str, tuple[str, ...]] = {
    "lang": ("check", "fmt", "inputs", "dump"),
    "test_cmd": ("test",),
    "convert_cmd": ("convert",),
    "reason_cmd": ("reason", "explain"),
    "trust_cmd": ("whatif", "abduce", "margins"),
    "compile_cmd": ("compile", "interpretations"),
    "analysis_cmd": ("rescore", "audit", "report", "export", "plot"),
    "sim_cmd": ("sim",),  # sim collect
    "run_cmd": ("sim", "engines"),  # sim run, models, scenarios, agents
    "demo": ("demo",),
    "sweep_cmd": ("calibrate", "sweep", "reproduce"),
    "noise_cmd": ("calibrate-noise",),
    "wm_cmd": ("wm",),  # wm train, wm eval
    "lsp_cmd": ("lsp",),
}


#: Commands a plain command line runs without typer (its import is a third of ``ddlc reason``'s
#: start-up): the module whose ``quick(words after the command)`` gives the call to run, or
#: None where typer must read the command line (``--help``, a doubtful value, an error).
QUICK_COMMANDS: dict[str, str] = {"reason": "reasoning"}


def register(word: str | None = None) -> None:
    """Import the command modules that register ``word`` (all of them for None or a word
    no module registers)."""
    names = [m for m, words in COMMAND_MODULES.items() if word in words] or list(COMMAND_MODULES)
    for name in names:
        importlib.import_module(f"ddlc.cli.{name}")


def command_word(argv: list[str]) -> str | None:
    """The command a command line runs (its first word that is no option), or None where the
    whole app must be built: no word, ``--help``, or shell completion."""
    if any(k.startswith("_DDLC_COMPLETE") for k in os.environ):
        return None
    if not argv or argv[0].startswith("-"):
        return None
    return argv[0]


def __getattr__(name: str) -> Any:
    """``app`` and ``sim_app`` with every command registered (for tests and embedding)."""
    if name in ("app", "sim_app"):
        register()
        from ddlc.cli import apps

        return getattr(apps, name)
    raise AttributeError(f"module 'ddlc.cli' has no attribute {name!r}")


def main() -> None:
    """Entry point: runs the app; user errors print one clean line, never a traceback.

    Usage errors keep typer's framed message on a terminal; when stderr is not a terminal
    (a script, a log, CI) they are one ``error:`` line, like every other error.  Once the
    output is flushed and the exit handlers have run, the process leaves without tearing down
    its heap (a large theory takes seconds to free, for nothing)."""
    _exit(_run())


def _run() -> int:
    """Run the command line; the exit code."""
    import gc

    gc.disable()  # the imports build thousands of long-lived objects: nothing for it to free
    argv = sys.argv[1:]
    word = command_word(argv)
    if word in QUICK_COMMANDS:
        task = importlib.import_module(f"ddlc.cli.{QUICK_COMMANDS[word]}").quick(argv[1:])
        if task is not None:
            return _guarded(task)
    register(word)
    return _guarded(_typer_app)


def _typer_app() -> int:
    """Run the typer app; usage errors as typer's framed message or one ``error:`` line."""
    import typer

    from ddlc.cli.apps import app
    from ddlc.cli.output import error

    try:  # typer >= 0.25 carries its own copy of click
        from typer import _click as click
    except ImportError:  # pragma: no cover
        import click  # type: ignore[no-redef]

    try:
        rv = app(standalone_mode=False)
    except click.exceptions.ClickException as e:
        if type(e).__name__ == "NoArgsIsHelpError":  # the help was printed already
            return e.exit_code
        if sys.stderr.isatty():
            from typer import rich_utils

            rich_utils.rich_format_error(e)
        else:
            ctx = getattr(e, "ctx", None)
            where = f"{ctx.command_path}: " if ctx is not None else ""
            hint = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
            error(f"{where}{e.format_message()}{hint}")
        return e.exit_code
    except typer.Abort:
        error("aborted")
        return 1
    return rv if isinstance(rv, int) else 0


def _guarded(task: Callable[[], int | None]) -> int:
    """Run ``task`` (the typer app or a command run without it); user errors as one line."""
    import gc

    from ddlc.cli.output import error

    def _terminate(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # `kill PID` stops a command like Ctrl-C: workers too, logs kept

    signal.signal(signal.SIGTERM, _terminate)
    gc.freeze()  # what the imports built lives as long as the process: never rescanned
    gc.enable()
    try:
        rv = task()
    except DdlcError as e:
        error(str(e))
        return e.exit_code
    except BrokenPipeError:  # ``ddlc ... | head``: the reader has gone; say nothing
        sys.stderr = open(os.devnull, "w")  # noqa: SIM115
        return 1
    except KeyboardInterrupt:
        error("interrupted")
        return 130
    except OSError as e:  # the environment said no (a name too long, a full disk, no permission)
        from ddlc.files import describe_os_error

        error(describe_os_error(e))
        return 1
    except SystemExit as e:  # a command that calls sys.exit itself
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    return rv if isinstance(rv, int) else 0


def _exit(code: int) -> None:
    """Flush the output, run the exit handlers (pools, Ray, temporary files), then leave at
    once: the interpreter's teardown of every object is skipped, nothing else."""
    import atexit

    for stream in (sys.stdout, sys.stderr):
        if stream is None or stream.closed:  # closed by the command (the language server's exit)
            continue
        try:
            stream.flush()
        except (BrokenPipeError, OSError, ValueError):  # the reader has gone: say nothing
            code = code or 1
            try:
                os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
            except (OSError, ValueError):
                pass
    atexit._run_exitfuncs()
    os._exit(code)


__all__ = ["app", "main", "sim_app"]
