"""Message formatting shared by the loader and overrides.

Every problem is one line, ``file:line:col: field.path: message`` (or ``file: override
'...': ...`` when an override set the value); :func:`format_line` builds it,
:func:`path_text` writes the field path and :func:`show_value` the offending value.
"""

from __future__ import annotations

import math
import re
from typing import Iterable

__all__ = ["format_line", "path_text", "show_value"]

_MAX_REPR = 60
_IDENT = re.compile(r"^[A-Za-z_][\w-]*$")


def path_text(path: Iterable) -> str:
    """``("objects", 2, "shape")`` -> ``"objects[2].shape"``; odd keys as ``['a.b']``."""
    out = ""
    for seg in path:
        if isinstance(seg, int) and not isinstance(seg, bool):
            out += f"[{seg}]"
        elif isinstance(seg, str) and _IDENT.match(seg):
            out += f".{seg}" if out else seg
        else:
            out += f"[{seg!r}]"
    return out


def show_value(value, limit: int = _MAX_REPR) -> str:
    """A short YAML-like rendering of `value` for messages, truncated to `limit` chars."""
    text = _flow(value, limit + 1, 0)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _flow(v, budget: int, depth: int) -> str:
    if depth > 8:
        return "..."
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and not math.isfinite(v):
        return ".nan" if v != v else (".inf" if v > 0 else "-.inf")
    if isinstance(v, (dict, list, tuple)):
        items = v.items() if isinstance(v, dict) else v
        parts, used = [], 0
        for item in items:
            if isinstance(v, dict):
                k, x = item
                key = k if isinstance(k, str) and _IDENT.match(k) else _flow(k, budget, depth + 1)
                piece = key + ": " + _flow(x, budget - used, depth + 1)
            else:
                piece = _flow(item, budget - used, depth + 1)
            parts.append(piece)
            used += len(piece) + 2
            if used > budget:
                break
        o, c = ("{", "}") if isinstance(v, dict) else ("[", "]")
        return o + ", ".join(parts) + c
    return repr(v)


def format_line(label: str, where, shown: tuple, msg: str) -> str:
    """One problem line: `where` is a (line, col) in file `label`, an override's text, or
    None (no position); `shown` is the field path the message is about."""
    if isinstance(where, tuple):
        head = f"{label}:{where[0]}:{where[1]}: "
    elif isinstance(where, str):
        head = (f"{label}: " if label else "") + f"override {where!r}: "
    else:
        head = f"{label}: " if label else ""
    p = path_text(shown)
    return head + (f"{p}: {msg}" if p else msg)

