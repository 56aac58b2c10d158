"""Strict loading of typed dataclass configs from dicts and YAML files: types, finite
ranges with units, and one guarded reader for every YAML and JSON file the package opens."""

from __future__ import annotations

import dataclasses
import json
import math
import reprlib
import types
import typing
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

from lim2n.errors import InputError

T = TypeVar("T")


class ConfigError(InputError):
    """A config file or dict does not match the dataclass it is loaded into."""


@dataclasses.dataclass(frozen=True)
class Range:
    """The values a numeric config field may take, and its unit, for messages."""

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    unit: str = ""
    finite: bool = True
    """False lets ``inf`` through (a limit that may be switched off); NaN never passes."""

    def describe(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        parts = []
        for op, bound in ((">=", self.ge), (">", self.gt), ("<=", self.le), ("<", self.lt)):
            if bound is not None:
                parts.append(f"{op} {_show(bound)}{unit}")
        return " and ".join(parts) if parts else "a finite number"

    def problem(self, value: float | int) -> str | None:
        """Why ``value`` is out of this range, or None."""
        if isinstance(value, float) and (math.isnan(value) or (self.finite and math.isinf(value))):
            return f"{value!r} is not a finite number; it must be {self.describe()}"
        ok = (
            (self.ge is None or value >= self.ge)
            and (self.gt is None or value > self.gt)
            and (self.le is None or value <= self.le)
            and (self.lt is None or value < self.lt)
        )
        return None if ok else f"{_show(value)} is out of range; it must be {self.describe()}"


def _show(x: float | int) -> str:
    """A number for a message: integers as integers (a huge one by its digits), floats short."""
    if isinstance(x, int):
        if x.bit_length() <= 64:
            return str(x)
        # str() of an int over 4,300 digits raises; the bit length tells the size.
        return f"an integer of about {int(x.bit_length() * 0.30103) + 1} digits"
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return f"{x:g}"


def num(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    unit: str = "",
    finite: bool = True,
) -> Any:
    """A numeric dataclass field (or a tuple of numbers: each is checked) with its range and
    unit, checked by :func:`from_dict` and :func:`validate`::

        dt: float = num(0.1, gt=0, le=1.0, unit="s")
    """
    rng = Range(ge=ge, gt=gt, le=le, lt=lt, unit=unit, finite=finite)
    if isinstance(default, list | dict):
        raise TypeError("num() takes a number or a tuple of numbers")
    return dataclasses.field(default=default, metadata={"range": rng})


_BRIEF = reprlib.Repr()
_BRIEF.maxlevel, _BRIEF.maxlist, _BRIEF.maxtuple, _BRIEF.maxdict = 2, 4, 4, 4
_BRIEF.maxstring, _BRIEF.maxother, _BRIEF.maxlong = 60, 60, 40


def brief(value: Any) -> str:
    """A short ``repr`` of ``value`` for a message: a few levels and items of it, and never
    the whole of a nested value (a YAML alias bomb shares one list a billion times over)."""
    return _BRIEF.repr(value)


def _numbers(value: Any) -> list[float | int]:
    # Integers stay integers: comparing a huge int with a float bound is exact in Python,
    # while float() of it would overflow.
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [value]
    if isinstance(value, tuple | list):
        return [x for v in value for x in _numbers(v)]
    return []


def validate(obj: Any, where: str = "", recursive: bool = True) -> None:
    """Check every field of dataclass ``obj`` against its :func:`num` range (and every float
    for being finite), raising :class:`ConfigError` with the dotted key; nested dataclasses
    too when ``recursive``."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        path = f"{where}.{f.name}" if where else f.name
        rng = f.metadata.get("range")
        for x in _numbers(value):
            problem = rng.problem(x) if rng is not None else None
            if problem is None and rng is None and isinstance(x, float) and not math.isfinite(x):
                problem = f"{x!r} is not a finite number"
            if problem is not None:
                raise ConfigError(f"{path}: {problem}")
        if recursive and dataclasses.is_dataclass(value) and not isinstance(value, type):
            validate(value, path, recursive=True)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _convert(value: Any, tp: Any, where: str) -> Any:
    """Check and convert ``value`` to the annotated type ``tp``; ``where`` names it in errors."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(
            errors[0] if len(errors) == 1 else f"{where}: {value!r} fits none of {tp}"
        )
    if origin is typing.Literal:
        if value not in args:
            choices = ", ".join(repr(a) for a in args)
            raise ConfigError(f"{where}: {value!r} is not one of {choices}")
        return value
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping for {tp.__name__}, got {value!r}")
        return from_dict(tp, value, where)
    if origin in (tuple,):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{where}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(
            _convert(v, a, f"{where}[{i}]")
            for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if origin is list:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        (arg,) = args or (Any,)
        return [_convert(v, arg, f"{where}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")
        kt, vt = args or (Any, Any)
        return {
            _convert(k, kt, f"{where} key"): _convert(v, vt, f"{where}.{k}")
            for k, v in value.items()
        }
    if tp is float:
        # YAML writes 1 for 1.0; bool is an int subclass and never a number here.
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        try:
            return float(value)
        except OverflowError:
            raise ConfigError(f"{where}: {_show(value)} is too large for a number") from None
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    if isinstance(tp, type) and not isinstance(value, tp):
        raise ConfigError(f"{where}: expected {_type_name(tp)}, got {value!r}")
    return value


def from_dict(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build dataclass ``cls`` from ``data``, rejecting unknown keys and wrong types.

    Nested dataclass fields take nested mappings. Errors name the dotted path of the key.
    Missing keys keep the dataclass default; the dataclass's ``__post_init__`` may add
    range checks of its own.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or cls.__name__}: expected a mapping, got {data!r}")
    presets = getattr(cls, "PRESETS", None)
    if isinstance(presets, Mapping) and data.get("preset"):
        # A named preset supplies the defaults; keys given beside it win.
        name = data["preset"]
        if name not in presets:
            raise ConfigError(
                f"{where or cls.__name__}.preset: unknown preset {name!r}; "
                f"choose one of: {', '.join(sorted(presets))}"
            )
        data = {**presets[name], **data}
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in data if k not in fields]
    if unknown:
        prefix = f"{where}." if where else ""
        raise ConfigError(
            f"unknown key {prefix}{unknown[0]!s} in {cls.__name__}; "
            f"expected one of: {', '.join(sorted(fields))}"
        )
    kwargs = {}
    for name, value in data.items():
        path = f"{where}.{name}" if where else name
        kwargs[name] = _convert(value, hints[name], path)
    try:
        obj = cls(**kwargs)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"{where or cls.__name__}: {exc}") from exc
    # Nested sections were checked when they were built, with their own dotted keys.
    validate(obj, where, recursive=False)
    return obj


