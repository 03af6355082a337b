"""``python -m ddlc`` (and the ``ddlc`` console script) run the command line.

``ddlc --version`` is answered before the command line is built: it imports nothing else."""

from __future__ import annotations

import sys


def main() -> None:
    """Print the version for ``--version`` alone; otherwise run :func:`ddlc.cli.main`."""
    if sys.argv[1:] == ["--version"]:
        from ddlc import __version__

        sys.stdout.write(f"ddlc {__version__}\n")
        sys.stdout.flush()
        return
    from ddlc.cli import main as cli_main

    cli_main()


if __name__ == "__main__":
    main()
