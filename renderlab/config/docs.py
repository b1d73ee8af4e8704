"""``docs/scene-format.md``, generated from the scene schema and the method registries.

The reference of the scene file is made, not written by hand. It lists every key of
:class:`~renderlab.config.schema.Scene` and of the blocks under it, each with its type,
allowed values, default, description and an example, and every registered visibility and
shading method with its one-line summary and its options. Where the text comes from:

* a key's description: the ``#:`` comment above its field (``schema.py``, or a method's
  options model), else the field's ``description``;
* a block's introduction: its model's docstring;
* a key's example: :data:`EXAMPLES`, else the default (a flag's example is its opposite).
  The examples of one block, taken together, must validate as that block, and each block's
  example is shown as YAML below its table;
* the methods: the registries (:data:`renderlab.registry.VISIBILITY`,
  :data:`~renderlab.registry.SHADING`), their summaries, ``needs`` and options;
* the prose between them (rules, units, conventions, overrides, sweeps): this module's
  template, with the limits read from :data:`renderlab.tolerances.TOL`.

A key the generator cannot describe (no comment and no description, no example and no
default, a type it does not know) raises :class:`DocsError`, so a new field cannot go
undocumented: ``make docs`` and ``tests/test_docs.py`` fail until it is described.

Examples
--------
Rewrite the file, or check that it is current (exit status 1 when it is stale)::

    python -m renderlab.config.docs            # make docs
    python -m renderlab.config.docs --check
"""

from __future__ import annotations

import argparse
import difflib
import functools
import inspect
import json
import re
import sys
import types
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel, BeforeValidator, PlainValidator, ValidationError
from pydantic.fields import FieldInfo

from renderlab.config import schema
from renderlab.config.schema import Scene
from renderlab.registry import INPUTS, SHADING, VISIBILITY
from renderlab.tolerances import TOL

__all__ = ["DOC_PATH", "EXAMPLES", "NOT_IN_FORMAT", "DocsError", "generate", "write",
           "is_current", "main", "accepted_ints"]

#: Where the generated page lives in a checkout.
DOC_PATH = Path(__file__).resolve().parents[2] / "docs" / "scene-format.md"

#: The command that regenerates the page (named in its header and in error messages).
COMMAND = "make docs"


class DocsError(ValueError):
    """The schema holds something the generator cannot document; the message says what to
    add, and where."""


# --------------------------------------------------------------------------- examples
#: One example value per key, by ``"Model.field"`` (the model that declares the field).
#: A key missing here shows its default (a flag: the opposite of its default); a key with
#: neither must be listed. The examples of one model, together, validate as that model.
EXAMPLES: dict[str, Any] = {
    "Scene.name": "table-top",
    "Scene.sweep": {"render.shading": ["flat", "gouraud", "phong"],
                    "render.visibility": ["zbuffer", "scanline"]},
    "Image.width": 640,
    "Image.height": 480,
    "Image.background": [0.05, 0.05, 0.08],
    "Image.max_side": 16384,
    "_CameraBase.origin": [0, 1.5, 6],
    "_CameraBase.target": [0, 0.5, 0],
    "_CameraBase.up": [0, 1, 0],
    "_CameraBase.near": 0.5,
    "_CameraBase.far": 50,
    "_CameraBase.fit": True,
    "PerspectiveCamera.fov": 30,
    "PerspectiveCamera.fov_axis": "x",
    "OrthographicCamera.height": 4.0,
    "Material.ka": [0.1, 0.02, 0.02],
    "Material.kd": [0.8, 0.1, 0.1],
    "Material.ks": 0.4,
    "Material.shininess": 40,
    "Material.opacity": 0.5,
    "SceneObject.name": "ball",
    "SceneObject.shape": {"type": "sphere", "subdivisions": 4},
    "SceneObject.material": "red",
    "SceneObject.shading": "gouraud",
    "SceneObject.normal_weighting": "area",
    "Transform.scale": [1, 0.5, 1],
    "Transform.rotate": [{"axis": [0, 1, 0], "angle": 30}, {"axis": [1, 0, 0], "angle": -10}],
    "Transform.translate": [0, 1, 0],
    "Rotation.axis": [0, 1, 0],
    "Rotation.angle": 30,
    "Sphere.subdivisions": 4,
    "UVSphere.stacks": 24,
    "UVSphere.slices": 48,
    "Plane.size": [10, 6],
    "Cylinder.segments": 48,
    "Cone.segments": 48,
    "Torus.major": 1.5,
    "Torus.minor": 0.4,
    "Torus.segments": 64,
    "Torus.rings": 24,
    "Polygons.vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
    "Polygons.faces": [[0, 1, 2, 3]],
    "MeshFile.path": "meshes/house.obj",
    "AmbientLight.intensity": 0.1,
    "PointLight.position": [3, 4, 5],
    "PointLight.intensity": [20, 18, 16],
    "PointLight.attenuation": [1, 0, 0.1],
    "DirectionalLight.direction": [-1, -1, -0.5],
    "DirectionalLight.intensity": 0.6,
    "AreaLight.center": [0, 4, 0],
    "AreaLight.u": [2, 0, 0],
    "AreaLight.v": [0, 0, 1],
    "AreaLight.radiance": 3,
    "AreaLight.from_object": "lamp",
    "AreaLight.samples": 64,
    "AreaLight.sampling": "grid",
    "DepthCue.near": 2,
    "DepthCue.far": 12,
    "DepthCue.min": 0.2,
    "DepthCue.max": 1.0,
    "RenderSettings.visibility": "abuffer",
    "RenderSettings.backface_culling": "on",
    "RenderSettings.shading": "gouraud",
    "RenderSettings.specular": "blinn",
    "RenderSettings.samples": 4,
    "RenderSettings.shadows": "ray",
    "ShadowMapSettings.size": 2048,
    "Material.emission": [4, 3.6, 3],
    "AmbientOcclusion.rays": 64,
    "AmbientOcclusion.distance": 2.0,
    "ShadowMapSettings.pcf": 5,
    "PointLight.shadows": "shadow_map",
    "DirectionalLight.shadows": "none",
    "AreaLight.shadows": "ray",
    "RenderSettings.sample_pattern": "halton",
    "RenderSettings.coverage": "exact",
    "Output.formats": ["png", "tiff_cmyk"],
    "Output.color_model": "cmyk",
    "Reference.kind": "analytic",
    "Reference.spp": 1024,
    "Reference.variant": "scalar_rgb",
    "Reference.max_depth": 16,
    "Expect.max_rmse": 0.02,
    "Expect.max_visibility_mismatch": 0.001,
    "Expect.p50_abs_error": 0.005,
    "Expect.p95_abs_error": 0.02,
    "Expect.p99_abs_error": 0.05,
}

