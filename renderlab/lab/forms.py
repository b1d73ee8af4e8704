"""The lab page's form: controls derived from the scene schema and the method registries.

Nothing here lists a field or a method by hand. The controls of a scene are the simple
fields (a choice, a number, a flag, three numbers) of its validated models, read off their
pydantic field types: ``render.*`` (:class:`~renderlab.config.schema.RenderSettings`), the
options block ``render.<method>`` of every registered method that has one (shown when that
method is chosen), ``image.*``, ``camera.*``, ``lights[i].*``, ``materials.<name>.*`` and
``objects[i].*``. A field validated by a stage's registry (``render.visibility``,
``render.shading``, ``objects[i].shading``) offers that registry's methods with their
summaries, so a method registered at run time appears with no change here. An int field
that a validator of its own narrows (``render.samples``: the supported sample counts, not
every number between its bounds) offers the values the model accepts, found by asking the
model (:func:`accepted_ints`), and its hint lists them.

A control's value is what a dotted override writes after ``=`` (YAML flow: ``0.5``,
``[0.9, 0.2, 0.2]``, ``true``, ``gouraud``); the page sends the changed ones back as
overrides, :func:`overrides_from` checks their paths are controls, and the loader does all
the validation, so a bad value gets the command line's own one-line error, which
:func:`error_controls` ties back to the control it concerns.
"""

from __future__ import annotations


import re
import types
import typing
from dataclasses import asdict, dataclass, field, replace

import annotated_types as at
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from renderlab.config import schema
from renderlab.config._messages import path_text
from renderlab.config.docs import accepted_ints
from renderlab.config.overrides import _tokens
from renderlab.registry import SHADING, VISIBILITY

__all__ = ["Control", "scene_controls", "overrides_from", "error_controls", "value_text",
           "accepted_ints"]


@dataclass
class Control:
    """One form control.

    Attributes
    ----------
    path : str
        The override path, written as the loader writes field paths (``objects[0].shading``).
    label : str
    kind : {"choice", "int", "float", "bool", "vec3", "color"}
    value : str
        The current value as an override writes it (``""`` for an unset optional).
    group : str
        The form section (``render``, ``light 1 (point)``, ``material red``).
    choices : list of dict
        ``{"value", "summary"}`` for a choice (``value`` ``""`` is "unset": inherit). An
        int field whose own validator accepts only some values between its bounds is a
        choice of exactly those (:func:`accepted_ints`).
    limits : str
        The schema's constraint, for the hint (``> 0``, ``>= 0, <= 1``, ``one of 1, 4, 8``).
    method : str or None
        For a method's options block: shown only while that method is chosen.
    description : str
    """

    path: str
    label: str
    kind: str
    value: str
    group: str
    choices: list = field(default_factory=list)
    limits: str = ""
    method: str | None = None
    description: str = ""


def _registry_of(metadata) -> object | None:
    """The registry whose names validate a field carrying ``metadata``, if any."""
    for registry, alias in ((VISIBILITY, schema.Visibility), (SHADING, schema.Shading)):
        marks = typing.get_args(alias)[1:]
        if any(m is a for m in metadata for a in marks):
            return registry
    return None


def _flatten(metadata) -> list:
    out = []
    for m in metadata:
        out += _flatten(m.metadata) if isinstance(m, FieldInfo) else [m]
    return out


def _strip(tp, metadata=()):
    """(type, metadata, optional) with Annotated and Optional peeled off."""
    metadata, optional = list(metadata), False
    while True:
        if typing.get_origin(tp) is typing.Annotated:
            metadata += _flatten(tp.__metadata__)
            tp = tp.__origin__
            continue
        if typing.get_origin(tp) in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) == 1 and len(args) < len(typing.get_args(tp)):
                tp, optional = args[0], True
                continue
        return tp, metadata, optional


def _limits(metadata) -> str:
    lo = next((f">= {m.ge:g}" for m in metadata if isinstance(m, at.Ge)), None) or \
        next((f"> {m.gt:g}" for m in metadata if isinstance(m, at.Gt)), None)
    hi = next((f"<= {m.le:g}" for m in metadata if isinstance(m, at.Le)), None) or \
        next((f"< {m.lt:g}" for m in metadata if isinstance(m, at.Lt)), None)
    return ", ".join(x for x in (lo, hi) if x)


def _kind(info: FieldInfo, model_cls=None, name: str | None = None):
    """(kind, choices, limits) of a simple field, or None for one the form leaves out."""
    tp, metadata, optional = _strip(info.annotation, info.metadata)
    registry = _registry_of(metadata)
    unset = [{"value": "", "summary": "unset (inherit)"}] if optional else []
    if registry is not None:
        return "choice", unset + [{"value": m.name, "summary": m.summary}
                                  for m in registry.values()], ""
    if typing.get_origin(tp) is typing.Literal:
        return "choice", unset + [{"value": str(v), "summary": ""}
                                  for v in typing.get_args(tp)], ""
    if tp is bool:
        return "bool", [], ""
    if tp is int:
        accepted = accepted_ints(model_cls, name, metadata) if name else None
        if accepted is not None:
            return "choice", unset + [{"value": str(v), "summary": ""} for v in accepted], \
                "one of " + ", ".join(map(str, accepted))
        return "int", [], _limits(metadata)
    if tp is float:
        return "float", [], _limits(metadata)
    if typing.get_origin(tp) is tuple:
        items = [_strip(a) for a in typing.get_args(tp)]
        if len(items) == 3 and all(t is float for t, _, _ in items):
            color = any(getattr(m, "func", None) is schema._grey_to_rgb for m in metadata)
            return ("color" if color else "vec3"), [], _limits(items[0][1])
    return None


