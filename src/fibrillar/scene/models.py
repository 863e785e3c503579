"""Pydantic models of a scene.

A scene is one TOML file (see ``examples/``). Every key has a default, the
value of Table 1 of Gillies & Fearing (2014) or of their section 3, so a file
says only what differs. SI units throughout; angles in degrees at this
interface (``*_deg``), radians everywhere inside. Ranges are physical bounds
wide enough for any microfibre array and narrow enough that no valid scene
overflows or underflows.

The ``[tip]``, ``[surface]`` and ``[path]`` tables are chosen by name
(``law = "jkr"``, ``kind = "sphere"``) from whatever the plugin registry
holds, and each is validated by the parameter model its own class owns. That
is why the concrete scene model is assembled from a registry
(:func:`scene_model`) rather than written out here.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union, cast

from pydantic import (
    ConfigDict,
    Field,
    TypeAdapter,
    ValidationError,
    create_model,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from fibrillar.physics.modes import Cause
from fibrillar.physics.params import (  # re-exported: the names plugins import from here
    ArrayConfig,
    FibreConfig,
    FrozenModel,
    KindParams,
    SceneConflict,
    conflict,
)
from fibrillar.plugins.kinds import PLUGGABLE

if TYPE_CHECKING:
    from fibrillar.physics.laws import TipContactLaw
    from fibrillar.physics.path import LoadPath
    from fibrillar.physics.surface import Surface
    from fibrillar.plugins.registry import Registry


class NumericsConfig(FrozenModel):
    """How the load path is integrated (the simulator reads these)."""

    scheme: Literal["continuous", "paper"] = Field(
        "continuous",
        description="'continuous': tips on the analytic surface, events located in the step; "
        "'paper': the discrete scheme of section 5, tips on the e-spaced grid",
    )
    step: float = Field(10e-9, ge=1e-11, le=1e-6, description="path increment i (sampling interval), m")
    surface_spacing: float = Field(5e-9, ge=1e-11, le=1e-6, description="surface sampling spacing e of section 3, m")
    engine: Literal["auto", "compiled", "python"] = Field(
        "auto",
        description="'compiled': the rules compiled by numba (every part must compile); 'python': the same rules "
        "run as Python, uncompiled (10-100 times slower: to debug or profile a part); 'auto': compiled wherever "
        "the fibres, tip law and surface compile, else python, with a warning saying why",
    )

    @field_validator("engine", mode="before")
    @classmethod
    def _retired_engine(cls, value: object) -> object:
        if value == "numpy":
            raise PydanticCustomError(
                "retired",
                "the numpy engine was retired (one set of rules, docs/model.md 9.12a): use 'auto', 'compiled' "
                "or 'python' (the same rules, uncompiled)",
            )
        return value


class EffectsConfig(FrozenModel):
    """Which physical effects the simulator assembles; an effect that is off costs nothing."""

    sliding: bool = Field(True, description="tips slide at the friction limit instead of holding")
    buckling: bool = Field(True, description="axial compression capped at the Euler limit")
    side_contact: bool = Field(True, description="the shaft may touch the surface (mode 4)")
    reattachment: bool = Field(True, description="a detached tip may re-engage during swing-back")

    def selected(self) -> dict[str, KindParams]:
        """The effects written as parts (``fibrillar.physics.effect``) this scene selects by ``[effects.<name>]``
        tables: name -> validated parameters, in the registry's order of names (the order they act in)."""
        return {name: value for name in type(self).model_fields if isinstance(value := getattr(self, name), KindParams)}


#: what ``[output] kinds`` may name: a cause (the names of :class:`fibrillar.physics.modes.Cause`) or a
#: transition "1->2"
EVENT_KINDS = tuple(str(c) for c in Cause)


class OutputConfig(FrozenModel):
    """What a run keeps of its events, and the file it writes them to. Counts of every kind are
    always kept (``summary.json``)."""

    events: Literal["all", "none"] = Field(
        "all", description="'all': keep the events that pass the filters below; 'none': counts only"
    )
    fibres: list[Annotated[int, Field(ge=0)]] = Field(
        default_factory=list, description="keep only events of these fibre indices (empty: every fibre)"
    )
    kinds: list[str] = Field(
        default_factory=list,
        description="keep only these kinds: cause names (tip_touched, adhesion_limit, ...) "
        "or transitions like '1->2' (empty: every kind)",
    )
    format: Literal["npz", "jsonl"] = Field(
        "npz",
        description="the event log's file: 'npz', compressed columns in events.npz (np.load reads it); "
        "'jsonl', one JSON object per line in events.jsonl (for small logs, or to stream to another program)",
    )

    @model_validator(mode="before")
    @classmethod
    def _columnar_is_gone(cls, data: Any) -> Any:
        if isinstance(data, dict) and "columnar" in data:
            raise PydanticCustomError(
                "conflict",
                'removed: the event log is now events.npz by default; write format = "npz" (columns, '
                'the default) or format = "jsonl" (JSON lines) instead',
                {"key": "columnar", "value": data["columnar"]},
            )
        return data

    @model_validator(mode="after")
    def _kinds_exist(self) -> OutputConfig:
        transitions = {f"{a}->{b}" for a in range(5) for b in range(5) if a != b}
        for k in self.kinds:
            if k not in EVENT_KINDS and k not in transitions:
                raise conflict(
                    self,
                    ("kinds",),
                    f"unknown event kind {k!r}: must be one of {', '.join(EVENT_KINDS)} or a transition like '1->3'",
                )
        return self