#: Keys whose example is shown in their row but left out of their block's example, since
#: they exclude keys the example has, by ``"Model.field"``.
ALTERNATIVE_KEYS = {"AreaLight.from_object"}

#: Type texts that say more than the annotation does, by ``"Model.field"``.
TYPE_TEXT = {
    "Scene.sweep": ("mapping of override paths to lists of values", ""),
    "_CameraBase.fit": ("boolean or list of object names", ""),
    "PointLight.attenuation": ("[a0, a1, a2]", "each >= 0, not all 0"),
}

#: Keys people write that are not in the format: (the block's model, what they wrote,
#: the keys of that model to use instead, what to do). The generator checks that each
#: wrong key is refused and each replacement exists.
NOT_IN_FORMAT = (
    (schema.Material, "color", ("kd", "ka", "ks"),
     "a surface's colour is its diffuse coefficient `kd`; `ka` (ambient, defaults to `kd`) "
     "and `ks` (the highlight) are colours too"),
    (schema.Sphere, "radius", (),
     "every sphere has radius 1; give the object `transform: {scale: 2}` for radius 2"),
    (schema.Cube, "type: box", (),
     "the box is `type: cube`, the cube [-1, 1]^3; `transform: {scale: [2, 0.5, 1]}` makes "
     "a 4 x 1 x 2 box"),
    (schema.AreaLight, "intensity", ("radiance",),
     "an area light emits `radiance` L per unit area; each of its `samples` sub-lights "
     "gets L A / N"),
    (schema.Sphere, "center", (),
     "shapes sit at the origin; move the object with `transform: {translate: [x, y, z]}`"),
    (schema._CameraBase, "position", ("origin", "target"),
     "the camera is `origin` (the eye) looking at `target`"),
    (schema.PointLight, "color", ("intensity",),
     "a light's colour is its `intensity`, one value per channel"),
)


# --------------------------------------------------------------------------- source text
@functools.lru_cache(maxsize=None)
def _source_lines(cls) -> tuple[str, ...]:
    """A class's source lines (finding a class's source parses its module: once each)."""
    try:
        return tuple(inspect.getsource(cls).splitlines())
    except (OSError, TypeError):
        return ()


def _comments(cls) -> dict[str, str]:
    """``{field: text}`` of the ``#:`` comments right above a class's field lines (its own
    and its bases'), the attribute-comment convention Sphinx reads too."""
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass in (BaseModel, object) or not issubclass(klass, BaseModel):
            continue
        lines = _source_lines(klass)
        if not lines:
            continue
        body = [ln for ln in lines[1:] if ln.strip()]
        indent = min((len(ln) - len(ln.lstrip()) for ln in body), default=4)
        pending: list[str] = []
        for ln in lines[1:]:
            stripped = ln.strip()
            at_body = len(ln) - len(ln.lstrip()) == indent
            if at_body and stripped.startswith("#:"):
                pending.append(stripped[2:].strip())
                continue
            m = re.match(r"(\w+)\s*:", stripped) if at_body else None
            if m and pending:
                out[m.group(1)] = " ".join(pending)
            if stripped:
                pending = []
    return out


def _markdown(text: str) -> str:
    """reST to Markdown for the little the schema's comments use: ````x```` is ```x```."""
    return text.replace("``", "`")


def _docstring(cls) -> str:
    """A model's own docstring, as Markdown paragraphs."""
    doc = cls.__dict__.get("__doc__")
    if not doc:
        return ""
    paras = inspect.cleandoc(doc).split("\n\n")
    return _markdown("\n\n".join(" ".join(p.split()) for p in paras))


def _describe(cls, name: str, info: FieldInfo, kind: str) -> str:
    if name == "type" and _literal_values(info.annotation):
        return f"Selects this {kind}."
    text = _comments(cls).get(name) or info.description
    if not text:
        raise DocsError(f"{cls.__name__}.{name}: no description; add a `#:` comment above "
                        f"the field in {_source_file(cls)}")
    text = _markdown(text[0].upper() + text[1:])
    return text if text.endswith(".") else text + "."


def _source_file(cls) -> str:
    try:
        return str(Path(inspect.getsourcefile(cls)).relative_to(DOC_PATH.parents[1]))
    except (TypeError, ValueError):
        return cls.__module__


# --------------------------------------------------------------------------- values
def _flow(value) -> str:
    """``value`` written as YAML flow, as a scene file or an override writes it."""
    if isinstance(value, BaseModel):
        value = value.model_dump(mode="json")
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return str(int(value)) if value.is_integer() and abs(value) < 1e15 else repr(value)
    if isinstance(value, str):
        plain = re.fullmatch(r"[A-Za-z_][\w./-]*", value) and value not in (
            "true", "false", "null")
        return value if plain else json.dumps(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_flow(k)}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    raise DocsError(f"cannot write {value!r} as YAML")


def _sci(x: float) -> str:
    """A limit for prose: 1e+15 -> ``1e15``."""
    mantissa, exp = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(exp)}"


#: Longest line of the YAML examples before a value leaves flow style.
_WIDTH = 88


def _yaml_lines(value: dict, indent: int = 0) -> list[str]:
    """A mapping as block YAML, one key a line; a value stays in flow style while its line
    fits in :data:`_WIDTH` characters."""
    pad, out = " " * indent, []
    for k, v in value.items():
        line = f"{pad}{_flow(k)}: {_flow(v)}"
        if len(line) <= _WIDTH or not isinstance(v, (dict, list)) or not v:
            out.append(line)
        elif isinstance(v, dict):
            out += [f"{pad}{_flow(k)}:"] + _yaml_lines(v, indent + 2)
        else:
            out += [f"{pad}{_flow(k)}:"] + _list_lines(v, indent + 2)
    return out


def _list_lines(items: list, indent: int) -> list[str]:
    """List items as block YAML, ``- `` each (a mapping too long for one line in block
    style below its dash)."""
    pad, out = " " * indent, []
    for item in items:
        line = f"{pad}- {_flow(item)}"
        if len(line) <= _WIDTH or not isinstance(item, dict) or not item:
            out.append(line)
        else:
            sub = _yaml_lines(item, indent + 2)
            out += [f"{pad}- {sub[0].lstrip()}"] + sub[1:]
    return out


def _yaml_block(lines: list[str]) -> list[str]:
    return ["```yaml", *lines, "```", ""]


# --------------------------------------------------------------------------- types
def _flatten(metadata) -> list:
    out = []
    for m in metadata:
        out += _flatten(m.metadata) if isinstance(m, FieldInfo) else [m]
    return out


