"""Gouraud shading: light the visible vertices once, interpolate intensities per sample.

The vertices of the faces the buffer sees are each lit once, at their position with their
vertex normal (``Geometry.normals``) and the view vector there; every covered sample then
takes ``b0*I0 + b1*I1 + b2*I2`` with its fragment barycentrics (b0 = 1 - b1 - b2) - the
same linear interpolation as the course's scan-line formulas, done perspective-correctly.

Two-sided lighting is decided per *face*: where the eye is behind a visible face's plane
(F.(eye - P0) < 0, F the geometric face normal, P0 its first vertex; for orthographic
cameras F.forward > 0) its vertices are lit with their normals negated. A vertex shared by
a front-facing and a back-facing visible face (the rim of an open surface) is therefore
lit twice, once per side, and each face interpolates its own side's intensities, so a back
face seen from behind is lit on its visible side. A vertex normal is otherwise used as
given, even where it tilts away from the eye near a silhouette.

A vertex is lit once per (side, material); in the rare mesh where faces of different
materials share a vertex, the later materials' corners are lit separately. A zero vertex
normal (shorter than ``TOL.zero_normal``) falls back to the normal of the face using it,
lit per corner. The samples' gather: :func:`~renderlab.shading.gather.gather_corners`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..tolerances import TOL
from ..registry import Method
from .gather import gather_corners
from .illumination import (KERNEL, face_side, illuminate_points, pack_camera, specular_code,
                           view_vector, visible_face_mask)

__all__ = ["shade_gouraud", "METHOD"]


@njit(**KERNEL)
def _vertex_slots(visible, faces, fnorms, fmat, verts, vnorms, perspective, eye, forward,
                  zero_normal):
    """Number the (vertex, side, material) combinations the visible faces need.

    Parameters
    ----------
    visible : (nf,) uint8
        :func:`~renderlab.shading.illumination.visible_face_mask`.

    Returns
    -------
    corner : (nf, 3) int32
        Intensity-table row of each corner of each visible face (other rows undefined).
    slot_point, slot_normal, slot_view : (n, 3) float64
        Where, with which oriented unit normal and view vector, each slot is lit.
    slot_material : (n,) int32
    """
    nv = verts.shape[0]
    nf = faces.shape[0]
    vslot = np.full((nv, 2), -1, np.int32)
    nvis = 0
    for f in range(nf):
        nvis += visible[f]
    cap = 3 * nvis
    s_pts = np.empty((cap, 3), np.float64)
    s_norm = np.empty((cap, 3), np.float64)
    s_view = np.empty((cap, 3), np.float64)
    s_mat = np.empty(cap, np.int32)
    corner = np.empty((nf, 3), np.int32)
    ex, ey, ez = eye[0], eye[1], eye[2]
    fwx, fwy, fwz = forward[0], forward[1], forward[2]
    zn2 = zero_normal * zero_normal
    n = 0
    for f in range(nf):
        if visible[f] == 0:
            continue
        fx, fy, fz = fnorms[f, 0], fnorms[f, 1], fnorms[f, 2]
        v0 = faces[f, 0]
        if perspective:
            side = face_side(fx, fy, fz, ex - verts[v0, 0], ey - verts[v0, 1],
                             ez - verts[v0, 2])
        else:
            side = face_side(fx, fy, fz, -fwx, -fwy, -fwz)
        sidx = 0 if side > 0.0 else 1
        m = fmat[f]
        for c in range(3):
            v = faces[f, c]
            q = vslot[v, sidx]  # -1: not lit yet, -2: zero normal, lit per corner
            if q < 0 or s_mat[q] != m:
                nx, ny, nz = vnorms[v, 0], vnorms[v, 1], vnorms[v, 2]
                if nx * nx + ny * ny + nz * nz < zn2:
                    nx, ny, nz = fx, fy, fz  # zero vertex normal: this face's normal
                    vslot[v, sidx] = -2
                elif q == -1:
                    vslot[v, sidx] = n  # the first material owns the shared slot
                q = n
                px, py, pz = verts[v, 0], verts[v, 1], verts[v, 2]
                vx, vy, vz = view_vector(px, py, pz, perspective, ex, ey, ez, fwx, fwy, fwz)
                s_pts[n, 0], s_pts[n, 1], s_pts[n, 2] = px, py, pz
                s_norm[n, 0], s_norm[n, 1], s_norm[n, 2] = side * nx, side * ny, side * nz
                s_view[n, 0], s_view[n, 1], s_view[n, 2] = vx, vy, vz
                s_mat[n] = m
                n += 1
            corner[f, c] = q
    return corner, s_pts[:n], s_norm[:n], s_view[:n], s_mat[:n]


def shade_gouraud(fragments, geometry, camera, materials, lights, specular="phong", *,
                  stats=None):
    """Gouraud-shade a fragment buffer.

    ``fragments, geometry, camera, materials, lights, specular, stats``: as every shading
    method (:mod:`renderlab.shading`). Reads the buffer's ``prim`` and ``bary`` and the
    geometry's ``vertices``, ``normals``, ``faces``, ``face_normals`` and
    ``face_material``; ``stats`` gets ``vertices_lit`` (lit (vertex, side, material)
    combinations).
    """
    specular_code(specular)  # validate before any work
    prim = np.ascontiguousarray(fragments.prim, np.int32)
    bary = np.ascontiguousarray(fragments.bary, np.float32)
    h, w, _ = prim.shape
    perspective, eye, forward = pack_camera(camera)
    visible = visible_face_mask(prim, len(geometry.faces))
    corner, s_pts, s_norm, s_view, s_mat = _vertex_slots(
        visible, np.ascontiguousarray(geometry.faces, np.int32),
        np.ascontiguousarray(geometry.face_normals, np.float64),
        np.ascontiguousarray(geometry.face_material, np.int32),
        np.ascontiguousarray(geometry.vertices, np.float64),
        np.ascontiguousarray(geometry.normals, np.float64), perspective, eye, forward,
        float(TOL.zero_normal))
    table = illuminate_points(s_pts, s_norm, s_view, s_mat, materials, lights, specular)
    out = np.empty((h, w, 3), np.float32)
    gather_corners(prim, bary, corner, table, out)
    if stats is not None:
        stats["vertices_lit"] = int(len(s_mat))
    return out


METHOD = Method("gouraud", "shading", shade_gouraud,
                "Gouraud: intensities lit at the vertices, interpolated across (section 5.2.4)",
                needs=frozenset({"vertex_normals"}))


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
