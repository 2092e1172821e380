"""Strict loading of YAML files into frozen dataclasses.

Every user-facing file (scenario, planner/controller set, study) goes through
:func:`build_dataclass`, which rejects unknown keys, wrong types and values that the
dataclass's own validation refuses, always with a one-line :class:`UserError` naming the file,
the key, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar, Union, get_args, get_origin, get_type_hints

import yaml

T = TypeVar("T")


class UserError(Exception):
    """Bad input from the user: reported as one line, exit status 2, no traceback.

    The message is made one line (runs of whitespace, newlines included, become a space)."""

    def __init__(self, message: object = "") -> None:
        super().__init__(" ".join(str(message).split()))


def _key_text(key: object) -> str:
    """A key as a message shows it: as written if it is printable text, else its repr."""
    return key if isinstance(key, str) and key.isprintable() and key.strip() else repr(key)


#: how deeply a user's YAML may nest mappings and lists (ours nest 4 deep; a deeper document
#: would only exhaust Python's recursion limit)
MAX_YAML_DEPTH = 50


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a key given twice in one mapping and documents
    nested deeper than :data:`MAX_YAML_DEPTH` (each a :class:`yaml.MarkedYAMLError`)."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        depth = getattr(self, "_depth", 0)
        if depth >= MAX_YAML_DEPTH:
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"nested more than {MAX_YAML_DEPTH} levels deep",
                self.peek_event().start_mark,
            )
        self._depth = depth + 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth = depth

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: PyYAML's own error follows
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {_short(key)} given twice", key_node.start_mark
                    )
        return super().construct_mapping(node, deep=deep)


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML ``text`` strictly (no duplicate keys, bounded depth); a one-line
    :class:`UserError` naming ``source`` and the line if it is not valid YAML."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None)
        why = f": {problem}" if problem else ""
        raise UserError(f"{source}: not valid YAML{where}{why}") from None
    except RecursionError:
        raise UserError(f"{source}: not valid YAML: nested too deeply") from None


def read_text(path: Path, what: str = "file") -> str:
    """The text of a UTF-8 file (a BOM is dropped); one-line :class:`UserError` otherwise."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise UserError(
            f"{path}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start}); "
            f"save the {what} as UTF-8"
        ) from None
    except OSError as exc:
        raise UserError(f"{path}: cannot be read ({exc.strerror})") from None


