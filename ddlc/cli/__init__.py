"""The ``ddlc`` command line.  Each command lives in its own module and registers on ``app``."""

from __future__ import annotations

import importlib
import sys

from rich.console import Console

from ddlc.cli.app import app, sim_app
from ddlc.errors import DdlcError

#: Command modules, in the order their commands appear in ``ddlc --help``; importing one
#: registers its commands on ``app`` / ``sim_app``.
COMMAND_MODULES = (
    "lang",  # check, fmt, inputs, dump
    "reason_cmd",  # reason, explain
    "compile_cmd",  # compile, interpretations
    "analysis_cmd",  # rescore, audit, report
    "sim_cmd",  # sim collect
    "run_cmd",  # sim run, demo
    "wm_cmd",  # wm train, wm eval
)
for _name in COMMAND_MODULES:
    importlib.import_module(f"ddlc.cli.{_name}")


def main() -> None:
    """Entry point: runs the app; user errors print one clean message, never a traceback."""
    try:
        app()
    except DdlcError as e:
        Console(stderr=True).print(f"error: {e}", highlight=False, markup=False)
        sys.exit(e.exit_code)
    except KeyboardInterrupt:
        Console(stderr=True).print("interrupted")
        sys.exit(130)


__all__ = ["app", "main", "sim_app"]
