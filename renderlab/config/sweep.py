"""Sweeps: a scene's ``sweep:`` block (and command-line choices) expanded into points.

A sweep is the cross product of a few dotted paths' values::

    sweep:
      render.shading: [flat, gouraud, phong]
      render.visibility: [zbuffer, scanline]

is six points. On the command line a choice is ``path=v1,v2,...`` (values split at the
commas outside brackets and quotes, each read as YAML flow, as an override's value is):
``renderlab sweep s.yaml render.shading=flat,gouraud render.visibility=all``. ``all``
lists every method of the stage the path names, from the registry
(``render.visibility`` -> ``VISIBILITY.names()``, ``render.shading`` and
``objects[i].shading`` -> ``SHADING.names()``), or every choice of a field with a fixed
set (``render.specular=all``, ``render.backface_culling=all``, a boolean).

:func:`sweep_points` is a pure function of (scene, choices): the batch runner, the CLI
and a notebook all expand a sweep the same way, and each point's id is the same
everywhere. A point is rendered by loading the scene with the point's overrides
(``load_scene(scene.source, point.overrides)``); its overrides end with ``sweep=null``,
so the point's scene is an ordinary scene (and its run record holds no sweep).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from typing import Iterable

from renderlab.config._messages import show_value
from renderlab.config._schema_walk import unwrap
from renderlab.config._yaml import parse_value
from renderlab.config.overrides import _step_key, _tokens
from renderlab.errors import SceneError

__all__ = ["SweepPoint", "sweep_points", "parse_choice", "point_id", "axes_text",
           "MAX_POINTS", "MAX_ID_LENGTH"]

#: A sweep with more points than this is refused (a typo'd product should not queue
#: millions of renders); the CLI's message says how many there were.
MAX_POINTS = 10_000
#: Longest point id kept as written; longer ones are cut and end in a hash.
MAX_ID_LENGTH = 80
#: Characters a point id keeps; every other one becomes ``-``.
_SAFE = re.compile(r"[^A-Za-z0-9._,=+-]")


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep: one render.

    Attributes
    ----------
    index : int
        Position in the sweep (row-major over the axes, the first axis slowest).
    point_id : str
        Readable, deterministic and filesystem-safe: ``shading=gouraud,visibility=scanline``
        (see :func:`point_id`); the point's folder name.
    choices : tuple of (str, object)
        The axes' values at this point, ``(path, value)`` in axis order.
    overrides : tuple of (str, object)
        Everything to apply to the scene as written to get this point: the plain
        command-line overrides, then ``choices``, then ``("sweep", None)``. Ready for
        ``load_scene(path, overrides)`` or ``scene_from_dict(data, overrides=...)``.
    """

    index: int
    point_id: str
    choices: tuple
    overrides: tuple

    def as_dict(self) -> dict:
        """JSON-ready: index, id, choices as ``{path: value}``, and the overrides as
        ``path=value`` strings that parse back to the same values (command-line form)."""
        return {"index": self.index, "id": self.point_id,
                "choices": {p: v for p, v in self.choices},
                "overrides": [f"{p}={_override_text(v)}" for p, v in self.overrides]}


# --------------------------------------------------------------------------- choices
def _split_top(text: str) -> list[str]:
    """Split at commas outside brackets, braces and quotes."""
    parts, depth, quote, cur = [], 0, None, []
    for ch in text:
        if quote:
            cur.append(ch)
            if ch == quote:
                quote = None
            continue
        if ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    parts.append("".join(cur))
    return parts


def parse_choice(text: str) -> tuple[str, list]:
    """``"render.shading=flat,gouraud"`` -> ``("render.shading", ["flat", "gouraud"])``.

    The path is everything before the first ``=``; the values are split at the commas
    outside brackets and quotes (``lights[0].intensity=[1, 1, 1],[2, 2, 2]`` is two
    values) and each is read as YAML flow. ``all`` stays the string ``"all"``
    (:func:`sweep_points` expands it).

    Raises
    ------
    ValueError
        One line: no ``=``, an empty value, or a value that is not YAML.
    """
    path, eq, values = str(text).partition("=")
    if not eq or not path.strip():
        raise ValueError("expected dotted.key=value or dotted.key=v1,v2,...")
    out = []
    for piece in _split_top(values):
        if not piece.strip():
            raise ValueError(f"empty value in {values!r} (values are separated by commas)")
        out.append(parse_value(piece.strip()))
    return path.strip(), out


