"""The log layer's error: a record that does not follow the episode format."""

from __future__ import annotations


class SchemaError(ValueError):
    """A record that does not follow ``ddlc.episode/2`` (or ``/1``); ``path`` is the JSON path at fault."""

    def __init__(self, message: str, path: str = "") -> None:
        super().__init__(f"{path}: {message}" if path else message)
        self.path = path
        self.detail = message
