"""The value classes of ddlc.lang.values behave as the dataclasses they replace.

Each writes its own ``__init__``: its parameters must be the dataclass fields, in order, with
their defaults (``None`` for a field with a default factory, which the ``__init__`` then makes).
Equality, hashing, ``repr``, freezing and pickling are compared with a twin that
``dataclasses.make_dataclass`` generates for the same fields and options.
"""

from __future__ import annotations

import dataclasses
import inspect
import pickle

import pytest

from ddlc.lang import ast
from ddlc.lang.diagnostics import Diagnostic
from ddlc.lang.ground import Declarations, Limits
from ddlc.lang.lawset import Lawset
from ddlc.lang.theory import SourceRef, Theory
from ddlc.lang.values import Value
from ddlc.reason.conclusions import Conclusions, Semantics, Violation
from ddlc.reason.native.slots import Layout

NODES = [c for c in vars(ast).values() if isinstance(c, type) and issubclass(c, Value) and c is not Value]
FROZEN = [SourceRef, Theory, Diagnostic, Limits, Semantics, Violation, Layout]
UNHASHABLE = [Declarations, Conclusions, Lawset]
CLASSES = NODES + FROZEN + UNHASHABLE


def test_every_node_class_is_covered() -> None:
    assert {c.__name__ for c in NODES} >= {"Span", "Const", "Var", "Atom", "Literal", "BodyElem",
                                           "Rule", "Superiority", "Module", "Blank"}


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_init_takes_the_fields_in_order_with_their_defaults(cls: type) -> None:
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    fields = dataclasses.fields(cls)
    assert [p.name for p in params] == [f.name for f in fields]
    for p, f in zip(params, fields, strict=True):
        if f.default is not dataclasses.MISSING:
            assert p.default is f.default, f.name
        elif f.default_factory is not dataclasses.MISSING:
            assert p.default is None, f.name
        else:
            assert p.default is inspect.Parameter.empty, f.name


def _sample(f: dataclasses.Field, i: int) -> object:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return (f.name, i)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_eq_hash_repr_as_the_generated_dataclass(cls: type) -> None:
    fields = dataclasses.fields(cls)
    frozen = cls in FROZEN
    twin = dataclasses.make_dataclass(
        cls.__qualname__,
        [(f.name, object, dataclasses.field(repr=f.repr, compare=f.compare)) for f in fields],
        frozen=frozen, unsafe_hash=cls not in UNHASHABLE and not frozen)
    args = [_sample(f, i) for i, f in enumerate(fields)]
    a, b, t = cls(*args), cls(**{f.name: v for f, v in zip(fields, args, strict=True)}), twin(*args)
    assert a == b and not (a != b) and repr(a) == repr(t)
    assert dataclasses.replace(a) == a and dataclasses.fields(a) == fields
    if cls in UNHASHABLE:
        with pytest.raises(TypeError):
            hash(a)
    else:
        assert hash(a) == hash(b) == hash(t)
    for k, f in enumerate(fields):  # a changed field: unequal where it is compared
        other = list(args)
        other[k] = ("changed", k) if f.name != "ambiguity" else "propagation"
        assert (cls(*other) == a) is (not f.compare), f.name
    assert (a == object()) is False
    if frozen:
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(a, fields[0].name, 1)
        with pytest.raises(dataclasses.FrozenInstanceError):
            delattr(a, fields[0].name)
    if cls not in (Conclusions, Lawset):  # (their sample fields are not all picklable)
        assert pickle.loads(pickle.dumps(a)) == a


def test_semantics_refuses_an_unknown_ambiguity() -> None:
    with pytest.raises(ValueError, match="ambiguity must be"):
        Semantics("sceptical")
