"""Configurations checked once: built from mappings and checked by their field annotations.

Every configuration in hapdata is a frozen dataclass with a docstring per field. What a
field may hold is said once, in its annotation, and this module reads the annotations, so
no configuration writes its own type checks:

- :func:`check_fields` (called first thing in ``__post_init__``) checks every field against
  its annotation and number checks, and normalises it in place (an ``int`` given for a
  ``float`` becomes a ``float``, a list for a ``tuple`` a tuple, a string for a ``Path`` a
  ``Path``). Checks between fields (one budget of two must be on, ``low ≤ high`` of two
  fields) stay in ``__post_init__``, after it.
- :func:`from_mapping` builds a configuration from a parsed JSON/TOML/YAML mapping: nested
  tables become nested dataclasses, an unknown or missing key is an error naming the key
  and the file.
- :func:`to_mapping` is its inverse: a JSON/TOML-able dict (tuples as lists, paths as
  strings).
- :func:`check_value` checks one function argument the same way.

Annotations understood: ``bool``, ``int``, ``float`` (finite), ``str``, ``Path``,
``Literal[...]``, ``tuple[X, ...]`` and ``tuple[X, Y]``, ``dict[str, X]``, unions (``X |
None``), nested dataclasses and ``Annotated[X, check, ...]``; anything else is passed through
unchecked. ``bool`` is never an ``int`` here, nor an ``int`` a ``bool``.

The number checks are one family, declared in the annotation::

    bias: Annotated[float, in_range(0, 1)] = 0.0
    epochs: PositiveInt = 80               # the aliases below name the common ones

Errors are :class:`~hapdata.errors.ConfigFieldError` (a
:class:`~hapdata.errors.ConfigError`, itself a ``ValueError``), one line:
``SynthConfig.expert: expected one of 'rrtstar', 'grid', got 'astar'``, or from a file
``recipe.toml: synth.people.group_probability: expected a number in [0, 1], got 2``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, Self, TypeVar, Union

from hapdata.errors import ConfigError, ConfigFieldError

ConfigT = TypeVar("ConfigT")


# --- the number checks ---------------------------------------------------------------------


class Check:
    """A condition on a (normalised) value, and the words that say it.

    ``words`` completes "expected ...": ``{noun}`` in it is replaced by what the annotation
    holds ("a number", "an integer", "a list"). The repr is the class's name, so an
    annotation reads (and the API reference links) ``Annotated[float, hapdata.config.Check]``;
    the field's docstring and the error messages say the bound in words.
    """

    __slots__ = ("test", "words")

    def __init__(self, test: Callable[[Any], bool], words: str) -> None:
        self.test = test
        self.words = words

    def expects(self, noun: str) -> str:
        return self.words.replace("{noun}", noun)

    def __repr__(self) -> str:
        # Not the words: the API reference parses an annotation's repr as names to link.
        return "hapdata.config.Check"


def _num(x: float) -> str:
    return f"{x:g}"


def at_least(low: float) -> Check:
    """``value ≥ low``."""
    return Check(lambda v: v >= low, f"{{noun}} ≥ {_num(low)}")


def greater_than(low: float) -> Check:
    """``value > low``."""
    return Check(lambda v: v > low, f"{{noun}} > {_num(low)}")


def in_range(low: float, high: float, *, low_open: bool = False,
             high_open: bool = False) -> Check:
    """``low ≤ value ≤ high``; ``low_open`` / ``high_open`` leave out that end."""
    def test(v: float) -> bool:
        return (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    left = "(" if low_open else "["
    right = ")" if high_open else "]"
    return Check(test, f"{{noun}} in {left}{_num(low)}, {_num(high)}{right}")


def one_of(values: Iterable[Any]) -> Check:
    """``value`` is one of ``values`` (for names kept in a tuple elsewhere)."""
    allowed = tuple(values)
    return Check(lambda v: v in allowed, "one of " + ", ".join(repr(a) for a in allowed))


increasing = Check(lambda v: all(a <= b for a, b in itertools.pairwise(v)),
                   "{noun} in increasing order ([low, high])")
"""A tuple whose items do not decrease (a ``[low, high]`` range)."""

positive = greater_than(0)
non_negative = at_least(0)
fraction = in_range(0, 1)

Positive = Annotated[float, positive]
"""A finite number > 0."""
NonNegative = Annotated[float, non_negative]
"""A finite number ≥ 0."""
Fraction = Annotated[float, fraction]
"""A finite number in [0, 1] (a probability, a share)."""
PositiveInt = Annotated[int, at_least(1)]
"""An integer ≥ 1."""
NonNegativeInt = Annotated[int, at_least(0)]
"""An integer ≥ 0."""


# --- checking one value against an annotation ----------------------------------------------


class _Bad(Exception):  # noqa: N818 - internal signal, never escapes this module
    """A value does not fit; ``where`` is the position inside the field (``[1]``, ``.a``)."""

    def __init__(self, reason: str, where: str = "") -> None:
        self.reason = reason
        self.where = where
        super().__init__(reason)


def _noun(hint: Any) -> str:
    """What a value of ``hint`` is, in words ("an integer", "a list of 2 items")."""
    origin = typing.get_origin(hint)
    if origin is Annotated:
        base, *checks = typing.get_args(hint)
        noun = _noun(base)
        for check in checks:
            if isinstance(check, Check):
                noun = check.expects(noun)
        return noun
    if hint is bool:
        return "true or false"
    if hint is int:
        return "an integer"
    if hint is float:
        return "a number"
    if hint is str:
        return "a string"
    if hint is Path:
        return "a path"
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(hint))
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_plural(_noun(args[0]))}"
        same = all(a == args[0] for a in args)
        return f"a list of {len(args)} {_plural(_noun(args[0])) if same else 'items'}"
    if origin is dict:
        return "a table"
    if origin in (Union, types.UnionType):
        return " or ".join("none" if a is type(None) else _noun(a)
                           for a in typing.get_args(hint))
    if dataclasses.is_dataclass(hint):
        name = hint.__name__ if isinstance(hint, type) else "table"
        return f"{'an' if name[0] in 'AEIOU' else 'a'} {name}"
    return "a value"


def _plural(noun: str) -> str:
    """"a number > 0" -> "numbers > 0"; nouns without an article -> "items"."""
    for article in ("a ", "an "):
        if noun.startswith(article):
            word, _, rest = noun[len(article):].partition(" ")
            return f"{word}s {rest}".rstrip()
    return "items"


def _fail(hint: Any, value: Any) -> _Bad:
    return _Bad(f"expected {_noun(hint)}, got {value!r}")


Converter = Callable[[Any], Any]
"""Checks one value against an annotation and returns it normalised (raises ``_Bad``)."""

_CONVERTERS: dict[Any, Converter] = {}
"""One converter per annotation, built once: a configuration is checked on every
construction (``dataclasses.replace`` too), so the annotation is read only the first time."""


def _convert(value: Any, hint: Any) -> Any:
    """``value`` checked against ``hint`` and normalised; raises ``_Bad``."""
    return _converter(hint)(value)


def _converter(hint: Any) -> Converter:
    try:
        cached = _CONVERTERS.get(hint)
    except TypeError:  # an unhashable annotation: build it each time
        return _build_converter(hint)
    if cached is None:
        cached = _CONVERTERS[hint] = _build_converter(hint)
    return cached


def _build_converter(hint: Any) -> Converter:
    origin = typing.get_origin(hint)
    if origin is Annotated:
        return _annotated(hint)
    if hint is bool:
        def to_bool(v: Any) -> Any:
            if not isinstance(v, bool):
                raise _fail(hint, v)
            return v
        return to_bool
    if hint is int:
        def to_int(v: Any) -> Any:
            if isinstance(v, bool) or not isinstance(v, int):
                raise _fail(hint, v)
            return v
        return to_int
    if hint is float:
        def to_float(v: Any) -> Any:
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise _fail(hint, v)
            if not math.isfinite(v):
                raise _Bad(f"expected a finite number, got {v!r}")
            return v if type(v) is float else float(v)
        return to_float
    if hint is str:
        def to_str(v: Any) -> Any:
            if not isinstance(v, str):
                raise _fail(hint, v)
            return v
        return to_str
    if hint is Path:
        def to_path(v: Any) -> Any:
            if isinstance(v, Path):
                return v
            if not isinstance(v, str):
                raise _fail(hint, v)
            return Path(v)
        return to_path
    if origin is Literal:
        allowed = typing.get_args(hint)

        def to_literal(v: Any) -> Any:
            # type(a) is type(v): True == 1 and 1.0 == 1, but neither is the literal 1.
            for a in allowed:
                if type(a) is type(v) and a == v:
                    return v
            raise _fail(hint, v)
        return to_literal
    if origin is tuple:
        return _tuple(hint)
    if origin is dict:
        return _dict(hint)
    if origin in (Union, types.UnionType):
        return _union(hint)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        def to_instance(v: Any) -> Any:
            if not isinstance(v, hint):
                raise _fail(hint, v)
            return v
        return to_instance
    return lambda v: v


def _annotated(hint: Any) -> Converter:
    base, *extras = typing.get_args(hint)
    convert = _converter(base)
    checks: list[tuple[Check, str]] = []
    noun = _noun(base)
    for check in extras:
        if isinstance(check, Check):
            noun = check.expects(noun)
            checks.append((check, noun))

    def to_checked(v: Any) -> Any:
        try:
            out = convert(v)
        except _Bad as exc:
            if exc.where:  # an item of a list or table: its own reason is the clearest
                raise
            raise _fail(hint, v) from None
        for check, words in checks:
            if not check.test(out):
                raise _Bad(f"expected {words}, got {v!r}")
        return out
    return to_checked


def _tuple(hint: Any) -> Converter:
    args = typing.get_args(hint)
    variadic = len(args) == 2 and args[1] is Ellipsis
    items = [_converter(a) for a in (args[:1] if variadic else args)]

    def to_tuple(v: Any) -> Any:
        if not isinstance(v, list | tuple) or (not variadic and len(v) != len(items)):
            raise _fail(hint, v)
        out = []
        for i, item in enumerate(v):
            try:
                out.append((items[0] if variadic else items[i])(item))
            except _Bad as exc:
                raise _Bad(exc.reason, f"[{i}]{exc.where}") from None
        return tuple(out)
    return to_tuple


def _dict(hint: Any) -> Converter:
    key_hint, value_hint = typing.get_args(hint)
    keys, values = _converter(key_hint), _converter(value_hint)

    def to_dict(v: Any) -> Any:
        if not isinstance(v, Mapping):
            raise _fail(hint, v)
        out = {}
        for key, item in v.items():
            try:
                k = keys(key)
            except _Bad as exc:
                raise _Bad(f"a key: {exc.reason}") from None
            try:
                out[k] = values(item)
            except _Bad as exc:
                raise _Bad(exc.reason, f".{key}{exc.where}") from None
        return out
    return to_dict


def _union(hint: Any) -> Converter:
    args = typing.get_args(hint)
    optional = type(None) in args
    inner = [_converter(a) for a in args if a is not type(None)]

    def to_union(v: Any) -> Any:
        if v is None:
            if optional:
                return None
            raise _fail(hint, v)
        if len(inner) == 1:  # X | None: the reason of X itself is the clearest
            return inner[0](v)
        for convert in inner:
            try:
                return convert(v)
            except _Bad:
                continue
        raise _fail(hint, v)
    return to_union


_HINTS: dict[type, tuple[tuple[dataclasses.Field[Any], Any], ...]] = {}
"""Resolved annotations per class (resolving them takes far longer than checking)."""


def _hints(cls: type) -> tuple[tuple[dataclasses.Field[Any], Any], ...]:
    """The init fields of a dataclass with their resolved annotations (extras kept)."""
    cached = _HINTS.get(cls)
    if cached is None:
        try:
            hints = typing.get_type_hints(cls, include_extras=True)
        except NameError as exc:  # a name only imported under TYPE_CHECKING
            raise TypeError(f"{cls.__name__}: cannot resolve its field annotations: "
                            f"{exc}") from exc
        cached = tuple((f, hints[f.name]) for f in dataclasses.fields(cls) if f.init)
        _HINTS[cls] = cached
    return cached


# --- the public functions ------------------------------------------------------------------


def check_fields(obj: Any) -> None:
    """Check every field of the dataclass instance ``obj`` against its annotation; normalise
    it in place (frozen dataclasses too). Call it first in ``__post_init__``.

    Raises :class:`ConfigFieldError` naming ``Class.field`` and what was expected.
    """
    cls = type(obj)
    converters = _FIELD_CONVERTERS.get(cls)
    if converters is None:
        converters = _FIELD_CONVERTERS[cls] = tuple((f.name, _converter(hint))
                                                    for f, hint in _hints(cls))
    for name, convert in converters:
        value = getattr(obj, name)
        try:
            out = convert(value)
        except _Bad as exc:
            raise ConfigFieldError(name + exc.where, exc.reason, cls.__name__) from None
        if out is not value:
            object.__setattr__(obj, name, out)


_FIELD_CONVERTERS: dict[type, tuple[tuple[str, Converter], ...]] = {}
"""The converters of a class's fields, in field order."""


