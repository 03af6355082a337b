"""Name -> factory registries for the pluggable parts (engines, interpretations, models, agents,
scenarios).

Each pluggable kind owns one :class:`Registry` instance in the module that defines the kind (for
example ``ddlc.reason.ENGINES``).  Built-ins register in code; third-party packages add their own
through an entry-point group (``ddlc.interpretations``, ``ddlc.models``, ``ddlc.scenarios``), loaded
lazily the first time the registry is asked.  The CLI takes its choices from :meth:`Registry.names`,
so no command keeps a hand-written list.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any, Generic, NamedTuple, TypeVar

from ddlc.errors import DdlcError

T = TypeVar("T")


class Entry(NamedTuple, Generic[T]):
    """One registered name: the object (a factory or a value), a one-line help, and its origin
    (``"built-in"`` or ``"entry point <module:attr>"``)."""

    name: str
    obj: T
    help: str = ""
    origin: str = "built-in"


class Registry(Generic[T]):
    """Names of one kind of pluggable object, each mapped to a factory (or a value)."""

    def __init__(self, kind: str, group: str | None = None) -> None:
        self.kind = kind
        self.group = group
        self._entries: dict[str, Entry[T]] = {}
        self._loaded_entry_points = group is None

    def register(self, name: str, obj: T | None = None, *, help: str = "", origin: str = "built-in") -> Any:
        """Register ``obj`` under ``name``; without ``obj``, returns a decorator that does."""

        def add(o: T) -> T:
            if name in self._entries and self._entries[name].obj is not o:
                raise ValueError(f"{self.kind} {name!r} is registered twice")
            self._entries[name] = Entry(name, o, help, origin)
            return o

        return add if obj is None else add(obj)

    def _load_entry_points(self) -> None:
        if self._loaded_entry_points:
            return
        self._loaded_entry_points = True
        from importlib.metadata import entry_points  # 20 ms: only for a kind with plug-ins

        for ep in entry_points(group=self.group or ""):
            if ep.name in self._entries:
                continue
            try:
                obj = ep.load()
            except Exception as e:  # a broken plug-in must not break the built-ins
                msg = f"{self.kind} {ep.name!r} from entry point {ep.value} failed to load: {e}"
                raise DdlcError(msg) from e
            doc = (obj.__doc__ or "").strip().split("\n")[0]
            self._entries[ep.name] = Entry(ep.name, obj, doc, f"entry point {ep.value}")

    def __contains__(self, name: object) -> bool:
        self._load_entry_points()
        return name in self._entries

    def __iter__(self) -> Iterator[Entry[T]]:
        self._load_entry_points()
        return iter(sorted(self._entries.values(), key=lambda e: e.name))

    def names(self) -> list[str]:
        """Every registered name, sorted."""
        return [e.name for e in self]

    def entry(self, name: str) -> Entry[T]:
        """The entry for ``name``; an unknown name is a :class:`DdlcError` with a did-you-mean."""
        self._load_entry_points()
        try:
            return self._entries[name]
        except KeyError:
            raise DdlcError(unknown_name(self.kind, name, self.names())) from None

    def get(self, name: str) -> T:
        """The object registered under ``name`` (see :meth:`entry`)."""
        return self.entry(name).obj

    def create(self, name: str, *args: Any, **kwargs: Any) -> Any:
        """Call the factory registered under ``name``."""
        factory: Callable[..., Any] = self.get(name)  # type: ignore[assignment]
        return factory(*args, **kwargs)


def unknown_name(kind: str, name: str, known: list[str]) -> str:
    """``unknown engine 'clingoo' (did you mean 'clingo'?); known: clingo, native``."""
    import difflib  # here: only a misspelt name needs it

    close = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown {kind} {name!r}{hint}; known: {', '.join(known) or 'none'}"
