"""The one exception type the CLI turns into a clean message (never a traceback)."""

from __future__ import annotations


class DdlcError(Exception):
    """A user-facing error: bad input, a missing file, an impossible request.

    ``where`` is ``path:line`` (or ``path:line:col``) when the error points into a file.
    """

    def __init__(self, message: str, where: str | None = None, exit_code: int = 1) -> None:
        super().__init__(message)
        self.message = message
        self.where = where
        self.exit_code = exit_code

    def __str__(self) -> str:
        return f"{self.where}: {self.message}" if self.where else self.message