def check_value(name: str, value: Any, hint: Any) -> Any:
    """One value (a function's argument) checked against an annotation, the way
    :func:`check_fields` checks a field; returns it normalised. Raises
    :class:`ConfigFieldError` naming ``name``: ``seed: expected an integer ≥ 0, got -1``."""
    try:
        return _convert(value, hint)
    except _Bad as exc:
        raise ConfigFieldError(name + exc.where, exc.reason) from None


def _required(f: dataclasses.Field[Any]) -> bool:
    return f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


def from_mapping(cls: type[ConfigT], data: object, *, source: str | Path | None = None,
                 name: str | None = None) -> ConfigT:
    """An instance of the dataclass ``cls`` from a parsed mapping, checked.

    Nested dataclass fields are read from nested mappings, lists become tuples. Unknown and
    missing keys, wrong types and failed checks raise :class:`ConfigError` /
    :class:`ConfigFieldError`, one line, that start with ``source`` (the file) when given,
    and name the key by its path from the file's top: ``name`` is what the mapping itself is
    called there (``"synth"`` for a ``[synth]`` table; by default the class name when no
    ``source`` is given and nothing when one is, i.e. the file's top level).
    """
    path = (cls.__name__ if source is None else "") if name is None else name
    head = "" if source is None else f"{source}: "
    return _build(cls, data, path, head)