# --------------------------------------------------------------------------- 'all'
def _all_values(path: str, data: dict) -> list:
    """Every choice of the field `path` names: a registry's methods, or a fixed set."""
    from typing import Literal, get_args, get_origin

    from renderlab.config.schema import Scene
    from renderlab.registry import SHADING, VISIBILITY

    toks = _tokens(path)
    if toks == ["render", "visibility"]:
        return list(VISIBILITY.names())
    if toks[-1] == "shading" and (toks == ["render", "shading"] or
                                  (len(toks) == 3 and toks[0] == "objects")):
        return list(SHADING.names())
    tp, node = Scene, data
    for tok in toks:
        tp, key = _step_key(tp, node, tok)
        if isinstance(node, dict):
            node = node.get(key)
        elif isinstance(node, list) and isinstance(key, int) and -len(node) <= key < len(node):
            node = node[key]
        else:
            node = None
    tp = unwrap(tp)
    if get_origin(tp) is Literal:
        return list(get_args(tp))
    if tp is bool:
        return [False, True]
    raise ValueError("'all' lists the methods of render.visibility, render.shading or "
                     "objects[i].shading, or the choices of a field with a fixed set "
                     "(render.specular, render.backface_culling, ...); list the values here")


# --------------------------------------------------------------------------- ids
def _flow(value) -> str:
    """A value as one line of YAML flow (overrides and ids): strings bare."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool) or value is None:
        return {True: "true", False: "false", None: "null"}[value]
    if isinstance(value, (int, float)):
        return repr(value)
    return json.dumps(value, separators=(",", ":"))


def _override_text(value) -> str:
    """``value`` as an override's text that :func:`parse_value` reads back as ``value``."""
    text = _flow(value)
    try:
        same = parse_value(text) == value
    except ValueError:
        same = False
    return text if same else json.dumps(value)


def _id_value(value) -> str:
    if isinstance(value, (list, tuple)):
        return "_".join(_id_value(v) for v in value)
    if isinstance(value, dict):
        return "_".join(f"{k}-{_id_value(v)}" for k, v in value.items())
    return _flow(value)


def _labels(paths: list[str]) -> list[str]:
    """Each axis's label: its last key (``shading``), the whole path where two collide."""
    def last(p):
        names = [t for t in _tokens(p) if isinstance(t, str)]
        return names[-1] if names else p
    short = [last(p) for p in paths]
    return [s if short.count(s) == 1 else
            ".".join(str(t) for t in _tokens(p)) for s, p in zip(short, paths)]


