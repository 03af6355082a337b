"""The ``ddlc`` command line.  Each command lives in its own module and registers on ``app``."""

from __future__ import annotations

import sys

from rich.console import Console

# Command modules: importing one registers its commands.
from ddlc.cli import lang  # noqa: E402,F401  (check, fmt, inputs, dump)
from ddlc.cli import reason_cmd  # noqa: E402,F401  (reason, explain)
from ddlc.cli import compile_cmd  # noqa: E402,F401  (compile)
from ddlc.cli import sim_cmd  # noqa: E402,F401  (sim collect)
from ddlc.cli import run_cmd  # noqa: E402,F401  (sim run, demo)
from ddlc.cli import analysis_cmd  # noqa: E402,F401  (rescore, audit, report)
from ddlc.cli.app import app, sim_app
from ddlc.errors import DdlcError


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