def load_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping from ``path``, raising UserError for a missing or malformed file."""
    if not path.is_file():
        raise UserError(f"{path}: file not found")
    data = parse_yaml(read_text(path, "YAML file"), str(path))
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def _type_name(tp: Any) -> str:
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in get_args(tp))
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if origin in (list, tuple):
        args = [a for a in get_args(tp) if a is not Ellipsis]
        return f"a list of {_type_name(args[0])}" if args else "a list"
    if tp is type(None):
        return "null"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return getattr(tp, "__name__", str(tp))


def _convert(value: Any, tp: Any, key: str, source: str) -> Any:
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        errors = []
        for arg in get_args(tp):
            try:
                return _convert(value, arg, key, source)
            except UserError as exc:
                errors.append(exc)
        hint = next((e for e in errors if "YAML 1.1" in str(e)), None)
        if hint is not None:
            raise hint
        raise _bad(source, key, value, _type_name(tp))
    if origin is typing.Literal:
        if value in get_args(tp):
            return value
        words = [a for a in get_args(tp) if isinstance(a, str) and a.lower() in _YAML11_BOOLS]
        if isinstance(value, bool) and words:
            raise UserError(
                f"{source}: key '{key}': value {_short(value)} is not allowed; expected "
                f"{_type_name(tp)} (YAML reads an unquoted {words[0]} as a boolean: write it "
                f"quoted, '{words[0]}')"
            )
        raise _bad(source, key, value, _type_name(tp))
    if tp is type(None):
        if value is None:
            return None
        raise _bad(source, key, value, "null")
    if tp is Any:
        return value
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise _bad(source, key, value, "true or false")
    if tp is float:
        if isinstance(value, str) and _YAML11_FLOAT.match(value):
            raise _bad(
                source,
                key,
                value,
                f"a number (YAML 1.1 reads {value} as text: write it as {_yaml11_float(value)})",
            )
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _bad(source, key, value, "a number")
        if not math.isfinite(float(value)):
            raise _bad(source, key, value, "a finite number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _bad(source, key, value, "an integer")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise _bad(source, key, value, "a string")
        return value
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise _bad(source, key, value, _type_name(tp))
        args = [a for a in get_args(tp) if a is not Ellipsis] or [Any]
        return tuple(_convert(v, args[0], f"{key}[{i}]", source) for i, v in enumerate(value))
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise _bad(source, key, value, "a mapping")
        return dict(value)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise _bad(source, key, value, "a mapping")
        return build_dataclass(tp, value, source, prefix=f"{key}.")
    raise TypeError(f"unsupported field type {tp!r} for {key}")  # a bug, not a user error


#: a number in exponent notation without a dot or sign in the exponent (``1e6``,
#: ``1.0e6``), which YAML 1.1 (PyYAML) reads as a string
_YAML11_FLOAT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE]\d+$")


def _yaml11_float(text: str) -> str:
    """``1.0e6`` -> ``1.0e+6``, ``1e6`` -> ``1.0e+6``: the spelling YAML 1.1 reads as a float."""
    mantissa, _, exponent = text.lower().partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    return f"{mantissa}e+{exponent}"


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


#: words YAML 1.1 (PyYAML) reads as booleans when unquoted
_YAML11_BOOLS = frozenset({"on", "off", "yes", "no", "y", "n", "true", "false"})


def _bad(source: str, key: str, value: Any, allowed: str) -> UserError:
    return UserError(
        f"{source}: key '{key}': value {_short(value)} is not allowed; expected {allowed}"
    )


def build_dataclass(cls: type[T], data: Mapping[str, Any], source: str, prefix: str = "") -> T:
    """Build the frozen dataclass ``cls`` from a mapping, strictly.

    Unknown keys, wrong types and values rejected by the dataclass's ``__post_init__`` raise
    :class:`UserError` naming ``source`` (the file), the dotted key and the allowed values.
    """
    hints = get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls) if f.init}  # type: ignore[arg-type]
    for key in data:
        if key not in known:
            allowed = ", ".join(sorted(known))
            raise UserError(
                f"{source}: unknown key '{prefix}{_key_text(key)}'; allowed keys: {allowed}"
            )
    kwargs = {
        name: _convert(data[name], hints[name], prefix + name, source)
        for name in known
        if name in data
    }
    try:
        return cls(**kwargs)
    except ValueError as exc:
        msg = str(exc)
        # Dataclass checks name the field as "Class.field"; map it back to the YAML key.
        field_name = next(
            (
                n
                for n in known
                if f".{n} " in msg or f".{n}:" in msg or msg.startswith((f"{n} ", f"{n}:"))
            ),
            None,
        )
        key = prefix + field_name if field_name else prefix.rstrip(".") or "(top level)"
        value = data.get(field_name) if field_name else None
        raise UserError(f"{source}: key '{key}': value {_short(value)} rejected: {msg}") from None
    except TypeError as exc:
        missing = [
            n
            for n, f in known.items()
            if n not in data
            and f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING
        ]
        if missing:
            raise UserError(f"{source}: missing required key '{prefix}{missing[0]}'") from None
        raise UserError(f"{source}: {exc}") from None


def to_plain(obj: Any) -> Any:
    """A dataclass tree as plain YAML-able data (tuples to lists, Paths to strings)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list | tuple):
        return [to_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {str(k): to_plain(v) for k, v in obj.items()}
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float | int | str | bool) or obj is None:
        return obj
    return str(obj)


def merge_mappings(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` overridden key by key by ``over``, recursing into nested mappings."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge_mappings(out[k], v)
        else:
            out[k] = v
    return out


def resolve_file(base: Path, rel: str, key: str, source: str, kind: str = "YAML") -> str:
    """Absolute path of ``rel`` relative to ``base``; a one-line UserError if it is missing."""
    p = (Path(base) / rel).resolve()
    if not p.is_file():
        raise UserError(
            f"{source}: key '{key}': file {rel!r} not found (relative to the {kind} file)"
        )
    return str(p)