def _peel(tp, metadata=()) -> tuple[Any, list, bool]:
    """(type, metadata, optional): ``Annotated`` layers and ``Optional`` peeled off."""
    metadata, optional = _flatten(metadata), False
    while True:
        if get_origin(tp) is Annotated:
            args = get_args(tp)
            tp, metadata = args[0], metadata + _flatten(args[1:])
            continue
        if get_origin(tp) in (Union, types.UnionType):
            args = [a for a in get_args(tp) if a is not type(None)]
            if len(args) == 1 and len(args) < len(get_args(tp)):
                tp, optional = args[0], True
                continue
        return tp, metadata, optional


def _literal_values(tp) -> tuple:
    tp = _peel(tp)[0]
    return get_args(tp) if get_origin(tp) is Literal else ()


def _bounds(metadata) -> str:
    parts = []
    for m in metadata:
        for cls, attr, sign in ((at.Ge, "ge", ">="), (at.Gt, "gt", ">"), (at.Le, "le", "<="),
                                (at.Lt, "lt", "<")):
            if isinstance(m, cls):
                parts.append(f"{sign} {_flow(getattr(m, attr))}")
    return ", ".join(parts)


def _min_len(metadata) -> int | None:
    return next((m.min_length for m in metadata if isinstance(m, at.MinLen)), None)


def _registry_of(metadata):
    for registry, alias in ((VISIBILITY, schema.Visibility), (SHADING, schema.Shading)):
        marks = get_args(alias)[1:]
        if any(m is a for m in metadata for a in marks):
            return registry
    return None


def _validator(metadata, kind):
    return next((m for m in metadata if isinstance(m, kind)), None)


def _is_model(tp) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _members(tp) -> list:
    """The model members of a union (tagged or not), peeled; [] when ``tp`` is not one."""
    tp = _peel(tp)[0]
    if get_origin(tp) not in (Union, types.UnionType):
        return []
    return [_peel(m)[0] for m in get_args(tp) if m is not type(None)]


def _key(tp):
    """The anchors' key of a model (itself) or of a union of models (their frozenset)."""
    tp = _peel(tp)[0]
    if _is_model(tp):
        return tp
    members = _members(tp)
    if members and all(_is_model(m) for m in members):
        return frozenset(members)
    return tp


class _Types:
    """Type and allowed-value texts of annotations, linking the sections of blocks."""

    def __init__(self, anchors: dict):
        self.anchors = anchors          # key (see _key) -> (title, anchor)

    def section(self, tp):
        """The anchors' key of the section documenting ``tp`` (a block, a union of
        blocks, or a list or mapping of them), or None."""
        key = _key(tp)
        if isinstance(key, (type, frozenset)) and key in self.anchors:
            return key
        tp = _peel(tp)[0]
        if get_origin(tp) in (list, dict):
            return self.section(get_args(tp)[-1])
        for m in _members(tp):
            found = self.section(m)
            if found is not None:
                return found
        return None

    def link(self, key, text: str) -> str:
        hit = self.anchors.get(key)
        return f"[{text}](#{hit[1]})" if hit else text

    def describe(self, tp, metadata=(), where="") -> tuple[str, str]:
        """(type text, allowed-values text) of a field's annotation and constraints."""
        raw = tp
        tp, metadata, _ = _peel(tp, metadata)
        registry = _registry_of(metadata)
        if registry is not None:
            names = ", ".join(f"`{n}`" for n in registry.names(planned=True))
            return "method name", f"{names} ({self.link(_methods_key(registry), 'the list')})"
        plain = _validator(metadata, PlainValidator)
        if plain is not None:
            return self.phrase(plain.json_schema_input_type, where, plural=False), ""
        before = _validator(metadata, BeforeValidator)
        if before is not None and before.func is schema._grey_to_rgb:
            _, allowed = self.describe(get_args(tp)[0], (), where)
            each = f", each {allowed}" if allowed else ""
            return "colour", f"[r, g, b]{each}; one number n is grey [n, n, n]"
        if before is not None and before.func is schema._scale_to_vec:
            return "[x, y, z] or one number", \
                f"none zero or below {_flow(TOL.zero_scale)} in magnitude"
        if before is not None and before.func is schema._shadow_mode:
            values = ", ".join(f"`{_flow(v)}`" for v in _literal_values(tp))
            return "choice", f"{values} (`false` is `none`)"
        if before is not None:
            raise DocsError(f"{where}: unknown BeforeValidator {before.func.__name__}; "
                            f"teach renderlab/config/docs.py what it accepts")
        values = _literal_values(tp)
        if values:
            return "choice", ", ".join(f"`{_flow(v)}`" for v in values)
        if tp is bool:
            return "boolean", "`true`, `false`"
        if tp is int:
            return "integer", _bounds(metadata)
        if tp is float:
            return "number", _bounds(metadata)
        if tp is str:
            return "string", "not empty" if _min_len(metadata) else ""
        origin, args = get_origin(tp), get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            items = {self.describe(a, (), where) for a in args}
            if len(items) == 1 and next(iter(items))[0] == "number":
                allowed = next(iter(items))[1]
                kind = "[x, y, z]" if len(args) == 3 and not allowed else \
                    f"list of {len(args)} numbers"
                return kind, (f"each {allowed}" if allowed else "")
        n = _min_len(metadata)
        if origin in (list, tuple) and args:
            _, allowed = self.describe(args[0], (), where)
            if not allowed or self.section(args[0]) is not None:
                items = ""
            elif _literal_values(args[0]):
                items = f"items from {allowed}"
            elif allowed.startswith("items "):
                items = f"inner {allowed}"          # a list of lists
            else:
                items = f"items {allowed}"
            parts = [f"at least {n} item{'s' * (n != 1)}" if n else "", items]
            return f"list of {self.phrase(args[0], where)}", ", ".join(x for x in parts if x)
        if origin is dict and args:
            return f"mapping of names to {self.phrase(args[1], where)}", \
                (f"at least {n} entr{'ies' if n != 1 else 'y'}" if n else "")
        key = self.section(raw)
        if key is not None and (_is_model(tp) or _key(raw) == key):
            return self.link(key, "mapping" if _is_model(tp) else "mapping with a `type`"), ""
        members = _members(raw)
        if members:
            return " or ".join(self.phrase(m, where, plural=False) for m in members), ""
        raise DocsError(f"{where}: cannot describe the type {tp!r}; teach "
                        f"renderlab/config/docs.py")

    def phrase(self, tp, where="", plural=True) -> str:
        """A short noun phrase for an item or member type."""
        raw = tp
        tp, _, _ = _peel(tp)
        words = {bool: ("boolean", "booleans"), str: ("string", "strings"),
                 int: ("integer", "integers"), float: ("number", "numbers"),
                 list: ("list of values", "lists of values")}
        if tp in words:
            return words[tp][plural]
        if _literal_values(tp):
            return "names" if plural else "name"
        origin, args = get_origin(tp), get_args(tp)
        if origin is tuple and len(args) == 3 and args[-1] is not Ellipsis:
            return "[x, y, z]"
        if origin in (list, tuple) and args:
            return ("lists of " if plural else "list of ") + self.phrase(args[0], where)
        key = _key(raw)
        if isinstance(key, (type, frozenset)) and key in self.anchors:
            return self.link(key, "mappings" if plural else "mapping")
        members = _members(raw)
        if members:
            return " or ".join(self.phrase(m, where, plural) for m in members)
        raise DocsError(f"{where}: cannot describe the type {tp!r}; teach "
                        f"renderlab/config/docs.py")