def to_dict(obj: Any) -> Any:
    """Turn a config dataclass into plain YAML-safe data (tuples become lists)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list | tuple):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def with_overrides(cfg: T, overrides: Mapping[str, Any] | None) -> T:
    """``cfg`` with the top-level fields in ``overrides`` replaced (``None`` values are
    skipped, as from unset CLI flags), checked as strictly as a config file."""
    if not overrides:
        return cfg
    data = to_dict(cfg)
    data.update({k: v for k, v in overrides.items() if v is not None})
    return from_dict(type(cfg), data)


def apply_settings(
    cfg: T, settings: Iterable[str], what: str = "env setting", example: str = "pedestrians.count=2"
) -> T:
    """``cfg`` with dotted ``KEY=VALUE`` settings (values in YAML) applied, checked as
    strictly as a config file: ``["pedestrians.count=2", "robot.v_max=0.5"]``. Errors call
    a setting ``what`` and show ``example``."""
    data = to_dict(cfg)
    for item in settings:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"{what} {item!r} is not KEY=VALUE, e.g. {example}")
        node = data
        *parents, leaf = key.split(".")
        for part in parents:
            if not isinstance(node.get(part), dict):
                raise ConfigError(
                    f"{what} {key!r}: {part!r} is not a section of the config; a mapping "
                    "goes in whole, e.g. KEY={a: 1, b: {c: 2}}"
                )
            node = node[part]
        node[leaf] = yaml.safe_load(raw)
    return from_dict(type(cfg), data)


def check_keys(
    data: Mapping[str, Any],
    known: Iterable[str],
    where: str,
    error: type[Exception] = ConfigError,
    word: str = "key",
) -> None:
    """Raise ``error`` naming the first key of ``data`` that is not in ``known``, and the
    keys that are (parsers of maps, plans and scenarios share this message)."""
    allowed = sorted(known)
    for key in data:
        if key not in allowed:
            raise error(f"{where}: unknown {word} {key!r}; expected any of {allowed}")


def deep_update(base: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of ``base`` with ``changes`` written in, section by section: a nested mapping
    in ``changes`` updates the same section of ``base`` instead of replacing it."""
    out = dict(base)
    for key, value in changes.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_update(out[key], value)
        else:
            out[key] = value
    return out


