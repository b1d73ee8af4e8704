"""Command-line overrides (``render.shading=gouraud``): parsing, checking and applying them.

An override is a dotted path into the scene's raw data and a value written as YAML flow
(``image.width=320``, ``objects[0].material=red``, ``objects.0.material=red``,
``lights[1].intensity=[1, 1, 1]``). Overrides are applied to the raw mapping *before*
validation, so type checking stays the schema's; only the path is checked here, against
the schema, so that a typo is an error naming the override instead of a silent no-op.

The schema helpers (:func:`schema_child`, :func:`field_names`, ...) live in
``renderlab.config._schema_walk`` and are re-exported here.
"""

from __future__ import annotations

import re
from typing import Any, Iterable

from renderlab.config._messages import path_text, show_value
from renderlab.config._schema_walk import (
    container_kind,
    field_names,
    is_model,
    member_tags,
    schema_child,
    suggest,
    union_members,
    unwrap,
)
from renderlab.config._yaml import parse_value
from renderlab.config.schema import Scene
from renderlab.errors import SceneError

__all__ = ["apply_overrides", "parse_override", "field_names", "schema_child", "suggest"]


# --------------------------------------------------------------------------- overrides
_TOKEN = re.compile(r"""(?:^|\.)([A-Za-z_][\w-]*|\d+)|\[(-?\d+)\]|\[(['"])(.*?)\3\]""")


def _tokens(path: str) -> list:
    """``"objects[0].material"`` -> ``["objects", 0, "material"]``; digits become ints;
    ``sweep['render.shading']`` quotes a key holding dots."""
    out, pos = [], 0
    for m in _TOKEN.finditer(path):
        if m.start() != pos or (pos == 0 and m.group(0).startswith(".")):
            break
        name, index, _, quoted = m.groups()
        if quoted is not None:
            out.append(quoted)
        else:
            out.append(int(index) if index is not None else int(name) if name.isdigit() else name)
        pos = m.end()
    if pos != len(path) or not out:
        raise ValueError(f"expected a dotted path such as render.shading or objects[0].material, "
                         f"found {path!r}")
    return out


def parse_override(text: str) -> tuple[list, Any]:
    """Split ``"path=value"`` into path tokens and the value parsed as YAML flow.

    Raises
    ------
    ValueError
        With a one-line reason, when the text is not ``path=value`` or the value is not YAML.
    """
    path, eq, value = str(text).partition("=")
    if not eq:
        raise ValueError("expected dotted.key=value")
    return _tokens(path.strip()), parse_value(value.strip())


def _step_key(tp, node, tok):
    """Check key `tok` against the schema at `tp`; return the child type and the real key."""
    members = union_members(tp)
    if members is not None and len(members) > 1:
        if isinstance(tok, int):
            seq = [m for m in members if container_kind(m) == "list"]
            if seq:
                return schema_child(seq[0], tok), tok
        models = [m for m in members if is_model(m)]
        chosen = [m for m in models if isinstance(node, dict)
                  and str(node.get("type")) in member_tags(m)]
        for m in chosen or models:
            if tok in field_names(m):
                return schema_child(m, tok), tok
        names = field_names(chosen[0]) if chosen else field_names(tp)
        raise ValueError(f"unknown key {tok!r}{suggest(tok, names)}")
    base = unwrap(tp)
    if is_model(base):
        if not isinstance(tok, str) or tok not in field_names(base):
            raise ValueError(f"unknown key {str(tok)!r}{suggest(tok, field_names(base))}")
        return schema_child(base, tok), tok
    kind = container_kind(base)
    if kind == "mapping":
        return schema_child(base, str(tok)), str(tok)
    if kind == "list" or isinstance(node, list):
        if not isinstance(tok, int):
            raise ValueError(f"expected a list index such as [0], found key {tok!r}")
        return schema_child(base, tok), tok
    if base is None and isinstance(node, dict):
        return None, str(tok)
    raise ValueError(f"cannot go into {str(tok)!r}: the value there is not a mapping or a list")


def _apply_one(data: dict, tokens: list, value) -> list[tuple]:
    """Set `value` at `tokens` in `data` (copy-on-write); return the paths it created or set."""
    tp, node, path, touched = Scene, data, [], []
    for k, tok in enumerate(tokens):
        tp, key = _step_key(tp, node, tok)
        last = k == len(tokens) - 1
        if isinstance(node, list) != isinstance(key, int):
            kind = "a list" if isinstance(node, list) else "a mapping"
            raise ValueError(f"{_path_text(path)} is {kind} here: {show_value(node)}")
        if isinstance(node, list):
            if not -len(node) <= key < len(node):
                n = len(node)
                raise ValueError(f"index {key} is out of range: "
                                 f"{_path_text(path)} has {n} item{'s' if n != 1 else ''}")
            key %= len(node)
            child = node[key]
        elif isinstance(node, dict):
            child = node.get(key)
        else:
            raise ValueError(f"{_path_text(path)} is {show_value(node)}, not a mapping or a list")
        path.append(key)
        if last:
            node[key] = value
            touched.append(tuple(path))
            break
        if isinstance(child, (dict, list)):
            child = type(child)(child)              # copy on write: aliases stay untouched
        elif child is None and not isinstance(node, list):
            if container_kind(tp) == "list" or isinstance(tokens[k + 1], int):
                raise ValueError(f"index {tokens[k + 1]} is out of range: "
                                 f"{_path_text(path)} is not set")
            child = {}
            touched.append(tuple(path))
        else:
            raise ValueError(f"{_path_text(path)} is {show_value(child)}, not a mapping or a list")
        node[key] = child
        node = child
    return touched


def _path_text(path) -> str:
    return path_text(path) or "the scene"


def apply_with_origins(data: dict, overrides: Iterable) -> tuple[dict, dict, list[str]]:
    """Apply `overrides`; also return ``{path: override text}`` and one-line problems.

    Each override is a ``"path=value"`` string or a ``(path, value)`` pair whose value is
    already parsed (as a sweep's values are). A bad override is reported and skipped.
    """
    data, origins, problems = dict(data), {}, []
    for item in [overrides] if isinstance(overrides, str) else overrides:
        if isinstance(item, str):
            text = item
        else:
            text = f"{item[0]}={item[1] if isinstance(item[1], str) else show_value(item[1])}"
        try:
            if isinstance(item, str):
                tokens, value = parse_override(item)
            else:
                tokens, value = _tokens(str(item[0])), item[1]
            touched = _apply_one(data, tokens, value)
        except ValueError as exc:
            problems.append(f"override {text!r}: {exc}")
            continue
        for p in touched:
            origins = {q: t for q, t in origins.items() if q[:len(p)] != p}
            origins[p] = text
    return data, origins, problems


def apply_overrides(data: dict, overrides: Iterable) -> dict:
    """Return a copy of the raw scene mapping `data` with `overrides` applied.

    Parameters
    ----------
    data : dict
        The scene's raw mapping (as read from YAML, before validation); not modified.
    overrides : iterable of str or (str, object)
        ``"dotted.path=value"`` strings (value in YAML flow syntax), or ``(path, value)``
        pairs with the value already parsed. Paths accept ``objects[0].material`` and
        ``objects.0.material``; negative indices count from the end.

    Returns
    -------
    dict
        The new mapping; containers on the overridden paths are copied, the rest shared.

    Raises
    ------
    SceneError
        One line per bad override (unknown key with a suggestion, index out of range,
        value that is not YAML), all at once.
    """
    new, _, problems = apply_with_origins(data, overrides)
    if problems:
        raise SceneError(problems)
    return new
