"""The ``polygons`` shape: polygons written out as vertex lists, as in the course's exercises.

Every polygon is fan-triangulated from its first vertex, each triangle remembering its
source polygon (its index in ``faces``). That is exact for convex planar polygons; a polygon
that is not planar or not convex is triangulated the same way (the result then is not that
polygon), and :func:`polygon_problems` says which, for the build's warnings. Zero-area fan
triangles (repeated or coincident vertices, collinear runs) are left in; the geometry stage
drops and counts them.
"""

from __future__ import annotations

import itertools

import numpy as np

from renderlab.tolerances import TOL

__all__ = ["polygons", "polygon_problems"]


def _flatten(faces):
    lengths = np.fromiter((len(f) for f in faces), dtype=np.int64, count=len(faces))
    flat = np.fromiter(itertools.chain.from_iterable(faces), dtype=np.int64,
                       count=int(lengths.sum()))
    starts = np.cumsum(lengths) - lengths
    return flat, lengths, starts


def polygons(vertices, faces):
    """Fan-triangulate a polygon list.

    Parameters
    ----------
    vertices : (n, 3) array_like of float
    faces : sequence of sequences of int
        Polygon ``p`` lists its vertex indices counter-clockwise seen from its front;
        at least 3 each, all ``< n`` (the schema checks both).

    Returns
    -------
    vertices : (n, 3) float64
    faces : (sum(k_p - 2), 3) int64
        Triangles ``(f[0], f[t], f[t + 1])``, t = 1 .. k_p - 2, polygon by polygon.
    face_polygon : (sum(k_p - 2),) int64
        Index of each triangle's polygon in ``faces``.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    flat, lengths, starts = _flatten(faces)
    if len(lengths) and (lengths.min() < 3 or flat.min() < 0 or flat.max() >= len(v)):
        raise ValueError("each polygon needs >= 3 vertex indices in 0 .. len(vertices) - 1")
    ntri = lengths - 2
    polygon = np.repeat(np.arange(len(lengths), dtype=np.int64), ntri)
    t = np.arange(int(ntri.sum()), dtype=np.int64) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
    base = np.repeat(starts, ntri)
    tri = np.stack([flat[base], flat[base + t], flat[base + t + 1]], axis=1)
    return v, tri, polygon


def polygon_problems(vertices, faces):
    """Which polygons fan triangulation does not represent exactly.

    ``vertices`` and ``faces`` as :func:`polygons` takes them.

    Returns
    -------
    nonplanar : (p,) bool
        A vertex lies off the polygon's best plane (Newell normal through its centroid) by
        more than ``TOL.polygon_planarity`` times the polygon's size (its longest
        vertex-to-centroid distance).
    nonconvex : (p,) bool
        A corner turns the wrong way (reflex, beyond ``TOL.polygon_convexity``), or the
        boundary winds around more than once (a star), or its lobes cancel (a bow tie:
        zero net area, real fan triangles). Polygons whose fan triangles all have zero
        area are neither: the build drops them.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    flat, lengths, starts = _flatten(faces)
    p = len(lengths)
    owner = np.repeat(np.arange(p), lengths)
    pos = v[flat]                                                     # (K, 3) corners
    nxt = np.arange(len(flat)) + 1
    last = starts + lengths - 1
    nxt[last] = starts                                                # wrap within polygon
    prv = np.empty_like(nxt)
    prv[nxt] = np.arange(len(flat))
    # Newell normal (twice the vector area) and centroid of each polygon.
    a, b = pos, pos[nxt]
    newell = np.stack([np.bincount(owner, (a[:, 1] - b[:, 1]) * (a[:, 2] + b[:, 2]), p),
                       np.bincount(owner, (a[:, 2] - b[:, 2]) * (a[:, 0] + b[:, 0]), p),
                       np.bincount(owner, (a[:, 0] - b[:, 0]) * (a[:, 1] + b[:, 1]), p)], axis=1)
    centre = np.stack([np.bincount(owner, pos[:, c], p) for c in range(3)], axis=1)
    centre /= lengths[:, None]
    rel = pos - centre[owner]
    size = np.zeros(p)
    np.maximum.at(size, owner, np.linalg.norm(rel, axis=1))
    area2 = np.linalg.norm(newell, axis=1)
    flat_enough = area2 > TOL.degenerate_area * size ** 2
    n = np.zeros_like(newell)
    n[flat_enough] = newell[flat_enough] / area2[flat_enough, None]
    off_signed = np.einsum("ij,ij->i", rel, n[owner])
    off = np.abs(off_signed)
    dev = np.zeros(p)
    np.maximum.at(dev, owner, off)
    nonplanar = flat_enough & (dev > TOL.polygon_planarity * size)
    # Turning at each corner, signed about the polygon normal, in the polygon's plane
    # (a skew polygon's 3D corner angles do not add up to its winding).
    flat_pos = pos - off_signed[:, None] * n[owner]
    e_in = flat_pos - flat_pos[prv]
    e_out = flat_pos[nxt] - flat_pos
    cr = np.einsum("ij,ij->i", np.cross(e_in, e_out), n[owner])
    dt = np.einsum("ij,ij->i", e_in, e_out)
    scale = np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1)
    reflex = cr < -TOL.polygon_convexity * scale
    turning = np.bincount(owner, np.arctan2(cr, dt), p)
    wrong = np.bincount(owner, reflex, p) > 0
    wound_twice = turning > 2.0 * np.pi * (1.0 + TOL.polygon_convexity) + TOL.winding_slack
    # A self-intersecting polygon (a bow tie) can have zero net vector area while its fan
    # triangles are real (the build keeps them): it is not convex, and not degenerate.
    first = pos[starts][owner]
    fan = np.bincount(owner, np.linalg.norm(np.cross(pos - first, pos[nxt] - first), axis=1), p)
    cancelled = ~flat_enough & (fan > TOL.degenerate_area * size ** 2)
    nonconvex = (flat_enough & (wrong | wound_twice)) | cancelled
    return nonplanar, nonconvex
