"""Scene files: TOML in, a validated :class:`~fibrillar.scene.models.Scene` out, and back.

Every problem reaches the user as one line per fault::

    FILE: table.key: message (got value)

in the order of the file's tables and keys, collected in a :class:`SceneError`;
the CLI prints them and exits with status 2. A fault of a plugin's own making (a
default outside its own range, a parameter model that raises) names the plugin
and its distribution.
"""

from __future__ import annotations

import difflib
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from fibrillar.plugins.registry import Registry, get_registry
from fibrillar.scene.models import CORE_TABLES, PLUGGABLE, Scene, scene_model

#: longest value shown after "got"
_SHOWN = 60
#: pydantic's range errors, in plain words with numbers as %g
_BOUNDS = {
    "greater_than": "greater than",
    "greater_than_equal": "at least",
    "less_than": "less than",
    "less_than_equal": "at most",
}
_BOUND_KEY = {"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt", "less_than_equal": "le"}


class SceneError(ValueError):
    """A scene that cannot be used; ``lines`` holds one message per fault, ``causes`` the exceptions a
    plugin's code raised on the way (for ``--debug``)."""

    def __init__(self, lines: list[str], causes: tuple[BaseException, ...] = ()) -> None:
        super().__init__("\n".join(lines))
        self.lines = lines
        self.causes = causes


def load_scene(path: str | Path, registry: Registry | None = None) -> Scene:
    """Read and validate a scene file (UTF-8, as TOML requires; a byte-order mark is allowed)."""
    return scene_from_dict(load_scene_data(path), source=str(path), registry=registry, base_dir=Path(path).parent)


def load_scene_data(path: str | Path) -> dict[str, Any]:
    """A scene file's tables, read but not validated (a sweep varies them first)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise SceneError([f"{path}: cannot read the file: {exc.strerror or exc}"]) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SceneError([f"{path}: line {line}: not UTF-8 (byte {exc.start}); TOML files must be UTF-8"]) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError([f"{path}: {_toml_message(exc, text)}"]) from None


def parse_scene(text: str, source: str = "<scene>", registry: Registry | None = None) -> Scene:
    """Validate a scene given as TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError([f"{source}: {_toml_message(exc, text)}"]) from None
    return scene_from_dict(data, source=source, registry=registry)


def scene_from_dict(
    data: dict[str, Any], source: str = "<scene>", registry: Registry | None = None, base_dir: str | Path | None = None
) -> Scene:
    """Validate a scene given as a dict (the TOML's tables). ``base_dir``: the folder that files the scene
    names (a measured surface's ``file``) are relative to; the current folder by default."""
    registry = registry or get_registry()
    model = scene_model(registry)
    try:
        return model.model_validate(data, context={"base_dir": str(base_dir) if base_dir is not None else None})
    except ValidationError as exc:
        causes = tuple(e["ctx"]["error"] for e in exc.errors(include_url=False) if "error" in e.get("ctx", {}))
        raise SceneError([f"{source}: {line}" for line in explain(exc, data, registry)], causes) from None
    except Exception as exc:  # a plugin's validator that raised something pydantic does not catch
        culprit = registry.culprit(exc)
        if culprit is None:
            raise
        plugin, dist, function = culprit
        where = _plugin_table(plugin, data, registry)
        message = f"plugin {plugin!r} (from {dist}): {function} raised {type(exc).__name__}: {exc}"
        raise SceneError([f"{source}: {where}: {message}"], (exc,)) from None


def _plugin_table(plugin: str, data: Any, registry: Registry) -> str:
    """``tip.law`` if the scene's tip law comes from ``plugin`` (likewise surface, path), else ``(top level)``."""
    for table, spec in PLUGGABLE.items():
        raw = data.get(table) if isinstance(data, dict) else None
        name = raw.get(spec.tag, spec.default) if isinstance(raw, dict) else spec.default
        entry = getattr(registry, spec.kinds).get(name) if isinstance(name, str) else None
        if entry is not None and entry.plugin == plugin:
            return f"{table}.{spec.tag}"
    return "(top level)"


def dump_scene(scene: Scene) -> str:
    """The scene as TOML, every key resolved; loading it gives an equal scene."""
    data = scene.model_dump(mode="json", exclude_none=True)
    for table, spec in PLUGGABLE.items():
        data[table] = {spec.tag: data[table][spec.tag], **{k: v for k, v in data[table].items() if k != spec.tag}}
    return tomli_w.dumps(data)


# -- error messages -----------------------------------------------------------