MAX_FILE_BYTES = 16 * 1024 * 1024
"""The largest YAML or JSON file :func:`load_yaml` and :func:`load_json` read."""
MAX_ALIASES = 100
"""YAML aliases (``*name``) a file may use: enough for any config, too few for a bomb."""
MAX_DEPTH = 64
"""How deeply a YAML or JSON file may nest mappings and lists."""


def read_text(path: str | Path, what: str = "file", max_bytes: int = MAX_FILE_BYTES) -> str:
    """The text of ``path``, refused with a :class:`ConfigError` naming the file when it is
    missing, not a regular file, over ``max_bytes`` or not UTF-8."""
    p = Path(path)
    try:
        exists = p.exists()
    except (OSError, ValueError):  # a name too long for the system, or with a NUL byte
        exists = False
    if not exists:
        raise ConfigError(f"{p}: no such {what}")
    if not p.is_file():
        raise ConfigError(f"{p}: not a regular file; give the path of a {what}")
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise ConfigError(
                f"{p}: {size:,} bytes is larger than the {max_bytes:,} bytes a {what} may have"
            )
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read the {what}: {exc.strerror or exc}") from exc
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{p}: not UTF-8 text (byte {exc.start}); a {what} is a UTF-8 text file"
        ) from None


class _GuardedLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses alias bombs and deep nesting while composing, before
    anything is built."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._aliases = 0
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise yaml.YAMLError(f"more than {MAX_ALIASES} aliases (*name)")
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise yaml.YAMLError(f"nested more than {MAX_DEPTH} levels deep")
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def parse_yaml(text: str, where: str) -> Any:
    """YAML ``text`` as data, through the guarded loader; errors name ``where``."""
    try:
        # Building the loader reads the stream's start, which may already be bad text.
        loader = _GuardedLoader(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where}: not valid YAML: {exc}") from None
    try:
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where}: not valid YAML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{where}: nested too deeply to read") from None
    finally:
        loader.dispose()


def _depth_of(data: Any, limit: int) -> int:
    """How deeply ``data`` nests, counting no further than ``limit + 1`` (iteratively, so a
    deep document cannot exhaust the stack)."""
    deepest = 0
    stack = [(data, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, dict | list):
            deepest = max(deepest, depth)
            if deepest > limit:
                return deepest
            stack.extend(
                (v, depth + 1) for v in (node.values() if isinstance(node, dict) else node)
            )
    return deepest


def parse_json(text: str, where: str) -> Any:
    """JSON ``text`` as data, refused when invalid or nested over :data:`MAX_DEPTH`; errors
    name ``where``."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{where}: not valid JSON: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{where}: nested too deeply to read") from None
    if _depth_of(data, MAX_DEPTH) > MAX_DEPTH:
        raise ConfigError(f"{where}: nested more than {MAX_DEPTH} levels deep")
    return data


def load_yaml(path: str | Path, what: str = "YAML file") -> Any:
    """Read a YAML file through :func:`read_text` and the guarded loader (byte cap, UTF-8,
    alias and depth limits), with errors that name the file."""
    return parse_yaml(read_text(path, what), str(path))


def load_json(path: str | Path, what: str = "JSON file") -> Any:
    """Read a JSON file with the same guards as :func:`load_yaml`."""
    return parse_json(read_text(path, what), str(path))


def load_config(cls: type[T], path: str | Path) -> T:
    """Load dataclass ``cls`` from a YAML file; errors name the file and the key."""
    data = load_yaml(path)
    if data is None:
        data = {}
    try:
        return from_dict(cls, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