def _build(cls: type[ConfigT], data: object, path: str, head: str) -> ConfigT:
    if not isinstance(data, Mapping):
        what = f"{path}: " if path else ""
        raise ConfigError(f"{head}{what}expected a table, got {data!r}")
    fields = _hints(cls)
    names = {f.name for f, _ in fields}
    within = f" in {path}" if path else ""
    for key in data:
        if key not in names:
            raise ConfigError(f"{head}unknown key {key!r}{within} "
                              f"(known: {', '.join(sorted(names))})")
    kwargs: dict[str, Any] = {}
    for f, hint in fields:
        if f.name not in data:
            if _required(f):
                raise ConfigError(f"{head}missing key {f.name!r}{within}")
            continue
        value = data[f.name]
        nested = _nested_class(hint)
        if nested is not None and isinstance(value, Mapping):
            value = _build(nested, value, _join(path, f.name), head)
        elif nested is not None and value is not None and not isinstance(value, nested):
            raise ConfigFieldError(f.name, f"expected a table, got {value!r}", path,
                                   head.removesuffix(": ") or None)
        kwargs[f.name] = value
    try:
        return cls(**kwargs)
    except ConfigFieldError as exc:
        if exc.owner != cls.__name__:
            raise
        raise ConfigFieldError(exc.field, exc.reason, path, head.removesuffix(": ") or None
                               ) from None
    except ConfigError as exc:
        if not head and not path:
            raise
        prefix = head + (f"{path}: " if path and path != cls.__name__ else "")
        raise ConfigError(f"{prefix}{exc}") from exc


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _nested_class(hint: Any) -> type | None:
    """The dataclass a field holds (through ``Annotated`` and ``| None``), if any."""
    origin = typing.get_origin(hint)
    if origin is Annotated:
        return _nested_class(typing.get_args(hint)[0])
    if origin in (Union, types.UnionType):
        classes = [c for a in typing.get_args(hint) if (c := _nested_class(a)) is not None]
        return classes[0] if len(classes) == 1 else None
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return hint
    return None


def to_mapping(obj: Any) -> Any:
    """A JSON/TOML-able form of a configuration (the inverse of :func:`from_mapping`):
    dataclasses as dicts of their init fields, tuples as lists, paths as strings."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_mapping(getattr(obj, f.name)) for f, _ in _hints(type(obj))}
    if isinstance(obj, tuple | list):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, Mapping):
        return {k: to_mapping(v) for k, v in obj.items()}
    if isinstance(obj, Path):
        return str(obj)
    return obj


class Checked:
    """What a configuration dataclass shares: checked by its annotations when built
    (:func:`check_fields`), ``to_dict`` (:func:`to_mapping`) and ``from_dict``
    (:func:`from_mapping`, an error naming the bad field). Subclass it with
    ``@dataclass(frozen=True)``."""

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: object) -> Self:
        return from_mapping(cls, data)
