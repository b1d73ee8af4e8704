"""Which objects back-face culling may be applied to (``render.backface_culling``).

Culling is only safe on a closed mesh seen from outside: from inside a closed room, or
through the open side of a bowl, the faces turned away from the eye are the visible ones.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cull_objects", "winding_number"]


def winding_number(vertices: np.ndarray, faces: np.ndarray, point: np.ndarray) -> float:
    """Generalized winding number of ``point`` w.r.t. a triangle mesh (Jacobson et al. 2013).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    point : (3,) float

    Returns
    -------
    float
        ~1 inside a closed outward-wound mesh, ~0 outside.
    """
    a, b, c = (vertices[faces[:, k]] - point for k in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
           + np.einsum("ij,ij->i", b, c) * la + np.einsum("ij,ij->i", c, a) * lb)
    return float(np.sum(2.0 * np.arctan2(det, den)) / (4.0 * np.pi))


def cull_objects(geometry, eye: np.ndarray, mode: str) -> np.ndarray:
    """(nobj,) bool: objects whose back faces are removed.

    ``on`` culls every object, ``off`` none, ``auto`` the closed meshes whose inside does
    not contain the eye (bounding-box test first; the winding number only when the eye is
    inside the box).
    """
    n = len(geometry.object_names)
    if mode == "on":
        return np.ones(n, bool)
    if mode == "off":
        return np.zeros(n, bool)
    out = np.zeros(n, bool)
    closed = np.flatnonzero(geometry.object_closed)
    if len(closed) == 0:
        return out
    # object of each vertex (vertices are never shared between objects)
    vertex_object = np.full(len(geometry.vertices), -1, np.int32)
    vertex_object[geometry.faces] = geometry.face_object[:, None]
    for i in closed:
        used = geometry.vertices[vertex_object == i]
        if len(used) == 0:
            continue
        lo, hi = used.min(axis=0), used.max(axis=0)
        if np.any(eye < lo) or np.any(eye > hi):
            out[i] = True
        else:
            faces = geometry.faces[geometry.face_object == i]
            out[i] = abs(winding_number(geometry.vertices, faces, eye)) < 0.5
    return out