# --------------------------------------------------------------------------- rows
def _example(cls, name: str, info: FieldInfo, composites: dict):
    """The example value of ``cls.name``: :data:`EXAMPLES`, a nested block's composite,
    else the default (a flag: the opposite of its default)."""
    for klass in cls.__mro__:
        key = f"{klass.__name__}.{name}"
        if key in EXAMPLES:
            return EXAMPLES[key]
    values = _literal_values(info.annotation)
    if name == "type" and values:
        return values[0]
    tp = _peel(info.annotation)[0]
    if _is_model(tp) and tp in composites:
        return composites[tp]
    if not info.is_required():
        default = info.get_default(call_default_factory=True)
        if isinstance(default, bool):
            return not default
        other = [v for v in values if v != default]
        if other:                               # a choice: show another one than the default
            return other[0]
        if default is not None and default != [] and not isinstance(default, BaseModel):
            return default
    raise DocsError(f"{cls.__name__}.{name}: no example and no default; add "
                    f"'{cls.__name__}.{name}' to EXAMPLES in renderlab/config/docs.py")


#: Keys that are required unless another key is given: ``"Model.field"`` -> that key.
REQUIRED_UNLESS = {f"AreaLight.{k}": "from_object" for k in ("center", "u", "v", "radiance")}


def _default_text(info: FieldInfo, where: str = "") -> str:
    if where in REQUIRED_UNLESS:
        return f"required unless `{REQUIRED_UNLESS[where]}`"
    if info.is_required():
        return "required"
    default = info.get_default(call_default_factory=True)
    if default is None:
        return "unset"
    if isinstance(default, BaseModel):
        return "all defaults"
    return f"`{_flow(default)}`"


def _fields(cls) -> dict:
    """The keys of a scene model, ``type`` first (fields the loader sets, such as
    ``source``, are not keys)."""
    keys = {n: f for n, f in cls.model_fields.items() if not f.exclude}
    return dict(sorted(keys.items(), key=lambda kv: kv[0] != "type"))


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


_HEADER = ["| key | type | allowed | default | description | example |",
           "|---|---|---|---|---|---|"]


class _Writer:
    """The page being written: section anchors, type texts, the blocks' examples."""

    def __init__(self):
        self.anchors: dict = {}
        self.types = _Types(self.anchors)
        self.composites: dict = {}

    @staticmethod
    def slug(title: str) -> str:
        """GitHub's heading anchor: lower case, punctuation other than ``-`` and ``_``
        dropped, spaces as ``-``."""
        return re.sub(r"[^\w\- ]", "", title.lower()).replace(" ", "-")

    def plan(self, key, title: str) -> None:
        """Reserve a section (``key``: a model, a union of models, or a string)."""
        key = key if isinstance(key, str) else _key(key)
        anchor = self.slug(title)
        if any(a == anchor for _, a in self.anchors.values()):
            raise DocsError(f"two sections would share the anchor #{anchor}")
        self.anchors[key] = (title, anchor)

    def heading(self, level: int, key) -> str:
        key = key if isinstance(key, str) else _key(key)
        return f"{'#' * level} {self.anchors[key][0]}"

    def rows(self, cls, kind: str, path: str) -> list[str]:
        """The table of ``cls``'s keys."""
        out = list(_HEADER)
        for name, info in _fields(cls).items():
            where = f"{path}.{name}" if path else name
            tp, allowed = next((TYPE_TEXT[f"{k.__name__}.{name}"] for k in cls.__mro__
                                if f"{k.__name__}.{name}" in TYPE_TEXT), None) or \
                self.types.describe(info.annotation, info.metadata, where)
            if tp == "integer":
                accepted = accepted_ints(cls, name, _peel(info.annotation, info.metadata)[1])
                if accepted:
                    allowed = "one of " + ", ".join(map(str, accepted))
            section = self.types.section(info.annotation)
            if section is not None and f"{cls.__name__}.{name}" not in EXAMPLES:
                example = f"[below](#{self.anchors[section][1]})"
            else:
                example = f"`{name}: {_flow(_example(cls, name, info, self.composites))}`"
            out.append("| " + " | ".join(_cell(x) for x in (
                f"`{name}`", tp, allowed, _default_text(info, f"{cls.__name__}.{name}"),
                _describe(cls, name, info, kind), example)) + " |")
        return out

    def composite(self, cls, extra: dict | None = None) -> dict:
        """Every key's example of ``cls`` together; it must validate as ``cls``."""
        value = {name: _example(cls, name, info, self.composites)
                 for name, info in _fields(cls).items()
                 if f"{cls.__name__}.{name}" not in ALTERNATIVE_KEYS}
        value.update(extra or {})
        try:
            cls.model_validate(value)
        except ValidationError as exc:
            raise DocsError(f"the examples of {cls.__name__} do not validate together: "
                            f"{exc}") from None
        self.composites[cls] = value
        return value


#: The most values probed between an int field's bounds (beyond it, the bounds are the hint).
_MAX_PROBED = 1024


def _int_bounds(metadata) -> tuple[int | None, int | None]:
    lo = next((int(m.ge) for m in metadata if isinstance(m, at.Ge)), None)
    if lo is None:
        lo = next((int(m.gt) + 1 for m in metadata if isinstance(m, at.Gt)), None)
    hi = next((int(m.le) for m in metadata if isinstance(m, at.Le)), None)
    if hi is None:
        hi = next((int(m.lt) - 1 for m in metadata if isinstance(m, at.Lt)), None)
    return lo, hi


def _has_validator(model_cls, name: str) -> bool:
    decorators = getattr(model_cls, "__pydantic_decorators__", None)
    return decorators is not None and any(
        name in d.info.fields or "*" in d.info.fields
        for d in decorators.field_validators.values())


