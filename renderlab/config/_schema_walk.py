"""Navigation of the scene schema's pydantic annotations, shared by the loader and overrides.

These helpers walk the annotations of :class:`~renderlab.config.schema.Scene` (models,
``Optional``, ``Annotated``, tagged unions, lists, tuples and dicts): overrides use them
to check a dotted path before applying it, and the pydantic error translation to turn an
error location into a field path and to suggest the key a typo meant. They import nothing
from the rest of ``renderlab.config``, so both can import them.
"""

from __future__ import annotations

import difflib
import types
from typing import Annotated, Any, Iterable, Literal, Union, get_args, get_origin

from pydantic import BaseModel, Tag

__all__ = ["container_kind", "field_names", "is_model", "member_tags", "pick_member",
           "schema_child", "suggest", "union_members", "union_tags", "unwrap"]


def unwrap(tp):
    """Strip ``Annotated`` and single-member ``Optional`` wrappers."""
    while True:
        if get_origin(tp) is Annotated:
            tp = get_args(tp)[0]
            continue
        members = union_members(tp)
        if members is not None and len(members) == 1:
            tp = members[0]
            continue
        return tp


def union_members(tp) -> list | None:
    """The non-``None`` members of a union type, or None when `tp` is not a union."""
    while get_origin(tp) is Annotated:
        tp = get_args(tp)[0]
    if get_origin(tp) in (Union, types.UnionType):
        return [m for m in get_args(tp) if m is not type(None)]
    return None


def is_model(tp) -> bool:
    """True when `tp` (unwrapped) is a pydantic model class."""
    tp = unwrap(tp)
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def member_tags(member) -> list[str]:
    """The tags that select `member` of a tagged union (``Tag`` or its ``type`` literal)."""
    tags = []
    if get_origin(member) is Annotated:
        tags += [m.tag for m in get_args(member)[1:] if isinstance(m, Tag)]
    tp = unwrap(member)
    if is_model(tp) and "type" in tp.model_fields:
        ann = unwrap(tp.model_fields["type"].annotation)
        if get_origin(ann) is Literal:
            tags += [str(a) for a in get_args(ann)]
    if isinstance(tp, type):
        tags.append(tp.__name__)
    return tags


def union_tags(tp) -> list[str]:
    """The ``type`` values a discriminated union accepts, in schema order."""
    out = []
    for m in union_members(tp) or []:
        tp_m = unwrap(m)
        if is_model(tp_m) and "type" in tp_m.model_fields:
            out += [t for t in dict.fromkeys(member_tags(m)[:-1]) if t not in out]
    return out


def pick_member(tp, tag):
    """The member of union `tp` that `tag` (a pydantic location segment) names, or None."""
    for m in union_members(tp) or []:
        if str(tag) in member_tags(m):
            return m
    return None


def field_names(tp) -> list[str]:
    """Field names of model `tp` (all members' for a union); empty for non-models.

    Fields excluded from dumps (``Scene.source``) are set by the loader, not written in a
    scene file, so they are not keys here: overrides reject them and suggestions skip them.
    """
    members = union_members(tp)
    if members is not None and len(members) > 1:
        return list(dict.fromkeys(n for m in members for n in field_names(m)))
    tp = unwrap(tp)
    if not is_model(tp):
        return []
    return [n for n, f in tp.model_fields.items() if not f.exclude] + list(_extra_fields(tp))


def _extra_fields(model) -> dict:
    """Keys a model accepts beyond its declared fields ({name: type}), from its
    ``extra_fields`` hook: the option blocks the method registries add to ``render``."""
    hook = getattr(model, "extra_fields", None)
    return hook() if callable(hook) else {}


def schema_child(tp, seg):
    """The schema type of ``value[seg]`` where `value` has type `tp` (None: unknown / any)."""
    tp = unwrap(tp)
    if tp is None or tp is Any:
        return None
    if is_model(tp):
        field = tp.model_fields.get(seg) if isinstance(seg, str) else None
        if field is None and isinstance(seg, str):
            return _extra_fields(tp).get(seg)
        return field.annotation if field is not None else None
    origin, args = get_origin(tp), get_args(tp)
    if origin in (list, set, frozenset) and args:
        return args[0]
    if origin is tuple and args:
        if len(args) == 2 and args[1] is Ellipsis:
            return args[0]
        return args[seg] if isinstance(seg, int) and -len(args) <= seg < len(args) else None
    if origin is dict and len(args) == 2:
        return args[1]
    return None


def container_kind(tp) -> str | None:
    """``'mapping'`` / ``'list'`` for the schema type `tp`, None for scalars or unknown."""
    members = union_members(tp)
    if members is not None and len(members) > 1:
        kinds = {container_kind(m) for m in members}
        return kinds.pop() if len(kinds) == 1 else None
    tp = unwrap(tp)
    if is_model(tp) or get_origin(tp) is dict or tp is dict:
        return "mapping"
    if get_origin(tp) in (list, tuple, set, frozenset) or tp in (list, tuple):
        return "list"
    return None


def suggest(word, choices: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest of `choices`, or ``""``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
