"""The ``ddlc`` command line.  Each command lives in its own module and registers on ``app``."""

from __future__ import annotations

import importlib
import os
import signal
import sys

import typer

from ddlc.cli.app import app, sim_app
from ddlc.errors import DdlcError

#: Command modules, in the order their commands appear in ``ddlc --help``; importing one
#: registers its commands on ``app`` / ``sim_app``.
COMMAND_MODULES = (
    "lang",  # check, fmt, inputs, dump
    "test_cmd",  # test
    "convert_cmd",  # convert
    "reason_cmd",  # reason, explain
    "trust_cmd",  # whatif, abduce, margins
    "compile_cmd",  # compile, interpretations
    "analysis_cmd",  # rescore, audit, report
    "sim_cmd",  # sim collect
    "run_cmd",  # sim run
    "demo",  # demo
    "sweep_cmd",  # calibrate, sweep, reproduce
    "noise_cmd",  # calibrate-noise
    "wm_cmd",  # wm train, wm eval
    "lsp_cmd",  # lsp
)
for _name in COMMAND_MODULES:
    importlib.import_module(f"ddlc.cli.{_name}")


def main() -> None:
    """Entry point: runs the app; user errors print one clean line, never a traceback.

    Usage errors keep typer's framed message on a terminal; when stderr is not a terminal
    (a script, a log, CI) they are one ``error:`` line, like every other error.  Once the
    output is flushed and the exit handlers have run, the process leaves without tearing down
    its heap (a large theory takes seconds to free, for nothing)."""
    _exit(_run())


def _run() -> int:
    """Run the command line; the exit code."""
    from ddlc.cli.output import error

    try:  # typer >= 0.25 carries its own copy of click
        from typer import _click as click
    except ImportError:  # pragma: no cover
        import click  # type: ignore[no-redef]

    def _terminate(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # `kill PID` stops a command like Ctrl-C: workers too, logs kept

    signal.signal(signal.SIGTERM, _terminate)
    try:
        rv = app(standalone_mode=False)
    except DdlcError as e:
        error(str(e))
        return e.exit_code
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
