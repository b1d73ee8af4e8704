"""Shadow rays as a student reads them: every light source, every face, no tree.

The decision of :mod:`renderlab.shadows.rays` written plainly with numpy: from the point
moved off its face, a ray to each source; each face it crosses (Moller-Trumbore: solve
``o + t d = a + u e1 + v e2`` for t, u, v; a hit has u, v >= 0, u + v <= 1 and t between
0 and the light) lets through ``1 - opacity``. The group's visible fraction is the
diffuse-weighted average over its sources. ``tests/shadows`` checks it equals the kernel.
"""

from __future__ import annotations

import numpy as np

__all__ = ["group_visibility_reference"]


def _crossings(origin, direction, tmax, verts, faces):
    """(nf,) bool: the faces the ray ``origin + t direction``, 0 < t < tmax, crosses."""
    a, b, c = (verts[faces[:, k]] for k in range(3))
    e1, e2 = b - a, c - a
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = origin - a
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ direction) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
    return (det != 0) & (u >= 0) & (u <= 1) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < tmax)


def group_visibility_reference(pts, nrm, own, lights, verts, faces, opacity, offset,
                               own_obj=None, safe=None, face_obj=None, snrm=None):
    """The visible fraction of one light group at each point, face by face.

    Parameters
    ----------
    pts, nrm : (n, 3) float
        Points and their unit face normals turned to the eye.
    own : (n,) int
        Each point's face.
    lights : LightTable
        The group.
    verts : (nv, 3) float
    faces : (nf, 3) int
    opacity : (nf,) float
    offset : float
        The ray's start off the face, along the normal (world units).
    own_obj, safe : (n,) int and (n,) bool, optional
        Each point's object, and whether that object cannot shadow it: its faces are
        then not tested (``face_obj`` (nf,) int: each face's object) for a source in
        front of the face's plane.
    snrm : (n, 3) float, optional
        Shading normals, which weigh the sources; default ``nrm``.

    Returns
    -------
    (n,) float64
    """
    verts = np.asarray(verts, np.float64)
    faces = np.asarray(faces, np.int64)
    passes = 1.0 - np.asarray(opacity, np.float64)
    sources = []  # (direction to the source or its position, is_point, weight function)
    for k in range(lights.n_point):
        sources.append(("point", k))
    for k in range(lights.n_directional):
        sources.append(("dir", k))
    out = np.ones(len(pts))
    snrm = nrm if snrm is None else snrm
    for i, (p, n, sn) in enumerate(zip(np.asarray(pts, np.float64),
                                       np.asarray(nrm, np.float64),
                                       np.asarray(snrm, np.float64))):
        total = lit = 0.0
        for kind, k in sources:
            if kind == "point":
                to = lights.point_position[k] - p
                d = np.linalg.norm(to)
                if d == 0:
                    continue
                l = to / d
                a0, a1, a2 = lights.point_attenuation[k]
                w = max(sn @ l, 0.0) / (a0 + a1 * d + a2 * d * d)
                e = lights.point_normal[k]
                if e @ e > 0:
                    w *= max(-(e @ l), 0.0)
                w *= lights.point_intensity[k].sum()
                front = n @ l > 0
                o = p + (offset if front else -offset) * n
                ray = lights.point_position[k] - o
                dist = np.linalg.norm(ray)
                direction, tmax = ray / dist, dist - offset
                if w <= 0 or tmax <= 0:
                    continue
            else:
                l = -lights.dir_direction[k]
                w = max(sn @ l, 0.0) * lights.dir_intensity[k].sum()
                if w <= 0:
                    continue
                front = n @ l > 0
                o = p + (offset if front else -offset) * n
                direction, tmax = l, np.inf
            hit = _crossings(o, direction, tmax, verts, faces)
            if own[i] >= 0:
                hit[own[i]] = False
            if safe is not None and safe[i] and front:
                hit[np.asarray(face_obj) == own_obj[i]] = False
            total += w
            lit += w * np.prod(passes[hit])
        out[i] = lit / total if total > 0 else 1.0
    return out