def value_text(value) -> str:
    """``value`` as an override writes it (YAML flow); ``""`` for None."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _model_controls(model: BaseModel, prefix: tuple, group: str, method=None,
                    skip=()) -> list[Control]:
    out = []
    for name, info in type(model).model_fields.items():
        if name in skip or info.exclude:
            continue
        kind = _kind(info, type(model), name)
        if kind is None:
            continue
        kind, choices, limits = kind
        if kind == "choice" and len(choices) < 2:      # a model's discriminator (type)
            continue
        out.append(Control(path_text(prefix + (name,)), name.replace("_", " "), kind,
                           value_text(getattr(model, name)), group, choices, limits, method,
                           info.description or ""))
    return out


def _render_blocks(render):
    """(name, model) of ``render``'s nested settings blocks other than the methods'
    options and the depth cue (whose keys only mean something together): shadow maps,
    ambient occlusion."""
    out = []
    for name, info in type(render).model_fields.items():
        tp, _, _ = _strip(info.annotation, info.metadata)
        if (isinstance(tp, type) and issubclass(tp, BaseModel) and name != "depth_cue"):
            out.append((name, tp))
    return out


def scene_controls(scene) -> list[Control]:
    """Every control of ``scene`` (a validated Scene), in form order.

    Returns
    -------
    list of Control
    """
    out = _model_controls(scene.render, ("render",), "render")
    for name, model in _render_blocks(scene.render):
        block = getattr(scene.render, name)
        controls = _model_controls(block if block is not None else model(), ("render", name),
                                   name.replace("_", " "))
        if block is None:  # unset: its keys blank, a value given sets the block
            controls = [replace(c, value="") for c in controls]
        out += controls
    for name in list(VISIBILITY.names()) + list(SHADING.names()):
        options = getattr(scene.render, name, None)
        if isinstance(options, BaseModel):
            out += _model_controls(options, ("render", name), f"{name} options", method=name)
    out += _model_controls(scene.image, ("image",), "image", skip=("max_side",))
    out += _model_controls(scene.camera, ("camera",), f"camera ({scene.camera.type})")
    for i, light in enumerate(scene.lights):
        out += _model_controls(light, ("lights", i), f"light {i} ({light.type})")
    for name, material in scene.materials.items():
        out += _model_controls(material, ("materials", name), f"material {name}")
    for i, obj in enumerate(scene.objects):
        out += _model_controls(obj, ("objects", i), f"object {i} ({obj.name or obj.shape.type})")
    return out


def form_json(scene) -> dict:
    """The form as the page reads it: ``{"controls": [...]}`` (each a Control's fields)."""
    return {"controls": [asdict(c) for c in scene_controls(scene)]}


def _canonical(path: str) -> str | None:
    try:
        return path_text(_tokens(path))
    except ValueError:
        return None


def overrides_from(values: dict, controls: list[Control] | None = None) -> list[str]:
    """``{path: text}`` from the page as ``path=text`` overrides, in the order given.

    Every path must name a control when ``controls`` is given (the page sends nothing
    else); texts are passed through unchanged, for the loader to validate.

    Raises
    ------
    ValueError
        For a path that is not a control, or a value that is not a string.
    """
    known = None if controls is None else {c.path for c in controls}
    out = []
    for path, text in values.items():
        if not isinstance(text, str) or not isinstance(path, str):
            raise ValueError(f"{path!r}: expected the value as text")
        canon = _canonical(path)
        if canon is None or (known is not None and canon not in known):
            raise ValueError(f"{path!r}: not a control of this scene")
        out.append(f"{canon}={text.strip()}")
    return out


_LOCATED = re.compile(r"^(?P<line>\d+):(?P<col>\d+): ")


def _field_of(line: str, label: str, overrides: list[str]) -> tuple[str | None, str | None]:
    """(override text, field path) of one loader line."""
    rest = line[len(label) + 1:].lstrip() if label and line.startswith(label + ":") else line
    for text in overrides:
        head = f"override {text!r}: "
        if rest.startswith(head):
            rest = rest[len(head):]
            break
    else:
        text = None
        rest = _LOCATED.sub("", rest)
    fieldpath = rest.split(": ", 1)[0] if ": " in rest else None
    return text, fieldpath


def _under(path: str, control: str) -> bool:
    return path == control or path.startswith((control + ".", control + "["))


def error_controls(lines: list[str], label: str, overrides: list[str],
                   controls: list[Control]) -> list[dict]:
    """Tie each error line to the control it concerns.

    Parameters
    ----------
    lines : list of str
        ``SceneError.problems`` (each the line the CLI prints after ``renderlab: error:``).
    label : str
        The scene path the loader was given (each line starts with it).
    overrides : list of str
        The overrides sent, ``path=text``.
    controls : list of Control

    Returns
    -------
    list of dict
        ``{"line", "control"}``: the control whose path is the longest prefix of the
        line's field path, else the control of the override the line names, else None.
    """
    paths = sorted((c.path for c in controls), key=len, reverse=True)
    out = []
    for line in lines:
        text, fieldpath = _field_of(line, label, overrides)
        hit = None
        if fieldpath is not None:
            canon = _canonical(fieldpath) or fieldpath
            hit = next((p for p in paths if _under(canon, p)), None)
        if hit is None and text is not None:
            canon = _canonical(text.split("=", 1)[0])
            hit = next((p for p in paths if canon is not None and _under(canon, p)), None)
        out.append({"line": line, "control": hit})
    return out
