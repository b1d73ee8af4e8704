"""The ``uv_sphere`` primitive: latitude-longitude unit sphere, one pole vertex each end.

``stacks`` bands from the +y pole to the -y pole, ``slices`` segments around +y. The poles
are single vertices with a fan of ``slices`` triangles each (no zero-area pole triangles);
the bands between are quads, one polygon of two triangles each. Like a texture-mapped UV
sphere the seam is kept: column ``slices`` (longitude 2 pi) repeats column 0 as separate
vertices, equal to round-off; the geometry stage merges coincident vertices before it
smooths normals or checks closedness, so the seam is smooth and the sphere closed.

Counts: ``2 + (stacks - 1) * (slices + 1)`` vertices, ``2 * slices * (stacks - 1)`` faces,
``slices * stacks`` polygons.

:func:`uv_sphere_welded` is the same sphere as the geometry stage's merge leaves it: the
seam column dropped (its faces use column 0), plus what the stage needs to check, from the
object's transform alone, that merging its world-space vertices would change nothing else
(``build.py``): a lower bound on the distance between two of its vertices, and the seam
vertices with their partners. Its faces are closed by construction.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for as _threads

__all__ = ["uv_sphere", "uv_sphere_welded", "uv_sphere_separation"]


def uv_sphere(stacks: int = 16, slices: int = 32):
    """Unit UV sphere at the origin, poles on the y axis.

    Parameters
    ----------
    stacks : int
        Bands from pole to pole, >= 2.
    slices : int
        Segments around the y axis, >= 3.

    Returns
    -------
    vertices : (2 + (stacks-1)*(slices+1), 3) float64
        Vertex 0 is the +y pole, vertex 1 the -y pole, then rings from the top down,
        each ring ``slices + 1`` vertices counter-clockwise about +y (the last repeats the
        first, at longitude 2 pi).
    faces : (2*slices*(stacks-1), 3) int64
        Counter-clockwise seen from outside.
    face_polygon : (2*slices*(stacks-1),) int64
        Pole triangles are one polygon each, band quads one polygon per two triangles.
    """
    if stacks < 2 or slices < 3:
        raise ValueError("uv_sphere needs stacks >= 2 and slices >= 3")
    theta = np.pi * np.arange(1, stacks) / stacks               # polar angle of each ring
    phi = 2.0 * np.pi * np.arange(slices + 1) / slices          # longitude, seam repeated
    return _uv_sphere_mesh(np.sin(theta), np.cos(theta), np.cos(phi), np.sin(phi),
                           int(stacks), int(slices))


@njit(cache=True)
def _poles(v):
    """Rows 0 and 1 of the vertices: the north (+y) and south (-y) poles."""
    v[0, 0], v[0, 1], v[0, 2] = 0.0, 1.0, 0.0
    v[1, 0], v[1, 1], v[1, 2] = 0.0, -1.0, 0.0


@njit(cache=True)
def _ring_point(out, k, st, ct, cp, sp, i, j):
    """Row ``k`` of ``out``: ring ``i``'s point at column ``j``, from the rings' sines and
    cosines (st, ct by ring; cp, sp by column)."""
    out[k, 0] = st[i] * cp[j]
    out[k, 1] = ct[i]
    out[k, 2] = -st[i] * sp[j]


@njit(cache=True)
def _uv_sphere_mesh(st, ct, cp, sp, stacks, slices):
    """Vertices, faces and polygons from the rings' sines and cosines (one pass each).

    Ring vertex ``(x, y, z) = (st cos(phi), ct, -st sin(phi))`` ((x, y, -z) is
    counter-clockwise about +y); grid point (i, j) is vertex ``2 + i (slices + 1) + j``.
    Faces: the top fan ``(0, g[0, j], g[0, j+1])``, then each band quad (i, j)
    ``(a, b, c, d) = (g[i, j], g[i+1, j], g[i+1, j+1], g[i, j+1])`` as ``(a, b, c), (a, c, d)``
    (one polygon), then the bottom fan ``(g[-1, j], 1, g[-1, j+1])``.
    """
    cols = slices + 1
    nv = 2 + (stacks - 1) * cols
    v = np.empty((nv, 3))
    _poles(v)
    for i in range(stacks - 1):
        for j in range(cols):
            k = 2 + i * cols + j
            _ring_point(v, k, st, ct, cp, sp, i, j)
    nf = 2 * slices * (stacks - 1)
    f = np.empty((nf, 3), np.int64)
    poly = np.empty(nf, np.int64)
    n = 0
    for j in range(slices):
        f[n, 0], f[n, 1], f[n, 2] = 0, 2 + j, 2 + j + 1
        poly[n] = j
        n += 1
    q = slices
    for i in range(stacks - 2):
        for j in range(slices):
            a = 2 + i * cols + j
            b = a + cols
            c = b + 1
            d = a + 1
            f[n, 0], f[n, 1], f[n, 2] = a, b, c
            f[n + 1, 0], f[n + 1, 1], f[n + 1, 2] = a, c, d
            poly[n] = poly[n + 1] = q
            n += 2
            q += 1
    last = 2 + (stacks - 2) * cols
    for j in range(slices):
        f[n, 0], f[n, 1], f[n, 2] = last + j, 1, last + j + 1
        poly[n] = slices * (stacks - 1) + j
        n += 1
    return v, f, poly


def uv_sphere_separation(stacks: int, slices: int) -> float:
    """A lower bound on the distance between two distinct vertices of
    :func:`uv_sphere_welded` (the seam dropped).

    Two points of the unit sphere at polar angles differing by at least ``pi / stacks`` are
    at least ``2 sin(pi / (2 stacks))`` apart; two of one ring (radius at least
    ``sin(pi / stacks)``, at least ``2 pi / slices`` apart in longitude) at least
    ``2 sin(pi / stacks) sin(pi / slices)``. The stored vertices are within a few units of
    round-off (1e-16) of the exact points: the bound keeps a margin of 0.1 % and 1e-14.
    """
    exact = min(2.0 * np.sin(np.pi / (2 * stacks)),
                2.0 * np.sin(np.pi / stacks) * np.sin(np.pi / slices))
    return float(0.999 * exact - 1e-14)


def uv_sphere_welded(stacks: int = 16, slices: int = 32):
    """:func:`uv_sphere` with its seam merged: column ``slices`` dropped, its faces on column 0.

    Parameters
    ----------
    stacks, slices : int
        As for :func:`uv_sphere`.

    Returns
    -------
    vertices : (2 + (stacks-1)*slices, 3) float64
        :func:`uv_sphere`'s vertices without each ring's last (bit for bit the same values).
    faces : (2*slices*(stacks-1), 3) int32
        :func:`uv_sphere`'s faces, in the same order, on these vertices.
    face_polygon : (2*slices*(stacks-1),) int32
        As :func:`uv_sphere`'s.
    seam_vertices : (stacks-1, 3) float64
        The dropped vertices (longitude 2 pi), ring by ring.
    seam_partner : (stacks-1,) int64
        The vertex each was merged into (the ring's column 0).
    """
    if stacks < 2 or slices < 3:
        raise ValueError("uv_sphere needs stacks >= 2 and slices >= 3")
    if 2 * slices * (stacks - 1) > np.iinfo(np.int32).max:
        raise ValueError("uv_sphere: more faces than int32 indices allow")
    theta = np.pi * np.arange(1, stacks) / stacks
    phi = 2.0 * np.pi * np.arange(slices + 1) / slices
    with _threads(2 * slices * (stacks - 1)):
        return _uv_sphere_welded_mesh(np.sin(theta), np.cos(theta), np.cos(phi), np.sin(phi),
                                      int(stacks), int(slices))


@njit(cache=True, parallel=True)
def _uv_sphere_welded_mesh(st, ct, cp, sp, stacks, slices):
    """:func:`_uv_sphere_mesh` on grid point (i, j) = vertex ``2 + i slices + j mod slices``;
    ring by ring in parallel (each ring's vertices and band's faces are its own)."""
    nv = 2 + (stacks - 1) * slices
    v = np.empty((nv, 3))
    _poles(v)
    seam = np.empty((stacks - 1, 3))
    partner = np.empty(stacks - 1, np.int64)
    nf = 2 * slices * (stacks - 1)
    f = np.empty((nf, 3), np.int32)          # int32: what the Geometry holds
    poly = np.empty(nf, np.int32)
    for i in prange(stacks - 1):
        for j in range(slices):
            k = 2 + i * slices + j
            _ring_point(v, k, st, ct, cp, sp, i, j)
        _ring_point(seam, i, st, ct, cp, sp, i, slices)
        partner[i] = 2 + i * slices
        if i < stacks - 2:                    # band i: faces after the top fan
            n = slices + 2 * slices * i
            q = slices + slices * i
            for j in range(slices):
                a = 2 + i * slices + j
                d = 2 + i * slices + (j + 1) % slices
                b = a + slices
                c = d + slices
                f[n, 0], f[n, 1], f[n, 2] = a, b, c
                f[n + 1, 0], f[n + 1, 1], f[n + 1, 2] = a, c, d
                poly[n] = q
                poly[n + 1] = q
                n += 2
                q += 1
    for j in range(slices):                   # the fans
        f[j, 0], f[j, 1], f[j, 2] = 0, 2 + j, 2 + (j + 1) % slices
        poly[j] = j
    last = 2 + (stacks - 2) * slices
    n0 = nf - slices
    for j in range(slices):
        f[n0 + j, 0], f[n0 + j, 1], f[n0 + j, 2] = last + j, 1, last + (j + 1) % slices
        poly[n0 + j] = slices * (stacks - 1) + j
    return v, f, poly, seam, partner


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
