"""Scene files: TOML in, a validated :class:`~fibrillar.scene.models.Scene` out, and back.

Every problem reaches the user as one line per fault::

    FILE: table.key: message (got value)

collected in a :class:`SceneError`; the CLI prints them and exits with status 2.
"""

from __future__ import annotations

import difflib
import re
import tomllib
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
    """A scene that cannot be used; ``lines`` holds one message per fault."""

    def __init__(self, lines: list[str]) -> None:
        super().__init__("\n".join(lines))
        self.lines = lines


def load_scene(path: str | Path, registry: Registry | None = None) -> Scene:
    """Read and validate a scene file (UTF-8, as TOML requires; a byte-order mark is allowed)."""
    return scene_from_dict(load_scene_data(path), source=str(path), registry=registry)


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
        raise SceneError([f"{path}: {_toml_message(exc)}"]) from None


def parse_scene(text: str, source: str = "<scene>", registry: Registry | None = None) -> Scene:
    """Validate a scene given as TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError([f"{source}: {_toml_message(exc)}"]) from None
    return scene_from_dict(data, source=source, registry=registry)


def scene_from_dict(data: dict[str, Any], source: str = "<scene>", registry: Registry | None = None) -> Scene:
    """Validate a scene given as a dict (the TOML's tables)."""
    registry = registry or get_registry()
    model = scene_model(registry)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise SceneError([f"{source}: {line}" for line in explain(exc, data, registry)]) from None


def dump_scene(scene: Scene) -> str:
    """The scene as TOML, every key resolved; loading it gives an equal scene."""
    data = scene.model_dump(mode="json", exclude_none=True)
    for table, spec in PLUGGABLE.items():
        data[table] = {spec.tag: data[table][spec.tag], **{k: v for k, v in data[table].items() if k != spec.tag}}
    return tomli_w.dumps(data)


# -- error messages -----------------------------------------------------------


def _toml_message(exc: tomllib.TOMLDecodeError) -> str:
    line, column = getattr(exc, "lineno", None), getattr(exc, "colno", None)  # Python >= 3.14
    text = getattr(exc, "msg", None) or str(exc)
    match = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
    if line is None and match:
        line, column = int(match.group(1)), int(match.group(2))
    what = re.sub(r"\s*\(at line \d+, column \d+\)", "", text).strip()
    if line is not None:
        return f"line {line}, column {column}: TOML syntax error: {what}"
    return f"TOML syntax error: {what}"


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
    """One ``table.key: message (got value)`` line per pydantic error."""
    lines = []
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
                lines.append(f"{_key(loc[0])}.{spec.tag}: {message}, the default when a scene names none")
                continue
            if isinstance(value, str):
                message = registry.unknown(spec.kinds, spec.what, value)
            else:
                message = f"must be a string naming a {spec.what}"
        elif kind in ("model_type", "model_attributes_type", "dict_type"):
            message = "must be a table"
        elif kind in _BOUNDS:
            message = f"must be {_BOUNDS[kind]} {ctx[_BOUND_KEY[kind]]:g}"
        elif message.startswith("Value error, "):
            message = message[len("Value error, ") :]
        elif message.startswith("Input should be "):
            message = "must be " + message[len("Input should be ") :]
        where = ".".join(_key(part) for part in loc) or "(top level)"
        lines.append(f"{where}: {message} (got {_shown(value)})")
    return lines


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