def accepted_ints(model_cls, name: str, metadata) -> list[int] | None:
    """The values of int field ``name`` that ``model_cls`` accepts, when a validator of its
    own accepts fewer than its bounds allow (``render.samples``: ``>= 1, <= 64`` in the
    field, the supported sample counts in its validator).

    Each value between the bounds is validated by the model itself, so the schema stays
    the one source of the values. A value counts as accepted when the model reports no
    problem at that field (other fields' problems are not the question).

    Parameters
    ----------
    model_cls : type of pydantic.BaseModel or None
    name : str
        The field.
    metadata : list
        The field's constraints (``annotated_types`` bounds among them).

    Returns
    -------
    list of int or None
        The accepted values in order; None when the field has no validator of its own,
        no finite bounds (or more than :data:`_MAX_PROBED` values between them), or when
        its validator accepts every value between them.
    """
    if model_cls is None or not _has_validator(model_cls, name):
        return None
    lo, hi = _int_bounds(metadata)
    if lo is None or hi is None or not 0 < hi - lo + 1 <= _MAX_PROBED:
        return None
    out = []
    for v in range(lo, hi + 1):
        try:
            model_cls.model_validate({name: v})
        except ValidationError as exc:
            if any(tuple(e["loc"][:1]) == (name,) for e in exc.errors(include_url=False)):
                continue
        except Exception:  # noqa: BLE001  a validator needing more context: not probed
            return None
        out.append(v)
    return out if out and len(out) < hi - lo + 1 else None


# --------------------------------------------------------------------------- methods
#: What a method's ``needs`` / ``produces`` mean to someone writing a scene.
_NEEDS_TEXT = {
    "face_opacity": "renders materials with `opacity` < 1, composited in depth order",
    "subsamples": "keeps a coverage mask over the `render.samples` of each pixel",
    "culling": "removes back faces of every object, whatever `render.backface_culling` says "
               "(back-face detection is the method)",
    "vertex_normals": "reads vertex normals: smooth on objects with `smooth: true`",
    "sample_pattern": "samples where `render.sample_pattern` puts them",
    "coverage": "with `render.coverage: exact` weighs each surface by its area clipped to "
                "the pixel",
    "fragment_lists": "keeps every surface that covers a pixel",
    "record": "`renderlab explain` draws what it did",
}


def _methods_key(registry) -> str:
    """The anchors' key of a stage's method list."""
    return f"methods:{registry.stage}"


def _method_notes(method, anchors: dict) -> str:
    notes = [_NEEDS_TEXT.get(k, INPUTS[k]) for k in sorted(method.needs | method.produces)]
    if method.equivalent:
        notes.append(f"with no transparent material, 1 sample and `coverage: samples` it runs as "
                     f"`{method.equivalent}`, which gives the same image")
    if method.options is not None:
        title, anchor = anchors[method.options]
        notes.append(f"options: [{title.strip('`')}](#{anchor})")
    return "; ".join(notes)


def _method_table(registry, anchors: dict) -> list[str]:
    out = ["| name | what it does | notes |", "|---|---|---|"]
    for m in registry.values():
        title, _, what = m.summary.partition(":")
        text = f"{title.strip()}: {what.strip()}" if what else title.strip()
        out.append("| " + " | ".join(_cell(x) for x in (
            f"`{m.name}`", text, _method_notes(m, anchors))) + " |")
    for name, why in registry.planned.items():
        out.append(f"| `{name}` | not available yet: {_cell(why)} | validates; the render "
                   f"stops with `not available yet` |")
    return out


# --------------------------------------------------------------------------- template
def _intro() -> list[str]:
    return [
        "# The scene file",
        "",
        f"<!-- Generated by `{COMMAND}` (python -m renderlab.config.docs) from "
        "renderlab/config/schema.py and the method registries. Edit those, not this file: "
        "tests/test_docs.py fails when it is out of date. -->",
        "",
        "A scene is one YAML file: what is in the world, what it is made of, how it is lit, "
        "where the eye is, and which of the chapter's methods draw it. This page lists "
        "every key the file may hold. It is generated from the schema the loader "
        "validates with, so it lists exactly what `renderlab validate` accepts. The "
        "scenes in `configs/` show the format at work; [design.md](design.md) explains "
        "what happens to a scene once it is loaded.",
        "",
        "## Rules every scene file follows",
        "",
        "- **Unknown keys are errors.** A misspelt key never passes silently; the message "
        "names the closest known key when there is one.",
        "- **Every problem is one line**, `file:line:col: path: message`, with the key's "
        "path written as in overrides (`objects[2].material`), what was expected and what "
        "was found. All of a file's problems are reported at once.",
        "- **Numbers are finite.** NaN and infinity are refused, and so is any number "
        f"beyond {_sci(TOL.max_magnitude)} in magnitude, mesh vertices included.",
        "- **YAML 1.2 scalars.** Only `true` and `false` are booleans (`on` and `yes` are "
        "strings), dates stay strings, and `1e-3` is a number.",
        "- **Required and optional.** A key whose default reads *required* must be given; "
        "any other key may be left out. *unset* means the key has no value until given; "
        "its description says what that means.",
        "- **Paths are relative to the scene file.** A mesh's `path` is read from the "
        "scene file's folder; absolute paths work too.",
        "- **Validation reads the mesh files**, so a scene that validates is one that "
        "loads.",
        f"- **Sizes are capped.** An image side at {schema.MAX_IMAGE_SIDE} pixels unless "
        f"`image.max_side` raises it; a perspective camera's far / near at "
        f"{_sci(TOL.max_far_near)}, beyond which the depth test cannot tell surfaces apart.",
        "",
        "In the tables, `objects[i]` stands for any item of the `objects` list and "
        "`materials.<name>` for any entry of the `materials` mapping. A *colour* is linear "
        "RGB, three numbers, or one number for grey; *[x, y, z]* is a point or a vector in "
        "world units.",
        "",
    ]


