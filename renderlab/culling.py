"""Which objects back-face culling may be applied to (``render.backface_culling``).

Culling is only safe on a closed mesh seen from outside: from inside a closed room, or
through the open side of a bowl, the faces turned away from the eye are the visible ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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


def cull_objects(geometry, eye: np.ndarray, mode: str, camera=None,
                 transparent: np.ndarray | None = None) -> np.ndarray:
    """(nobj,) bool: objects whose back faces are removed.

    ``on`` culls every object, ``off`` none, ``auto`` the closed, opaque meshes whose inside
    does not contain the eye and that the near plane does not cut open (bounding-box tests
    first; the winding number only when the eye is inside the box). A transparent object's
    far side shows through its near side, and a mesh opened by the near plane shows its
    inside: culling either would remove visible surfaces.

    Parameters
    ----------
    geometry : Geometry
    eye : (3,) float
    mode : {"auto", "on", "off"}
    camera : CameraModel, optional
        For the near-plane test (skipped when None).
    transparent : (nobj,) bool, optional
        Objects whose material has opacity < 1.
    """
    n = len(geometry.object_names)
    if mode == "on":
        return np.ones(n, bool)
    if mode == "off":
        return np.zeros(n, bool)
    out = np.zeros(n, bool)
    if not geometry.object_closed.any():
        return out
    if geometry.object_bounds is not None:
        lo, hi = geometry.object_bounds[:, 0], geometry.object_bounds[:, 1]
    else:
        lo, hi = _object_bounds(geometry.vertices, geometry.faces, geometry.face_object, n)
    for i in np.flatnonzero(geometry.object_closed):
        if lo[i, 0] > hi[i, 0]:  # no faces
            continue
        if transparent is not None and transparent[i]:
            continue
        if camera is not None and _cut_by_near_plane(lo[i], hi[i], camera):
            continue
        if np.any(eye < lo[i]) or np.any(eye > hi[i]):
            out[i] = True
        else:
            faces = geometry.faces[geometry.face_object == i]
            out[i] = abs(winding_number(geometry.vertices, faces, eye)) < 0.5
    return out


def _cut_by_near_plane(lo: np.ndarray, hi: np.ndarray, camera) -> bool:
    """True when some corner of the box lies nearer than the near plane (the box can be
    cut open by near clipping; conservative)."""
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    return bool(((corners - camera.eye) @ camera.forward).min() < camera.near)


@njit(cache=True)
def _object_bounds(vertices, faces, face_object, n):
    """(n, 3) lower and upper corners of each object's bounding box (lo > hi if empty)."""
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    for f in range(faces.shape[0]):
        o = face_object[f]
        for k in range(3):
            v = faces[f, k]
            for c in range(3):
                x = vertices[v, c]
                if x < lo[o, c]:
                    lo[o, c] = x
                if x > hi[o, c]:
                    hi[o, c] = x
    return lo, hi