def _toml_message(exc: tomllib.TOMLDecodeError, source: str = "") -> str:
    line, column = getattr(exc, "lineno", None), getattr(exc, "colno", None)  # Python >= 3.14
    text = getattr(exc, "msg", None) or str(exc)
    match = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
    if line is None and match:
        line, column = int(match.group(1)), int(match.group(2))
    if line is None and "(at end of document)" in str(exc) and source:
        lines = source.splitlines()
        line, column = len(lines), len(lines[-1]) + 1
    what = re.sub(r"\s*\(at (line \d+, column \d+|end of document)\)", "", text).strip()
    twice = re.fullmatch(r"Cannot declare \((.*)\) twice", what)
    if twice:  # tomllib shows the table as a Python tuple
        names = re.findall(r"'((?:[^'\\]|\\.)*)'", twice.group(1))
        what = f"table [{'.'.join(_key(k) for k in names)}] declared twice"
    elif what == "Cannot overwrite a value" and line is not None:
        what = _duplicate_key(source.splitlines(), line, column or 0) or "duplicate key"
    if line is not None:
        return f"line {line}, column {column}: TOML syntax error: {what}"
    return f"TOML syntax error: {what}"


#: a TOML key: bare or quoted parts joined by dots
_KEY_PART = r"""(?:[A-Za-z0-9_-]+|"(?:[^"\\]|\\.)*"|'[^']*')"""
_KEY = rf"{_KEY_PART}(?:\s*\.\s*{_KEY_PART})*"


def _key_parts(text: str) -> list[str]:
    return [p[1:-1] if p[0] in "\"'" else p for p in re.findall(_KEY_PART, text)]


def _duplicate_key(lines: list[str], line: int, column: int) -> str | None:
    """ "duplicate key table.key (first set on line M)" for tomllib's "Cannot overwrite a value" at ``line``."""
    if not 0 < line <= len(lines):
        return None
    here = lines[line - 1]
    header = re.match(rf"\s*\[\[?\s*({_KEY})\s*\]", here)
    if header:  # a table header naming a key that already holds a value
        path = ".".join(_key(k) for k in _key_parts(header.group(1)))
        return f"duplicate key {path}: a table [{path}] where the key already holds a value"
    table: list[str] = []
    start = 0
    for n in range(line - 1, 0, -1):  # the table the line is in
        found = re.match(rf"\s*\[\[?\s*({_KEY})\s*\]", lines[n - 1])
        if found:
            table, start = _key_parts(found.group(1)), n
            break
    keys = list(re.finditer(rf"({_KEY})\s*=", here[: max(column - 1, 0)] or here))
    if not keys:
        return None
    key = _key_parts(keys[0].group(1))
    if len(keys) > 1:  # inside an inline table: the last key before the error
        key += _key_parts(keys[-1].group(1))
    path = ".".join(_key(k) for k in [*table, *key])
    for n in range(start + 1, line):  # where the table first set it
        first = re.match(rf"\s*({_KEY})\s*=", lines[n - 1])
        if first and _key_parts(first.group(1)) == key[: len(_key_parts(first.group(1)))]:
            return f"duplicate key {path} (first set on line {n})"
    return f"duplicate key {path}"


def _shown(value: Any) -> str:
    """How a value appears after "got": TOML's own words for tables and arrays, short otherwise."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    text = repr(value)
    return text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."


def _key(part: Any) -> str:
    """A key as TOML writes it: bare if it can be, else quoted."""
    text = str(part)
    return text if re.fullmatch(r"[A-Za-z0-9_-]+", text) else '"' + text.replace('"', '\\"') + '"'


def _raw(data: Any, loc: tuple) -> Any:
    for part in loc:
        if not isinstance(data, dict) or part not in data:
            return None
        data = data[part]
    return data


def explain(exc: ValidationError, data: Any, registry: Registry) -> list[str]:
    """One ``table.key: message (got value)`` line per pydantic error, in the order of the file."""
    found = []  # (loc, line)
    for error in exc.errors(include_url=False):
        loc = _strip_tags(tuple(error["loc"]), data)
        kind, message, value = error["type"], error["msg"], error.get("input")
        ctx = error.get("ctx", {})
        if kind == "conflict":
            loc = (*loc, *str(ctx["key"]).split("."))
            value = ctx["value"]
        elif kind == "extra_forbidden":
            message = _unknown_key(loc, data, registry)
        elif kind == "union_tag_invalid":
            spec = PLUGGABLE[str(loc[0])]
            loc = (loc[0], spec.tag)
            value = _raw(data, loc)
            if value is None:  # the table named none, and the default is not installed
                message = registry.unknown(spec.kinds, spec.what, spec.default)
                found.append((loc, f"{_key(loc[0])}.{spec.tag}: {message}, the default when a scene names none"))
                continue
            if isinstance(value, str):
                message = registry.unknown(spec.kinds, spec.what, value)
            else:
                message = f"must be a string naming a {spec.what}"
        else:
            message = error_message(error) + _not_in_file(loc, data, registry)
        where = ".".join(_key(part) for part in loc) or "(top level)"
        found.append((loc, f"{where}: {message} (got {_shown(value)})"))
    order = _file_order(data)
    return [line for _, line in sorted(found, key=lambda pair: _position(pair[0], order))]


def error_message(error: Mapping[str, Any]) -> str:
    """A pydantic error's message in the scene file's words (numbers as %g)."""
    kind, message, ctx = error["type"], error["msg"], error.get("ctx", {})
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return "must be a table"
    if kind in _BOUNDS:
        return f"must be {_BOUNDS[kind]} {ctx[_BOUND_KEY[kind]]:g}"
    if message.startswith("Value error, "):
        return message[len("Value error, ") :]
    if message.startswith("Input should be "):
        return "must be " + message[len("Input should be ") :]
    return message


def _not_in_file(loc: tuple, data: Any, registry: Registry) -> str:
    """For a bad value of a plugin's table that the file does not set: whose value it is."""
    if len(loc) != 2 or loc[0] not in PLUGGABLE or not isinstance(data, dict):
        return ""
    spec = PLUGGABLE[str(loc[0])]
    raw = data.get(loc[0], {})
    if not isinstance(raw, dict) or loc[1] in raw:
        return ""
    name = raw.get(spec.tag, spec.default)
    entry = getattr(registry, spec.kinds).get(name) if isinstance(name, str) else None
    if entry is None:
        return ""
    return (
        f"; the file does not set {loc[1]}: {spec.what} {name!r} (plugin {entry.plugin!r} from "
        f"{entry.distribution}) supplied this value"
    )