_EXAMPLE_SCENE = """\
name: table-top                  # optional: the file's stem otherwise
image:
  width: 320
  height: 240
  background: [0.05, 0.05, 0.08]   # linear RGB
camera:                          # perspective unless `type: orthographic` (then `height`)
  origin: [0, 2, 7]
  target: [0, 0.5, 0]
  fov: 35                        # degrees, along fov_axis (y: the image height)
materials:
  red:   {kd: [0.8, 0.15, 0.1], ks: 0.4, shininess: 40}   # ka defaults to kd
  glass: {kd: [0.2, 0.4, 0.9], ks: 0.6, shininess: 80, opacity: 0.5}
  wood:  {kd: [0.55, 0.4, 0.25]}                         # ks 0: no highlight
  grey:  {kd: 0.7}                                        # one number: grey
objects:
  - name: floor
    shape: {type: plane, size: [12, 12]}     # xz-plane, facing +y
    material: wood
  - name: ball
    shape: {type: sphere, subdivisions: 4}   # radius 1: scale it for another size
    material: red
    smooth: true                             # vertex normals, for Gouraud and Phong
    transform: {scale: 0.8, translate: [-1.2, 0.8, 0]}
  - name: block
    shape: {type: cube}                      # [-1, 1]^3
    material: glass                          # opacity < 1: needs the A-buffer
    transform:
      scale: [0.6, 0.5, 0.6]
      rotate: {axis: [0, 1, 0], angle: 30}   # degrees
      translate: [1.3, 0.5, 0]
  - name: house
    shape: {type: mesh, path: meshes/house.obj}   # relative to this file
    material: grey
    transform: {rotate: {axis: [0, 1, 0], angle: -25}, translate: [0.2, 0, -3]}
  - name: mat
    shape:                                   # a polygon written out
      type: polygons
      vertices: [[-0.5, 0.01, 1.5], [0.5, 0.01, 1.5], [0.5, 0.01, 2.5], [-0.5, 0.01, 2.5]]
      faces: [[0, 3, 2, 1]]                  # counter-clockwise seen from above
    material: red
lights:
  - {type: ambient, intensity: 0.08}
  - {type: point, position: [3, 5, 4], intensity: [30, 30, 30]}   # falls off as 1/d^2
  - {type: directional, direction: [-1, -2, -1], intensity: 0.3}  # the way it travels
  - {type: area, center: [0, 4, 0], u: [2, 0, 0], v: [0, 0, 1], radiance: 2, samples: 16}
render:
  visibility: abuffer            # the method that composites transparency
  shading: phong
  specular: blinn
  samples: 4
  depth_cue: {near: 4, far: 14, min: 0.4}
output:
  formats: [png, exr]
reference:
  kind: textbook
  spp: 256
expect:
  max_rmse: 0.05
"""


def _complete_example() -> list[str]:
    return [
        "## A complete scene",
        "",
        "Most keys can be left out. This scene uses a good part of the format at once; "
        "saved next to a folder `meshes/` holding `configs/meshes/house.obj`, it renders "
        "with `renderlab render`. A mesh file gives a starting point too: `renderlab "
        "render model.obj --print-scene > scene.yaml` writes the scene renderlab would "
        "render for that mesh.",
        "",
        *_yaml_block(_EXAMPLE_SCENE.rstrip("\n").splitlines()),
    ]


def _where(model) -> str:
    return {schema.Material: "a material", schema.Sphere: "a sphere", schema.Cube: "a shape",
            schema.AreaLight: "an area light", schema._CameraBase: "the camera",
            schema.PointLight: "a light"}.get(model, f"`{model.__name__}`")


def _not_in_format() -> list[str]:
    out = ["## Keys that are not in the format", "",
           "Habits from other renderers that this format refuses, and what to write "
           "instead:", "",
           "| written | in | instead |", "|---|---|---|"]
    for model, wrong, instead, text in NOT_IN_FORMAT:
        fields = _fields(model)
        key, _, value = wrong.partition(": ")
        if value and value in schema.SHAPE_TYPES:
            raise DocsError(f"NOT_IN_FORMAT: {wrong!r} is a shape type now")
        if not value and key in fields:
            raise DocsError(f"NOT_IN_FORMAT: {model.__name__} has a key {key!r} now")
        missing = [k for k in instead if k not in fields]
        if missing:
            raise DocsError(f"NOT_IN_FORMAT: {model.__name__} has no key {missing[0]!r}")
        out.append(f"| `{wrong}` | {_where(model)} | {_cell(text)} |")
    return out + [""]


def _units() -> list[str]:
    return [
        "## Units and conventions",
        "",
        "**Space.** World space is right-handed with +y up, unless the camera's `up` says "
        "otherwise. Lengths have no unit: a scene is in whatever unit its numbers are "
        "written in, and light falloff counts distance in the same unit. Angles are "
        "degrees (`fov`, `rotate.angle`). The camera looks from `origin` toward `target`; "
        "*view depth* is the distance along that direction, positive in front of the eye "
        "(`near`, `far`, `depth_cue`, the EXR's depth channel).",
        "",
        "**Pictures.** Pixel (row i, column j) has its centre at (j + 0.5, i + 0.5), row 0 "
        "at the top, as in Mitsuba, so a render and its reference line up pixel for pixel. "
        "With `render.samples` above 1 each pixel is sampled on a stratified grid and the "
        "samples are averaged.",
        "",
        "**Shapes and faces.** Every shape is built in its canonical place, given with each "
        "shape below, and then moved by its object's `transform`: scale, then the "
        "rotations in order, then translate. Rotations are right-handed: a positive angle "
        "about +z takes +x toward +y. Faces are counter-clockwise seen from their front "
        "and a primitive's fronts face outward; write `polygons` the same way. A "
        "mirroring scale keeps faces outward.",
        "",
        "**Colour.** Colours, coefficients and light intensities are linear RGB, one number "
        "per channel; a single number is the same in all three. Nothing is clamped while "
        "rendering, so a surface may come out brighter than 1. Only the written files "
        "clamp to [0, 1]: `image.png` is sRGB-encoded (the piecewise IEC 61966-2-1 curve, "
        "8 bit), while `image.exr` stays linear float. CMYK output converts the "
        "sRGB-encoded values, the ones a printer would receive.",
        "",
        "**Light.** The illumination model is the course's:",
        "",
        "```",
        "I = Ia Ka + sum over lights of  fatt IL (Kd max(N.L, 0) + Ks spec)",
        "spec = max(R.V, 0)^n  (render.specular: phong)   or   max(N.H, 0)^n  (blinn)",
        "```",
        "",
        "Ia is the sum of the ambient lights, IL a light's `intensity`, n the material's "
        "`shininess`, and spec is 0 wherever the light is behind the surface (N.L <= 0). "
        "A surface of diffuse coefficient kd lit head-on therefore shows kd I / d^2 under "
        "a point light of intensity I at distance d (the default attenuation, fatt = "
        "1 / d^2), and kd I under a directional light. An area light of radiance L and "
        "area A = |u x v| shines only to the side u x v points to. Its diffuse term is, "
        "by default (`sampling: exact`), kd L N.Phi: Lambert's closed form for the "
        "irradiance from the rectangle, Phi = 1/2 sum theta_i unit(r_i x r_(i+1)) over its "
        "edges seen from the point, the rectangle first cut to the part above the "
        "surface's horizon. Its specular term, and with `sampling: grid` its diffuse term "
        "too, comes from N = `samples` point sub-lights at the centres of a grid of "
        "nearly square cells, each of intensity L (A / N) cos(theta_light). Surfaces are "
        "lit on the side the eye sees. With `render.shadows: none` (the course's local "
        "model) nothing casts shadows; `ray` and `shadow_map` take out of each light's "
        "term the part that other surfaces hide from the point (see render).",
        "",
        "**References.** The Mitsuba 3 reference (`reference:`) computes the same "
        "quantities: the `textbook` kind evaluates this model itself at each ray's first "
        "hit, so its numbers are the course's with no change of units. Only the "
        "path-traced kinds (`physical`, and `direct`, the same stopped at depth 2) hand "
        "the lights to Mitsuba's own emitters, at pi times these intensities (Mitsuba's "
        "diffuse surface divides by pi); they need point lights with inverse-square "
        "attenuation and have no ambient term. An emissive material becomes an area "
        "emitter of radiance `emission` itself (the camera sees radiance unscaled); an "
        "object that is an area light (`from_object`) is that light's only emitter: the "
        "light's radiance is its emission over pi in these units, pi times that in "
        "Mitsuba's, so the camera sees the lamp's emission and the scene is lit alike in "
        "renderlab and the references.",
        "",
    ]


