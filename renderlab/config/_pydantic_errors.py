"""Translation of pydantic ``ValidationError`` entries into located scene messages.

:func:`describe` turns one entry of ``ValidationError.errors()`` into (position path,
shown path, message) items: the pydantic location is walked through the schema (a tagged
union's tag segment is not in the data), and the message is rewritten in the scene
file's terms (``expected an integer > 0, found 0``, ``unknown key 'colr' (did you mean
'color'?)``).

Model validators in ``schema.py`` may start a line of their ``ValueError`` message with a
field path relative to the model (``"width: ..."``, ``"objects[1].material: ..."``);
:func:`split_rel` splits such a line so it is reported at that field's position.
"""

from __future__ import annotations

import re
from typing import get_args, get_origin

from renderlab.config._messages import show_value
from renderlab.config._schema_walk import (
    field_names,
    member_tags,
    pick_member,
    schema_child,
    suggest,
    union_members,
    union_tags,
    unwrap,
)
from renderlab.config.schema import Scene

__all__ = ["describe", "split_rel", "unknown_key", "walk_loc"]

_EXPECTED = {
    "int_type": "an integer", "int_parsing": "an integer", "int_from_float": "a whole number",
    "float_type": "a number", "float_parsing": "a number",
    "finite_number": "a finite number (NaN and infinity are not allowed)",
    "bool_type": "true or false", "bool_parsing": "true or false",
    "string_type": "a string", "model_type": "a mapping", "model_attributes_type": "a mapping",
    "dict_type": "a mapping", "list_type": "a list", "tuple_type": "a list",
    "set_type": "a list", "none_required": "null",
}
_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
           "less_than_equal": "<="}
_REL_PATH = re.compile(r"^((?:[A-Za-z_]\w*|\[\d+\])(?:\.[A-Za-z_]\w*|\[\d+\])*): (.+)$")


def walk_loc(loc: tuple) -> tuple[tuple, list, bool, dict]:
    """Pydantic `loc` -> (data path, schema type at each prefix, whether it names a key,
    ``{prefix length: (union type, tag)}`` where a union member was chosen)."""
    tp, path, types_, is_key, unions = Scene, [], [Scene], False, {}
    for seg in loc:
        members = union_members(tp)
        if members is not None and len(members) > 1:
            unions[len(path)] = (tp, seg)
            tp = pick_member(tp, seg)            # a union's tag segment: not in the data
            types_[-1] = tp
            continue
        if seg == "[key]":
            is_key = True
            continue
        path.append(seg)
        tp = schema_child(tp, seg)
        types_.append(tp)
    return tuple(path), types_, is_key, unions


def unknown_key(key, parent, union) -> str:
    """The message for `key` not being a field of `parent`; `union`, a ``(union type, tag)``
    pair when `parent` was chosen from a tagged union, names the types the key belongs to."""
    msg = f"unknown key {key!r}{suggest(key, field_names(parent))}"
    if union is not None:
        tp, tag = union
        owners = [t for m in union_members(tp) or [] if key in field_names(m)
                  for t in member_tags(m)[:1]]
        if owners:
            msg = (f"unknown key {key!r} for type {tag!r}; it applies to type "
                   f"{' / '.join(map(repr, owners))} only")
    return msg


def _noun(tp) -> str:
    base = unwrap(tp)
    return {int: "an integer", float: "a number"}.get(base, "a value")


def _fixed_tuple(tp) -> str | None:
    base = unwrap(tp)
    if get_origin(base) is not tuple or Ellipsis in get_args(base):
        return None
    n, kinds = len(get_args(base)), {unwrap(a) for a in get_args(base)}
    return f"a list of {n} {'numbers' if kinds <= {int, float} else 'items'}"


def describe(err: dict) -> list[tuple[tuple, tuple, str]]:
    """One pydantic error -> [(path for the position, path shown, message)]."""
    kind, ctx, inp = err["type"], err.get("ctx") or {}, err.get("input")
    path, types_, is_key, unions = walk_loc(tuple(err["loc"]))
    tp, parent = types_[-1], types_[-2] if len(types_) > 1 else None
    found = f", found {show_value(inp)}"
    if is_key:
        what = _EXPECTED.get(kind, "a valid key")
        return [(path, path[:-1], f"invalid key {show_value(path[-1])}: expected {what}")]
    if kind == "missing" and path and isinstance(path[-1], int) and _fixed_tuple(parent):
        return [(path[:-1], path[:-1], f"expected {_fixed_tuple(parent)}{found}")]
    if kind == "missing":
        return [(path, path[:-1], f"missing required key {path[-1]!r}")]
    if kind == "extra_forbidden":
        return [(path, path[:-1], unknown_key(path[-1], parent, unions.get(len(path) - 1)))]
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        tags = union_tags(tp) or re.findall(r"'([^']*)'", ctx.get("expected_tags", ""))
        allowed = ", ".join(tags)
        if kind == "union_tag_not_found":
            return [(path, path, f"missing key 'type'; expected one of {allowed}")]
        tag = inp.get("type", ctx.get("tag")) if isinstance(inp, dict) else ctx.get("tag")
        hint = suggest(tag, tags) if isinstance(tag, str) else ""
        return [(path + ("type",), path + ("type",),
                 f"expected one of {allowed}, found {show_value(tag)}{hint}")]
    if kind in ("value_error", "assertion_error"):
        msg = re.sub(r"^(Value error|Assertion failed), ", "", err["msg"])
        if not isinstance(inp, dict):
            return [(path, path, msg + found)]
        return [(path + rel, path + rel, text)
                for rel, text in map(split_rel, msg.splitlines())]
    if kind in ("too_short", "too_long", "tuple_type") and _fixed_tuple(tp):
        return [(path, path, f"expected {_fixed_tuple(tp)}{found}")]
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length" if kind == "too_short" else "max_length")
        bound = "at least" if kind == "too_short" else "at most"
        return [(path, path, f"expected {bound} {n} item{'s' if n != 1 else ''}{found}")]
    if kind in _BOUNDS:
        bound = next(iter(ctx.values()), "?")
        return [(path, path, f"expected {_noun(tp)} {_BOUNDS[kind]} {bound}{found}")]
    if kind == "string_too_short" and ctx.get("min_length") == 1:
        return [(path, path, f"expected a non-empty string{found}")]
    if kind == "literal_error":
        choices = re.findall(r"'([^']*)'", ctx.get("expected", ""))
        hint = suggest(inp, choices) if isinstance(inp, str) else ""
        return [(path, path, f"expected one of {ctx.get('expected')}{found}{hint}")]
    if kind in _EXPECTED:
        return [(path, path, f"expected {_EXPECTED[kind]}{found}")]
    msg = err["msg"]
    msg = "expected " + msg[len("Input should be "):] if msg.startswith("Input should be ") else msg
    return [(path, path, msg + found)]


def split_rel(line: str) -> tuple[tuple, str]:
    """``"objects[1].material: unknown ..."`` -> (("objects", 1, "material"), "unknown ...")."""
    m = _REL_PATH.match(line)
    if not m:
        return (), line
    segs = re.findall(r"[A-Za-z_]\w*|\[\d+\]", m.group(1))
    return tuple(int(s[1:-1]) if s.startswith("[") else s for s in segs), m.group(2)