#: the core tables, by name
CORE_TABLES: dict[str, type[FrozenModel]] = {
    "array": ArrayConfig,
    "fibre": FibreConfig,
    "numerics": NumericsConfig,
    "effects": EffectsConfig,
    "output": OutputConfig,
}


def scene_number(scene: dict[str, Any], table: str, key: str) -> float | None:
    """A valid number from a core table of a raw scene, or that table's default; None if invalid.

    For :meth:`KindParams.inherit`: the value is checked against the core
    field's own type and range, so an invalid one is reported once, where it
    was written, and never copied.
    """
    field = CORE_TABLES[table].model_fields[key]
    raw = scene.get(table, {})
    value = raw.get(key, field.default) if isinstance(raw, dict) else field.default
    try:
        checked = _field_adapter(table, key).validate_python(value, strict=True)
    except ValidationError:
        return None
    return float(checked)


@functools.cache
def _field_adapter(table: str, key: str) -> TypeAdapter[Any]:
    field = CORE_TABLES[table].model_fields[key]
    form: Any = Annotated[field.annotation, *field.metadata]  # a type built at run time
    return TypeAdapter(form, config=ConfigDict(allow_inf_nan=False))


if TYPE_CHECKING:

    class PluggableTable(KindParams):
        """A scene's ``tip``, ``surface`` or ``path`` table, to a type checker: the parameters of a kind known only
        once the scene is read (the registry's tagged subclass of its ``Params``), so any further attribute, the
        tag (``scene.surface.kind``) and the kind's own parameters among them, is read as ``Any``."""

        def __getattr__(self, name: str) -> Any: ...

else:
    PluggableTable = KindParams


class Scene(FrozenModel):
    """A whole scene. Use :func:`scene_model` (or :func:`fibrillar.scene.files.load_scene`)
    to validate one: this base leaves ``tip``, ``surface`` and ``path`` to the registry."""

    seed: int = Field(1, ge=0, lt=2**63, description="seed of the numpy Generator that draws the spreads")
    array: ArrayConfig = Field(default_factory=ArrayConfig, description="the fibre array")
    fibre: FibreConfig = Field(default_factory=FibreConfig, description="fibre material")
    tip: PluggableTable = Field(description="the tip law and its parameters")
    surface: PluggableTable = Field(description="the counter-surface")
    path: PluggableTable = Field(description="the load path")
    numerics: NumericsConfig = Field(default_factory=NumericsConfig, description="integration")
    effects: EffectsConfig = Field(default_factory=EffectsConfig, description="physical effects switched on")
    output: OutputConfig = Field(
        default_factory=OutputConfig, description="what a run keeps of its events, and in which file"
    )

    @model_validator(mode="after")
    def _pluggables_fit_the_scene(self) -> Scene:
        beyond = [i for i in self.output.fibres if i >= self.array.count]
        if beyond:
            raise PydanticCustomError(
                "conflict",
                f"fibre index {beyond[0]} does not exist: the array has {self.array.count} fibres (0 to "
                f"{self.array.count - 1})",
                {"key": "output.fibres", "value": self.output.fibres},
            )
        for table in PLUGGABLE:
            params = getattr(self, table)
            try:
                params.check_scene(self)
            except SceneConflict as exc:
                at = exc.table or table
                raise PydanticCustomError(
                    "conflict",
                    str(exc).replace("{", "{{").replace("}", "}}"),
                    {"key": f"{at}.{exc.key}", "value": getattr(getattr(self, at), exc.key)},
                ) from None
            except Exception as exc:  # the plugin's own code failed: name it
                raise plugin_raised(type(params), table, "check_scene", exc) from None
        selected = self.effects.selected()
        if selected and self.numerics.scheme == "paper":
            raise PydanticCustomError(
                "conflict",
                f"the effect {', '.join(map(repr, selected))} ([effects.<name>]) runs with the continuous scheme only",
                {"key": "numerics.scheme", "value": self.numerics.scheme},
            )
        if self.numerics.engine == "compiled":
            for table in ("tip", "surface"):
                owner = getattr(type(getattr(self, table)), "kind_class", None)
                try:
                    missing = owner is not None and not has_kernel(owner, self, table)
                except Exception as exc:
                    raise plugin_raised(type(getattr(self, table)), table, "building it or its kernel()", exc) from None
                if missing and owner is not None:
                    raise PydanticCustomError(
                        "conflict",
                        f"the {PLUGGABLE[table].what} {owner.name!r} does not compile; use engine = 'auto' or "
                        "'python' (the same rules, uncompiled)",
                        {"key": "numerics.engine", "value": "compiled"},
                    )
        return self