def _overrides() -> list[str]:
    return [
        "## Overrides on the command line",
        "",
        "Any key can be set from the command line, without editing the file, as "
        "`path=value` after the scene (options and overrides go in any order):",
        "",
        "```sh",
        "renderlab render configs/spheres-shading.yaml render.shading=gouraud image.width=320",
        "renderlab render scene.yaml 'lights[1].intensity=[5, 5, 5]' objects.0.smooth=true",
        "renderlab validate scene.yaml 'camera={origin: [0, 0, 5], target: [0, 0, 0]}'",
        "```",
        "",
        "- The path is the one this page uses: keys joined by dots, list items by index "
        "(`objects[0]` or `objects.0`; `objects[-1]` is the last one), mapping entries by "
        "name (`materials.red.kd`).",
        "- The value is YAML in flow style, as a value in the file is written: `0.5`, "
        "`[1, 1, 1]`, `{type: cube}`, `true`, `null`. An override splits at its first "
        "`=`, so the value may hold more (`objects[0].shape.path=meshes/a=b.obj`). Quote "
        "it for the shell when it holds spaces, brackets or `#`.",
        "- Overrides change the file's data before validation, so a bad value gets the "
        "same one-line message as in the file. The path itself is checked against the "
        "schema first: a misspelt key is an error naming the override, never a silent "
        "no-op.",
        "- An override sets a value or adds a key, but cannot add a list item (`lights[2]` "
        "of a two-light list is out of range): set the whole list instead "
        "(`'lights=[{type: ambient, intensity: 1}]'`). `null` clears an optional key "
        "(`expect=null`, `sweep=null`).",
        "",
    ]


def _sweep_text() -> list[str]:
    return [
        "The keys of `sweep` are override paths and each value is a list of values for "
        "its path; the cross product of the lists gives the points, each rendered as the "
        "scene with those overrides (`renderlab sweep FILE`; `renderlab render` refuses a "
        "sweep and says how to render one point). `all` in a list stands for every method "
        "of the stage the path names (`render.visibility`, `render.shading`, "
        "`objects[i].shading`) or every choice of a key with a fixed set "
        "(`render.specular`, a boolean). On the command line `path=v1,v2,...` adds an axis "
        "or replaces the file's values for it (`renderlab sweep s.yaml "
        "render.shading=flat,phong`).",
        "",
        *_yaml_block(["sweep:", "  render.visibility: [all]",
                      "  render.shading: [flat, gouraud, phong]", "  render.samples: [1, 4]"]),
    ]


# --------------------------------------------------------------------------- document
def _tag(model) -> str:
    return str(_literal_values(model.model_fields["type"].annotation)[0])


def _plan_sections(w: _Writer) -> None:
    """Every section's title and anchor, reserved first so tables can link forward."""
    w.plan(Scene, "Top-level keys")
    w.plan(schema.Image, "image")
    w.plan(schema.Camera, "camera")
    for m in _members(schema.Camera):
        w.plan(m, f"camera type: {_tag(m)}")
    w.plan(schema.Material, "materials")
    w.plan(schema.SceneObject, "objects")
    w.plan(schema.Transform, "objects[i].transform")
    w.plan(schema.Rotation, "objects[i].transform.rotate")
    w.plan(schema.Shape, "objects[i].shape")
    for m in _members(schema.Shape):
        w.plan(m, f"shape type: {_tag(m)}")
    w.plan(schema.Light, "lights")
    for m in _members(schema.Light):
        w.plan(m, f"light type: {_tag(m)}")
    w.plan(schema.RenderSettings, "render")
    w.plan(schema.DepthCue, "render.depth_cue")
    w.plan(schema.ShadowMapSettings, "render.shadow_map")
    w.plan(schema.AmbientOcclusion, "render.ambient_occlusion")
    for name, model in _option_models().items():
        w.plan(model, f"render.{name}")
    w.plan(_methods_key(VISIBILITY), "Visibility methods")
    w.plan(_methods_key(SHADING), "Shading methods")
    w.plan(schema.Output, "output")
    w.plan(schema.Reference, "reference")
    w.plan(schema.Expect, "expect")
    w.plan("sweep", "sweep")
    w.plan("units", "Units and conventions")
    w.plan("overrides", "Overrides on the command line")


def _option_models() -> dict:
    """{method name: options model} of every registered method with options."""
    return {**VISIBILITY.options_models(), **SHADING.options_models()}


def _check_coverage(w: _Writer) -> None:
    """Every block reachable from :class:`Scene` has a section (a new block needs one)."""
    seen, todo = set(), [Scene]
    while todo:
        cls = todo.pop()
        if cls in seen:
            continue
        seen.add(cls)
        for name, info in _fields(cls).items():
            stack = [info.annotation]
            while stack:
                tp = _peel(stack.pop())[0]
                if _is_model(tp):
                    if tp not in w.anchors:
                        raise DocsError(f"{cls.__name__}.{name}: the block {tp.__name__} has "
                                        f"no section; add one in renderlab/config/docs.py")
                    todo.append(tp)
                else:
                    stack += [a for a in get_args(tp)
                              if a is not type(None) and a is not Ellipsis
                              and not isinstance(a, (str, int, float))]


def _block(w: _Writer, level: int, cls, path: str, kind: str, example: list[str],
           intro: str | None = None) -> list[str]:
    """One block's section: heading, introduction, table of keys, example."""
    out = [w.heading(level, cls), ""]
    text = _docstring(cls) if intro is None else intro
    if text:
        out += [text, ""]
    out += [f"Keys of `{path}`:", ""] + w.rows(cls, kind, path) + [""]
    return out + _yaml_block(example)