def _digest(choices) -> str:
    text = json.dumps([[p, v] for p, v in choices], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def point_id(labels: Iterable[str], choices) -> str:
    """The id of one point: ``label=value`` per axis, joined by commas.

    The rule, for the batch runner and anyone naming files after points: a label is the
    axis path's last key (``render.shading`` -> ``shading``; the whole path, dots for
    brackets, when two axes end in the same key: ``objects.0.shading``); a value is
    written as YAML flow (strings bare, ``true``, ``4``, ``0.5``; a list's items joined
    by ``_``). Every character but letters, digits and ``. _ , = + -`` becomes ``-`` and
    runs of dots become one (no ``/``, no ``..``); when that changed anything, a value
    holds ``,`` or ``=`` (it would read as another axis), or the id is longer than
    :data:`MAX_ID_LENGTH`, it is cut to 70 characters and ends in ``-`` and 8 hex digits
    of a sha256 of the choices, so distinct points keep distinct ids.
    With no axes the id is ``default``.

    Parameters
    ----------
    labels : iterable of str
        One per axis (see :func:`sweep_points`).
    choices : sequence of (str, object)
        The point's ``(path, value)`` per axis.

    Returns
    -------
    str
    """
    values = [_id_value(v) for _, v in choices]
    parts = [f"{label}={v}" for label, v in zip(labels, values)]
    if not parts:
        return "default"
    natural = ",".join(parts)
    safe = re.sub(r"\.{2,}", ".", _SAFE.sub("-", natural))
    # a value holding the separators would read as other axes' values: hashed too
    plain = not any("," in v or "=" in v for v in values)
    if safe == natural and plain and len(safe) <= MAX_ID_LENGTH:
        return safe
    return f"{safe[:70].rstrip('.-')}-{_digest(choices)}"


# --------------------------------------------------------------------------- points
def _scene_parts(scene_or_data) -> tuple[dict, dict]:
    """(raw data to walk the schema by, the sweep block) of a Scene or a raw mapping."""
    if hasattr(scene_or_data, "model_dump"):
        return scene_or_data.model_dump(mode="json"), dict(scene_or_data.sweep or {})
    if not isinstance(scene_or_data, dict):
        raise TypeError("sweep_points: expected a Scene or a scene mapping")
    sweep = scene_or_data.get("sweep") or {}
    if not isinstance(sweep, dict):
        raise SceneError([f"sweep: expected a mapping of dotted paths to lists of values, "
                          f"found {show_value(sweep)}"])
    return scene_or_data, dict(sweep)


def _key(value) -> str:
    return json.dumps(value, sort_keys=True, default=str)


def sweep_points(scene_or_data, cli_choices: Iterable = ()) -> list[SweepPoint]:
    """The points of a scene's sweep, with command-line choices applied.

    Parameters
    ----------
    scene_or_data : Scene or dict
        A validated scene (its ``sweep``), or the raw mapping a scene file holds.
    cli_choices : iterable of str or (str, list)
        ``"path=v1,v2"`` strings (see :func:`parse_choice`) or ``(path, [values])`` pairs.
        A choice whose path is a sweep axis replaces that axis's values; one with several
        values (or ``all``) adds an axis, after the scene's; one with a single value on
        another path is a plain override, applied to every point and not part of the id.

    Returns
    -------
    list of SweepPoint
        The cross product in axis order (the first axis varies slowest), values in the
        order given, repeats dropped; one point with id ``default`` and no choices when
        there are no axes.

    Raises
    ------
    SceneError
        One line per problem: a choice that is not ``path=value``, an empty axis, ``all``
        on a field without a fixed set of choices, more than :data:`MAX_POINTS` points.
        Paths are checked against the schema when each point's scene is validated
        (``load_scene(path, point.overrides)``, whose errors name the override
        ``path=value`` that set a bad value).

    Examples
    --------
    >>> pts = sweep_points(scene, ["render.shading=flat,gouraud", "render.visibility=all"])  # doctest: +SKIP
    >>> pts[0].point_id                                                                     # doctest: +SKIP
    'shading=flat,visibility=backface_only'
    """
    data, axes = _scene_parts(scene_or_data)
    axes = {str(k): v for k, v in axes.items()}
    problems, plain = [], []
    where = {k: f"sweep.{k}" for k in axes}
    for item in [cli_choices] if isinstance(cli_choices, str) else cli_choices:
        try:
            path, values = parse_choice(item) if isinstance(item, str) else (
                str(item[0]), list(item[1]))
        except ValueError as exc:
            problems.append(f"choice {item!r}: {exc}")
            continue
        if path in axes or len(values) > 1 or values == ["all"]:
            axes[path] = values
            where[path] = f"choice {path}"
        else:
            plain.append((path, values[0] if values else None))
    expanded = {}
    for path, values in axes.items():
        if not isinstance(values, (list, tuple)) or not values:
            problems.append(f"{where[path]}: expected a non-empty list of values, found "
                            f"{show_value(values)}")
            continue
        out, seen = [], set()
        for v in values:
            try:
                vs = _all_values(path, data) if v == "all" else [v]
            except ValueError as exc:
                problems.append(f"{where[path]}: {exc}")
                break
            for x in vs:
                if _key(x) not in seen:
                    seen.add(_key(x))
                    out.append(x)
        expanded[path] = out
    if problems:
        raise SceneError(problems)
    count = math.prod(len(v) for v in expanded.values())
    if count > MAX_POINTS:
        sizes = " x ".join(f"{len(v)} ({p})" for p, v in expanded.items())
        raise SceneError([f"sweep: {sizes} is {count} points, more than {MAX_POINTS}; "
                          f"sweep fewer values at once"])
    paths = list(expanded)
    labels = _labels(paths)
    points, ids = [], {}
    for i, combo in enumerate(itertools.product(*(expanded[p] for p in paths))):
        choices = tuple(zip(paths, combo))
        pid = point_id(labels, choices)
        ids.setdefault(pid, []).append(i)
        points.append(SweepPoint(i, pid, choices,
                                 tuple(plain) + choices + (("sweep", None),)))
    for pid, where_ in ids.items():     # distinct values that read alike (1 and '1')
        for i in where_[1:] if len(where_) > 1 else ():
            p = points[i]
            points[i] = SweepPoint(p.index, f"{pid[:70]}-{_digest(p.choices)}", p.choices,
                                   p.overrides)
    return points


def axes_text(points: list[SweepPoint]) -> str:
    """``render.shading (3) x render.visibility (2)`` for messages."""
    if not points or not points[0].choices:
        return "no axes"
    counts = {p: len({_key(pt.choices[k][1]) for pt in points})
              for k, (p, _) in enumerate(points[0].choices)}
    return " x ".join(f"{p} ({n})" for p, n in counts.items())
