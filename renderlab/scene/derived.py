"""Structures built once per scene from its triangles (a BVH, a BSP tree), found again by
the triangles' content.

``renderlab.render`` gives every call its own :class:`~renderlab.scene.geometry.Geometry`
(the arrays come from the geometry cache, the object is new), so a structure built "once
per scene" is keyed on what it is built from, the bytes of the vertices and the faces,
never on the object. The last :data:`KEPT` structures are kept.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from typing import Callable, TypeVar

import numpy as np

__all__ = ["derived", "triangles_key", "KEPT"]

#: Structures kept (least recently used dropped first).
KEPT = 8

T = TypeVar("T")
_KEPT: OrderedDict = OrderedDict()
_LOCK = threading.Lock()


def triangles_key(geometry) -> str:
    """A digest of ``geometry``'s vertices and faces (dtype, shape and bytes)."""
    h = hashlib.blake2b(digest_size=20)
    for a in (geometry.vertices, geometry.faces):
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        if a.size:  # an empty array has no bytes to view (a scene with no faces)
            h.update(memoryview(a).cast("B"))
    return h.hexdigest()


def derived(geometry, kind: str, build: Callable[[object], T]) -> T:
    """The structure ``kind`` of ``geometry``'s triangles: ``build(geometry)`` the first
    time, the kept one while the same triangles come again."""
    key = (kind, triangles_key(geometry))
    with _LOCK:
        if key in _KEPT:
            _KEPT.move_to_end(key)
            return _KEPT[key]
    value = build(geometry)
    with _LOCK:
        _KEPT[key] = value
        _KEPT.move_to_end(key)
        while len(_KEPT) > KEPT:
            _KEPT.popitem(last=False)
    return value
