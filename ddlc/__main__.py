"""``python -m ddlc`` runs the command line."""

from ddlc.cli import main

main()