def plugin_raised(model: type, table: str, what: str, exc: BaseException) -> PydanticCustomError:
    """A validation error at ``table``'s tag (``tip.law``) for a plugin's code that raised ``exc`` in ``what``,
    naming the plugin and its distribution (the exception is kept in the context, for ``--debug``)."""
    spec = PLUGGABLE[table]
    cls = getattr(model, "kind_class", None)
    name = getattr(cls, "name", model.__name__)
    plugin, dist = getattr(model, "origin", ("?", "?"))
    message = f"plugin {plugin!r} (from {dist}): {spec.what} {name!r}: {what} raised {type(exc).__name__}: {exc}"
    return PydanticCustomError(
        "conflict",
        message.replace("{", "{{").replace("}", "}}"),
        {"key": f"{table}.{spec.tag}", "value": name, "error": exc},
    )


def has_kernel(cls: type, scene: Scene, table: str) -> bool:
    """True if the law or surface ``cls``, configured by the scene's ``table``, provides a compiled
    kernel (``kernel()`` returns one; see fibrillar.physics.kernels)."""
    params = getattr(scene, table)
    part = cls(params, scene.fibre) if table == "tip" else cls(params)
    return part.kernel() is not None


def _tagged(cls: type[TipContactLaw | Surface | LoadPath[Any]], tag_key: str) -> type[KindParams]:
    """A subclass of ``cls.Params`` carrying the tag field ``tag_key = cls.name``."""
    params = cls.Params
    tag: dict[str, Any] = {tag_key: (Literal[cls.name], Field(cls.name, description=f"which {tag_key}"))}
    model = cast(
        "type[KindParams]", create_model(params.__name__, __base__=params, __module__=params.__module__, **tag)
    )
    model.kind_class = cls  # type: ignore[attr-defined]  # the class these parameters configure (for checks)
    model.origin = ("?", "?")  # type: ignore[attr-defined]  # (plugin, distribution), set by scene_model
    return model


@functools.lru_cache(maxsize=8)
def scene_model(registry: Registry) -> type[Scene]:
    """Assemble the concrete :class:`Scene` model for the kinds ``registry`` holds."""
    fields: dict[str, Any] = {}
    tagged: dict[str, dict[str, type[KindParams]]] = {}
    for table, spec in PLUGGABLE.items():
        tagged[table] = {name: _tagged(entry.cls, spec.tag) for name, entry in getattr(registry, spec.kinds).items()}
        for name, entry in getattr(registry, spec.kinds).items():
            tagged[table][name].origin = (entry.plugin, entry.distribution)  # type: ignore[attr-defined]
        models = tuple(tagged[table].values())
        if not models:
            annotation: Any = KindParams
        else:
            annotation = Annotated[Union[models], Field(discriminator=spec.tag)]  # noqa: UP007
        factory = tagged[table].get(spec.default)
        description = Scene.model_fields[table].description
        fields[table] = (annotation, Field(default_factory=factory, description=description) if factory else ...)

    effects = _effects_model(registry)
    fields["effects"] = (effects, Field(default_factory=effects, description=Scene.model_fields["effects"].description))

    def fill_tags(cls: type[Scene], data: Any) -> Any:
        # A table that omits its tag gets the default kind, and a plugin may
        # take defaults from elsewhere in the scene (Kendall's strip modulus).
        if not isinstance(data, dict):
            return data
        data = dict(data)
        for table, spec in PLUGGABLE.items():
            raw = data.get(table, {})
            if not isinstance(raw, dict):
                continue
            raw = {spec.tag: spec.default, **raw}
            model = tagged[table].get(raw[spec.tag]) if isinstance(raw[spec.tag], str) else None
            if model is not None:
                try:
                    filled = model.inherit(raw, data)
                except Exception as exc:  # it must not raise (KindParams.inherit): the plugin's fault, named
                    raise plugin_raised(model, table, "Params.inherit", exc) from None
                if not isinstance(filled, dict):
                    raise plugin_raised(model, table, "Params.inherit", TypeError("returned no table (dict)"))
                raw = filled
            data[table] = raw
        return data

    fill: Any = classmethod(fill_tags)
    validators: dict[str, Any] = {"_fill_tags": model_validator(mode="before")(fill)}
    return create_model("Scene", __base__=Scene, __module__=__name__, __validators__=validators, **fields)


def _effects_model(registry: Registry) -> type[EffectsConfig]:
    """The ``[effects]`` table of a scene for ``registry``: the core switches, and one optional sub-table per
    registered effect (``[effects.<name>]``, validated by the effect's ``Params``; absent: not selected)."""
    fields: dict[str, Any] = {
        name: (entry.cls.Params | None, Field(None, description=f"the effect {name!r} ({entry.plugin}); absent: off"))
        for name, entry in sorted(registry.effects.items())
    }
    if not fields:
        return EffectsConfig
    return create_model("EffectsConfig", __base__=EffectsConfig, __module__=__name__, **fields)
