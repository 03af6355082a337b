"""Value classes that are dataclasses without the functions ``dataclass`` compiles at import.

``dataclass`` writes a class's ``__init__``, ``__eq__``, ``__hash__``, ``__repr__`` (frozen: also
``__setattr__`` and ``__delattr__``) as source text and compiles each with ``exec`` when the class
is made: 0.3 to 1 ms a class in every process, about 13 ms of each ``ddlc reason`` for the
classes of the language and the reasoner.  :func:`value` makes the same dataclass (``fields``,
``replace``, ``asdict`` work as before) from a class that writes its ``__init__`` itself (compiled
once, into the module's bytecode) and inherits the other methods from :class:`Value`, written
once here: they behave as the generated ones (equality and hash over the compared fields, the
``repr`` of the fields with ``repr=True``).  tests/test_values.py checks each class's
``__init__`` against its fields.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import FrozenInstanceError, dataclass, fields
from operator import attrgetter
from typing import Any, TypeVar

T = TypeVar("T", bound=type)


class Value:
    """The base of :func:`value` classes: ``==``, ``hash`` and ``repr`` as ``dataclass`` makes them."""

    __slots__ = ()
    #: the values of the compared fields, as a tuple (set by :func:`value`)
    _key: Callable[[Any], tuple[Any, ...]]

    def __eq__(self, other: object) -> bool:
        if other.__class__ is self.__class__:
            return self._key(self) == self._key(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._key(self))

    def __repr__(self) -> str:
        shown = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in fields(self) if f.repr)  # type: ignore[arg-type]
        return f"{type(self).__qualname__}({shown})"


def _frozen_setattr(self: object, name: str, value: object) -> None:
    raise FrozenInstanceError(f"cannot assign to field {name!r}")


def _frozen_delattr(self: object, name: str) -> None:
    raise FrozenInstanceError(f"cannot delete field {name!r}")


def _reduce(self: Value) -> tuple[type, tuple[Any, ...]]:
    """Pickle a frozen value as its class called with its fields (its own ``__setattr__``
    refuses the attribute-by-attribute restore)."""
    return type(self), tuple(getattr(self, f.name) for f in fields(self))  # type: ignore[arg-type]


def assign(obj: object, **values: object) -> None:
    """Set the fields of a frozen value (its ``__init__``), past its ``__setattr__``."""
    put = object.__setattr__
    for name, v in values.items():
        put(obj, name, v)


def value(*, frozen: bool = False, hashable: bool = True, slots: bool = False) -> Callable[[T], T]:
    """A class decorator: ``dataclass(init=False, repr=False, eq=False, slots=slots)`` of a
    :class:`Value` subclass that defines ``__init__``, then equality and hashing over its
    compared fields (unhashable with ``hashable=False``, as a plain ``@dataclass``), and with
    ``frozen`` assignment refused as a frozen dataclass refuses it (``__init__`` then sets the
    fields with :func:`assign`)."""

    def make(cls: T) -> T:
        cls = dataclass(init=False, repr=False, eq=False, slots=slots)(cls)
        compared = [f.name for f in fields(cls) if f.compare]  # (no field here sets hash=)
        if len(compared) > 1:
            key = attrgetter(*compared)
        elif compared:
            one = attrgetter(compared[0])

            def key(obj: object) -> tuple[Any, ...]:
                return (one(obj),)
        else:
            def key(obj: object) -> tuple[Any, ...]:
                return ()
        cls._key = staticmethod(key)  # type: ignore[attr-defined]
        if not hashable:
            cls.__hash__ = None  # type: ignore[assignment]
        if frozen:
            cls.__setattr__ = _frozen_setattr  # type: ignore[assignment]
            cls.__delattr__ = _frozen_delattr  # type: ignore[assignment]
            cls.__reduce__ = _reduce  # type: ignore[assignment]
        return cls

    return make
