"""One declarative reader for every settings file: profiles, device files, render styles.

A settings schema is a table: key -> :class:`Field`. A field knows its type, its bounds and
how to say what to write; the *default* is written once, in the frozen dataclass the section
builds (a key left out is simply not passed to it). Every error is one line of the form

    FILE: dotted.key: what to write, got VALUE

e.g. ``a4-cutter.yaml: tabs.width: must be greater than 0 and at most 200 mm, got 0 mm``, or
``--set tabs.width: ...`` when the value came from the command line.

The rules, the same in every file:

- unknown keys are refused, with "did you mean" when a known key is close;
- choices (enums) are case-insensitive and read as their canonical spelling
  (``EXACT`` -> ``exact``, ``HPGL`` -> ``hpgl``, ``esc enq`` -> ``ESC ENQ``);
- every number is finite and inside [lo, hi] (``hi`` is required: no unbounded number);
- lengths accept units ('5mm', '0.2in'; bare numbers are mm), durations accept 's' and 'ms'.

No new dependency: pydantic or msgspec would give types, but not our bounds-with-units,
the 'did you mean' on every key nor the ``--set`` origin in the message; this is ~300 lines.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from ..errors import ConfigError
from ..units import parse_length

#: texts (names, paths, descriptions) longer than this are not settings
MAX_TEXT = 4096


def shown(v) -> str:
    """A value for an error message, never longer than a line."""
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _num(v: float) -> str:
    return f"{v:g}"


@dataclass(frozen=True)
class Key:
    """Where a value sits: the file and the dotted key, or the command-line option that set it.

    source : the file ('profiles/a4-print.yaml'), '--set', or '' (no file known)
    path : the dotted key's parts, ('tabs', 'width')
    origin : dotted key -> what to name instead ('--set tabs.width', '--faces 600')
    """

    source: str
    path: tuple[str, ...] = ()
    origin: Mapping[str, str] = field(default_factory=dict, compare=False)

    @classmethod
    def parse(cls, where: str) -> Key:
        """'FILE: a.b' -> Key('FILE', ('a', 'b')); 'a.b' -> Key('', ('a', 'b'))."""
        source, sep, dotted = where.rpartition(": ")
        return cls(source if sep else "", tuple(p for p in dotted.split(".") if p))

    @property
    def dotted(self) -> str:
        return ".".join(self.path)

    def child(self, name) -> Key:
        return Key(self.source, self.path + (str(name),), self.origin)

    def item(self, i: int) -> Key:
        """The i-th item of a list: 'frame.inset[1]'."""
        last = self.path[-1] if self.path else ""
        return Key(self.source, self.path[:-1] + (f"{last}[{i}]",), self.origin)

    def __str__(self) -> str:
        dotted = self.dotted
        for i in range(len(self.path), 0, -1):
            # a value inside what an option set is named by the option: '--set paper.margins[3]'
            prefix = ".".join(self.path[:i]).split("[")[0]
            named = self.origin.get(prefix)
            if named:
                return named if prefix == dotted else named + dotted[len(prefix):]
        if not dotted:
            return self.source or "(settings)"
        return f"{self.source}: {dotted}" if self.source else dotted

    def error(self, what: str) -> ConfigError:
        """The one-line error: 'FILE: dotted.key: what'."""
        return ConfigError(f"{self}: {what}")


class Field:
    """One key's type: ``read(value, key)`` returns the checked value or raises ``key.error``."""

    def read(self, value, key: Key):  # pragma: no cover - every field overrides it
        raise NotImplementedError


@dataclass(frozen=True)
class Bool(Field):
    def read(self, value, key):
        if not isinstance(value, bool):
            raise key.error(f"expected true or false, got {shown(value)}")
        return value


@dataclass(frozen=True)
class Int(Field):
    """A whole number in [lo, hi]."""

    lo: int
    hi: int
    unit: str = ""

    def read(self, value, key):
        where = f"a whole number between {self.lo} and {self.hi}{self.unit}"
        if isinstance(value, bool) or not isinstance(value, int):
            raise key.error(f"expected {where}, got {shown(value)}")
        if not self.lo <= value <= self.hi:
            what = "too large" if value > self.hi else "negative" if value < 0 <= self.lo else "too small"
            raise key.error(f"{what}: must be {where}, got {shown(value)}")
        return value


def _bounds(lo: float, hi: float, above: bool, unit: str) -> str:
    if above:
        return f"greater than {_num(lo)}{unit} and at most {_num(hi)}{unit}"
    return f"between {_num(lo)} and {_num(hi)}{unit}"


def _in_range(v: float, lo: float, hi: float, above: bool, unit: str, key: Key, raw) -> float:
    bounds = _bounds(lo, hi, above, unit)
    if not math.isfinite(v):
        raise key.error(f"must be a finite number {bounds}, got {shown(raw)}")
    if v > hi:
        raise key.error(f"too large: must be {bounds}, got {_num(v)}{unit}")
    if v < lo or (above and v == lo):
        what = "negative" if v < 0 <= lo else "too small"
        raise key.error(f"{what}: must be {bounds}, got {_num(v)}{unit}")
    return v