def generate() -> str:
    """The whole of ``docs/scene-format.md``, from the schema and the registries.

    Returns
    -------
    str
        The page (Markdown, ending in one newline).

    Raises
    ------
    DocsError
        A key without a description or an example, a block without a section, examples
        of a block that do not validate together, or a claim of :data:`NOT_IN_FORMAT`
        that is no longer true.
    """
    w = _Writer()
    _plan_sections(w)
    _check_coverage(w)
    out = _intro() + _complete_example() + _not_in_format()

    # the nested blocks' examples first: their parents' examples are made of them
    for cls in (schema.Rotation, schema.Transform, schema.DepthCue, schema.ShadowMapSettings,
                schema.AmbientOcclusion):
        w.composite(cls)
    options = {name: w.composite(model) for name, model in _option_models().items()}

    out += [w.heading(2, Scene), "", "The keys of the file itself:", ""]
    out += w.rows(Scene, "scene", "") + [""]

    out += _block(w, 2, schema.Image, "image", "image",
                  ["image:"] + _yaml_lines(w.composite(schema.Image), 2))

    out += [w.heading(2, schema.Camera), "",
            "Where the eye is and how the world is projected onto the picture. `type` picks "
            "the projection; leave it out for a perspective camera. The keys the two share "
            "are in both tables.", ""]
    for m in _members(schema.Camera):
        out += _block(w, 3, m, "camera", "camera", ["camera:"] + _yaml_lines(w.composite(m), 2))

    out += _block(w, 2, schema.Material, "materials.<name>", "material",
                  ["materials:", "  red:"] + _yaml_lines(w.composite(schema.Material), 4))

    out += _block(w, 2, schema.SceneObject, "objects[i]", "object",
                  ["objects:"] + _list_lines([w.composite(schema.SceneObject)], 2))
    out += _block(w, 3, schema.Transform, "objects[i].transform", "transform",
                  ["transform:"] + _yaml_lines(w.composites[schema.Transform], 2))
    out += _block(w, 3, schema.Rotation, "objects[i].transform.rotate", "rotation",
                  [f"rotate: {_flow(w.composites[schema.Rotation])}"])

    out += [w.heading(3, schema.Shape), "",
            "`shape.type` picks one of these shapes and the other keys are that shape's. "
            "Each is built in its canonical place, described below, and moved from there "
            "by the object's `transform`.", ""]
    for m in _members(schema.Shape):
        out += _block(w, 4, m, "objects[i].shape", "shape",
                      [f"shape: {_flow(w.composite(m))}"])

    out += [w.heading(2, schema.Light), "",
            "A list; each light is a mapping whose `type` picks its kind. Lights add up. "
            "Their units are the course's (see "
            f"[{w.anchors['units'][0].lower()}](#{w.anchors['units'][1]})).", ""]
    for m in _members(schema.Light):
        out += _block(w, 3, m, "lights[i]", "light", ["lights:"] + _list_lines(
            [w.composite(m)], 2))

    render = w.composite(schema.RenderSettings, options)
    out += _block(w, 2, schema.RenderSettings, "render", "render",
                  ["render:"] + _yaml_lines(render, 2))
    out += _block(w, 3, schema.DepthCue, "render.depth_cue", "depth cue",
                  [f"depth_cue: {_flow(w.composites[schema.DepthCue])}"])
    out += _block(w, 3, schema.ShadowMapSettings, "render.shadow_map", "shadow maps",
                  [f"shadow_map: {_flow(w.composites[schema.ShadowMapSettings])}"])
    out += _block(w, 3, schema.AmbientOcclusion, "render.ambient_occlusion",
                  "ambient occlusion",
                  [f"ambient_occlusion: {_flow(w.composites[schema.AmbientOcclusion])}"])
    for name, model in _option_models().items():
        method = VISIBILITY[name] if name in VISIBILITY else SHADING[name]
        more = _docstring(model)
        intro = f"The options of `{name}`, read when `render.{method.stage}` is `{name}`." + (
            f" {more}" if more.strip("`. ") != f"render.{name}" else "")
        out += _block(w, 3, model, f"render.{name}", "option",
                      [f"{name}: {_flow(options[name])}"], intro=intro)
    for registry, text in (
            (VISIBILITY, "The names `render.visibility` accepts, from the method registry. "
                         "Back-face detection runs before each of them on the objects "
                         "`render.backface_culling` selects."),
            (SHADING, "The names `render.shading` and `objects[i].shading` accept, from "
                      "the method registry. Each of them lights with the same "
                      "illumination model; they differ in where it is evaluated.")):
        out += [w.heading(3, _methods_key(registry)), "", text, ""]
        out += _method_table(registry, w.anchors) + [""]

    out += _block(w, 2, schema.Output, "output", "output",
                  ["output:"] + _yaml_lines(w.composite(schema.Output), 2))
    out += _block(w, 2, schema.Reference, "reference", "reference",
                  ["reference:"] + _yaml_lines(w.composite(schema.Reference), 2))
    out += _block(w, 2, schema.Expect, "expect", "expect",
                  ["expect:"] + _yaml_lines(w.composite(schema.Expect), 2))

    out += [w.heading(2, "sweep"), "",
            _describe(Scene, "sweep", Scene.model_fields["sweep"], "scene"), ""]
    out += _sweep_text()
    out += _units() + _overrides()
    text = "\n".join(out).rstrip("\n") + "\n"
    return re.sub(r"\n{3,}", "\n\n", text)


def is_current(path: Path | str = DOC_PATH) -> bool:
    """True when the file at ``path`` is what :func:`generate` makes now."""
    path = Path(path)
    return path.is_file() and path.read_text(encoding="utf-8") == generate()


def write(path: Path | str = DOC_PATH) -> bool:
    """Write the generated page to ``path``; True when that changed the file."""
    path = Path(path)
    text = generate()
    if path.is_file() and path.read_text(encoding="utf-8") == text:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return True


def main(argv=None) -> int:
    """``python -m renderlab.config.docs [--check] [--out PATH]``; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m renderlab.config.docs",
                                     description="Generate docs/scene-format.md from the "
                                                 "scene schema and the method registries.")
    parser.add_argument("--out", default=str(DOC_PATH), help="the file (default: %(default)s)")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 when the file is not current")
    args = parser.parse_args(argv)
    out = Path(args.out)
    try:
        text = generate()
    except DocsError as exc:
        print(f"docs: {exc}", file=sys.stderr)
        return 1
    if args.check:
        old = out.read_text(encoding="utf-8") if out.is_file() else ""
        if old == text:
            print(f"{out}: current")
            return 0
        diff = difflib.unified_diff(old.splitlines(), text.splitlines(), str(out),
                                    "generated", lineterm="", n=1)
        print("\n".join(list(diff)[:40]), file=sys.stderr)
        print(f"{out}: stale; run `{COMMAND}`", file=sys.stderr)
        return 1
    changed = write(out)
    print(f"{out}: {'written' if changed else 'current'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
