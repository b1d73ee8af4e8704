"""Flat (constant) shading: one intensity per visible source polygon.

The source polygons seen by the buffer (``Geometry.face_polygon`` of the visible faces) are
each lit once, at ``polygon_centroids`` with ``polygon_normals``, two-sided with respect to
the eye at the centroid (the normal is flipped where N.V < 0, V from the centroid towards
the eye, or ``-forward`` for orthographic cameras); every covered sample of the polygon
then takes that intensity (:func:`~renderlab.shading.gather.gather_corners`). A
fan-triangulated polygon or a primitive's quad is one source polygon, so it is one constant
colour however it was split into triangles.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..registry import Method
from .gather import gather_corners
from .illumination import (KERNEL, illuminate_points, pack_camera, specular_code,
                           view_vector, visible_face_mask)

__all__ = ["shade_flat", "METHOD"]


@njit(**KERNEL)
def _polygon_slots(visible, face_polygon, face_material, centroids, pnormals, perspective,
                   eye, forward):
    """Number the source polygons of the faces marked in ``visible`` ((nf,) uint8, from
    :func:`~renderlab.shading.illumination.visible_face_mask`).

    Returns
    -------
    slot : (npoly,) int32
        Row in the intensity table, -1 for polygons not seen.
    slot_point, slot_normal, slot_view : (n, 3) float64
        Centroid, polygon normal (not yet oriented) and unit view vector there.
    slot_material : (n,) int32
    """
    npoly = centroids.shape[0]
    slot = np.full(npoly, -1, np.int32)
    nf = face_polygon.shape[0]
    cap = 0
    for f in range(nf):
        cap += visible[f]
    s_pts = np.empty((cap, 3), np.float64)
    s_norm = np.empty((cap, 3), np.float64)
    s_view = np.empty((cap, 3), np.float64)
    s_mat = np.empty(cap, np.int32)
    ex, ey, ez = eye[0], eye[1], eye[2]
    fwx, fwy, fwz = forward[0], forward[1], forward[2]
    n = 0
    for f in range(nf):
        if visible[f] == 0:
            continue
        p = face_polygon[f]
        if slot[p] >= 0:
            continue
        slot[p] = n
        px, py, pz = centroids[p, 0], centroids[p, 1], centroids[p, 2]
        vx, vy, vz = view_vector(px, py, pz, perspective, ex, ey, ez, fwx, fwy, fwz)
        s_pts[n, 0], s_pts[n, 1], s_pts[n, 2] = px, py, pz
        s_norm[n, 0], s_norm[n, 1], s_norm[n, 2] = pnormals[p, 0], pnormals[p, 1], pnormals[p, 2]
        s_view[n, 0], s_view[n, 1], s_view[n, 2] = vx, vy, vz
        s_mat[n] = face_material[f]
        n += 1
    return slot, s_pts[:n], s_norm[:n], s_view[:n], s_mat[:n]


def shade_flat(fragments, geometry, camera, materials, lights, specular="phong", *,
               stats=None):
    """Flat-shade a fragment buffer.

    ``fragments, geometry, camera, materials, lights, specular, stats``: as every shading
    method (:mod:`renderlab.shading`). Reads the buffer's ``prim`` and the geometry's
    ``face_polygon``, ``face_material``, ``polygon_centroids`` and ``polygon_normals``;
    ``stats`` gets ``polygons_lit`` (visible source polygons, each lit once).
    """
    specular_code(specular)  # validate before any work
    prim = np.ascontiguousarray(fragments.prim, np.int32)
    h, w, _ = prim.shape
    face_polygon = np.ascontiguousarray(geometry.face_polygon, np.int32)
    perspective, eye, forward = pack_camera(camera)
    slot, s_pts, s_norm, s_view, s_mat = _polygon_slots(
        visible_face_mask(prim, len(geometry.faces)), face_polygon,
        np.ascontiguousarray(geometry.face_material, np.int32),
        np.ascontiguousarray(geometry.polygon_centroids, np.float64).reshape(-1, 3),
        np.ascontiguousarray(geometry.polygon_normals, np.float64).reshape(-1, 3),
        perspective, eye, forward)
    # two-sided with respect to the eye at the centroid
    table = illuminate_points(s_pts, s_norm, s_view, s_mat, materials, lights, specular,
                              two_sided=True)
    out = np.empty((h, w, 3), np.float32)
    bary = np.ascontiguousarray(fragments.bary, np.float32)  # not read: one row per face
    gather_corners(prim, bary, slot[face_polygon].reshape(-1, 1), table, out)
    if stats is not None:
        stats["polygons_lit"] = int(len(s_mat))
    return out


METHOD = Method("flat", "shading", shade_flat,
                "constant (flat) shading: each polygon lit once, at its centroid (section 5.2.4)")


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