@dataclass(frozen=True)
class Number(Field):
    """A finite real number in [lo, hi] (``above``: strictly greater than lo).

    seconds : also read '5s' and '20ms' (a duration, in seconds)
    """

    lo: float
    hi: float
    above: bool = False
    unit: str = ""
    seconds: bool = False

    def read(self, value, key):
        raw = value
        if self.seconds and isinstance(value, str):
            value = _duration(value, key, self)
        elif isinstance(value, str) and _NUMBER.match(value):
            value = float(value)        # YAML 1.1 reads 1e-3 (no dot) as text: it is a number
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            what = "a number of seconds" if self.seconds else "a number"
            raise key.error(f"expected {what} {_bounds(self.lo, self.hi, self.above, self.unit)}, "
                            f"got {shown(raw)}")
        return _in_range(float(value), self.lo, self.hi, self.above, self.unit, key, raw)


_NUMBER = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*$")
_DURATION = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(ms|s)?\s*$")


def _duration(text: str, key: Key, spec: Number):
    m = _DURATION.match(text.lower())
    if not m:
        raise key.error(f"expected a duration such as 5s or 20ms "
                        f"{_bounds(spec.lo, spec.hi, spec.above, ' s')}, got {shown(text)}")
    v = float(m.group(1))
    return v / 1000.0 if m.group(2) == "ms" else v


@dataclass(frozen=True)
class Length(Field):
    """A length in mm, in [lo, hi] mm (``above``: strictly greater than lo); units accepted."""

    lo: float
    hi: float
    above: bool = False

    def read(self, value, key):
        mm = parse_length(value, where=str(key))
        return _in_range(mm, self.lo, self.hi, self.above, " mm", key, value)


@dataclass(frozen=True)
class Choice(Field):
    """One of `options`, compared case-insensitively (and numbers by value); returns the
    option's canonical spelling, or ``mapping[option]`` when a mapping is given."""

    options: tuple
    mapping: Mapping | None = None

    def read(self, value, key):
        for option in self.options:
            if _same(value, option):
                return self.mapping[option] if self.mapping is not None else option
        names = [str(o) for o in self.options]
        near = (difflib.get_close_matches(value.lower(), [n.lower() for n in names], n=1, cutoff=0.6)
                if isinstance(value, str) else [])
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise key.error(f"expected one of {', '.join(names)}, got {shown(value)}{hint}")


def _same(value, option) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(option, str):
        return isinstance(value, str) and value.strip().lower() == option.lower()
    return isinstance(value, (int, float)) and value == option


@dataclass(frozen=True)
class Text(Field):
    """A text of at most `max_len` characters; ``scalars`` also takes numbers (a name '2024')."""

    what: str = "a text"
    max_len: int = MAX_TEXT
    scalars: bool = False

    def read(self, value, key):
        ok = isinstance(value, str) or (self.scalars and isinstance(value, (int, float))
                                        and not isinstance(value, bool))
        if not ok or len(str(value)) > self.max_len:
            raise key.error(f"expected {self.what} (at most {self.max_len} characters), got {shown(value)}")
        return str(value)


@dataclass(frozen=True)
class Maybe(Field):
    """`inner`, or null (None)."""

    inner: Field

    def read(self, value, key):
        return None if value is None else self.inner.read(value, key)


@dataclass(frozen=True)
class ListOf(Field):
    """A list of `item`s, between `min_len` and `max_len` long (``single``: one bare item is a
    list of one)."""

    item: Field
    what: str
    min_len: int = 0
    max_len: int = 100
    single: bool = False

    def read(self, value, key):
        if self.single and not isinstance(value, (list, dict)) and value is not None:
            value = [value]
        if not isinstance(value, list) or not self.min_len <= len(value) <= self.max_len:
            n = (f"{self.min_len}" if self.min_len == self.max_len
                 else f"{self.min_len} to {self.max_len}")
            raise key.error(f"expected {self.what} ({n} items), got {shown(value)}")
        return tuple(self.item.read(v, key.item(i)) for i, v in enumerate(value))


@dataclass(frozen=True)
class Custom(Field):
    """A key whose reading is a named function ``fn(value, key) -> value`` (paper sizes,
    colours, command strings): still one line, still ``key.error``."""

    fn: Callable

    def read(self, value, key):
        return self.fn(value, key)


@dataclass(frozen=True)
class Section(Field):
    """A mapping of known keys. Reads to ``build(given, key)``: `given` holds the keys present,
    each read by its field (a key left out takes the default of what `build` makes).

    fields : key -> Field
    build : (given dict, Key) -> value; None returns the dict
    """

    fields: Mapping[str, Field]
    build: Callable | None = None

    def read(self, value, key):
        given = read_mapping(self.fields, value, key)
        return self.build(given, key) if self.build is not None else given


def of(cls) -> Callable:
    """A Section build that makes ``cls(**given)``: defaults stay in the dataclass."""
    return lambda given, key: cls(**given)


def read_mapping(fields: Mapping[str, Field], value, key: Key) -> dict:
    """Check every key of `value` against `fields`; the read values of the keys present."""
    if value is None:
        value = {}
    if not isinstance(value, dict):
        raise key.error(f"expected a mapping of keys (key: value), got {type(value).__name__} {shown(value)}")
    for k in value:
        if k not in fields:
            raise unknown_key(key.child(k), fields)
    return {k: fields[k].read(v, key.child(k)) for k, v in value.items()}


def unknown_key(key: Key, known) -> ConfigError:
    """'FILE: a.b: unknown key (did you mean 'c'?)', else the known keys listed."""
    name = key.path[-1] if key.path else ""
    near = difflib.get_close_matches(name.replace("-", "_").lower(), list(known), n=1, cutoff=0.7)
    hint = f" (did you mean {near[0]!r}?)" if near else f"; known keys: {', '.join(known)}"
    return key.error(f"unknown key{hint}")