def _file_order(data: Any) -> dict[tuple, int]:
    """Every table and key path of the file, numbered in the order they appear (TOML tables keep it)."""
    order: dict[tuple, int] = {}

    def walk(node: Any, path: tuple) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                order[(*path, key)] = len(order)
                walk(value, (*path, key))

    walk(data, ())
    return order


def _position(loc: tuple, order: dict[tuple, int]) -> tuple[int, int]:
    """Where an error sorts: at the deepest part of its location that the file holds (-1: at the top),
    after that part's own keys if the rest is not in the file."""
    for depth in range(len(loc), 0, -1):
        if loc[:depth] in order:
            return order[loc[:depth]], 0 if depth == len(loc) else 1
    return -1, 0


def _strip_tags(loc: tuple, data: Any) -> tuple:
    """Drop the discriminator value pydantic puts after a tagged table's name."""
    if len(loc) >= 2 and loc[0] in PLUGGABLE and isinstance(data, dict):
        raw = data.get(loc[0], {})
        spec = PLUGGABLE[loc[0]]
        tag_value = raw.get(spec.tag, spec.default) if isinstance(raw, dict) else None
        if loc[1] == tag_value:
            return (loc[0], *loc[2:])
    return loc


def _unknown_key(loc: tuple, data: Any, registry: Registry) -> str:
    """ "unknown key", with the closest known key, or the kind a key belongs to."""
    key, table = str(loc[-1]), loc[:-1]
    if table == ("effects",) and isinstance(_raw(data, loc), dict):  # an [effects.<name>] table
        return registry.unknown("effects", "effect", key)
    known = _known_keys(table, data, registry)
    close = difflib.get_close_matches(key, known, n=1)
    if close:
        return f"unknown key; did you mean {close[0]!r}?"
    if len(table) == 1 and table[0] in PLUGGABLE:
        spec = PLUGGABLE[table[0]]
        owners = sorted(
            name for name, entry in getattr(registry, spec.kinds).items() if key in entry.cls.Params.model_fields
        )
        if owners:
            chosen = _raw(data, (table[0], spec.tag)) or spec.default
            return (
                f"unknown key for {spec.tag} {chosen!r}; {key!r} belongs to {spec.tag} {', '.join(map(repr, owners))}"
            )
    return "unknown key"


def _known_keys(loc: tuple, data: Any, registry: Registry) -> list[str]:
    """Key names of the table at ``loc`` (for "did you mean")."""
    if not loc:
        return list(Scene.model_fields)
    table = str(loc[0])
    if len(loc) == 1 and table in PLUGGABLE:
        spec = PLUGGABLE[table]
        name = _raw(data, (table, spec.tag)) or spec.default
        entry = getattr(registry, spec.kinds).get(name) if isinstance(name, str) else None
        return [spec.tag, *entry.cls.Params.model_fields] if entry else [spec.tag]
    model = CORE_TABLES.get(table)
    if len(loc) == 1 and isinstance(model, type) and issubclass(model, BaseModel):
        return list(model.model_fields)
    return []
