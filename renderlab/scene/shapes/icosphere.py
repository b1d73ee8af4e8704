"""The ``sphere`` primitive: a subdivided icosahedron on the unit sphere.

Level 0 is the icosahedron (12 vertices, 20 faces); each level splits every triangle into
four at its edge midpoints and pushes the new vertices out onto the sphere, so level k has
``10 * 4**k + 2`` vertices, ``30 * 4**k`` edges and ``20 * 4**k`` faces, all vertices at
radius 1 (to round-off). Each triangle is its own polygon. One compiled pass per level
(a counting sort of the edges by their lower vertex, no per-triangle Python): level 8,
1.3M faces, in ~30 ms.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["icosphere", "icosahedron"]


def icosahedron():
    """The unit icosahedron, faces counter-clockwise seen from outside.

    Returns
    -------
    vertices : (12, 3) float64
        On the unit sphere.
    faces : (20, 3) int64
    """
    p = (1.0 + 5.0 ** 0.5) / 2.0
    v = np.array([[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0],
                  [0, -1, p], [0, 1, p], [0, -1, -p], [0, 1, -p],
                  [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]], dtype=np.float64)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
                  [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
                  [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                  [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    # Orient every face outward (right-hand rule): the icosahedron is convex about 0.
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) < 0
    f[inward] = f[inward][:, [0, 2, 1]]
    return v, f


@njit(cache=True)
def _subdivide(v, f):
    """One 1-to-4 split; new midpoints projected onto the unit sphere.

    The midpoints are numbered after the old vertices in the order of their edge's
    ``(lo, hi)`` vertex pair: a counting sort by ``lo``, then a short insertion sort of each
    vertex's ``hi`` ends (valences are small). Each face's triangles are, in order,
    ``(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)``.

    Parameters
    ----------
    v : (nv, 3) float64
    f : (m, 3) int64

    Returns
    -------
    vertices : (nv + edges, 3) float64
    faces : (4 m, 3) int64
    """
    nv = v.shape[0]
    m = f.shape[0]
    start = np.zeros(nv + 1, np.int64)
    for i in range(m):
        for k in range(3):
            start[min(f[i, k], f[i, (k + 1) % 3]) + 1] += 1
    for a in range(nv):
        start[a + 1] += start[a]
    fill = start[:-1].copy()
    hi = np.empty(3 * m, np.int64)
    edge = np.empty(3 * m, np.int64)          # edge k of face i is k * m + i (ab, bc, ca)
    for k in range(3):
        for i in range(m):
            a, b = f[i, k], f[i, (k + 1) % 3]
            lo = min(a, b)
            hi[fill[lo]] = max(a, b)
            edge[fill[lo]] = k * m + i
            fill[lo] += 1
    inverse = np.empty(3 * m, np.int64)      # midpoint (0-based) of every edge
    ends = np.empty((3 * m, 2), np.int64)
    r = 0
    for lo in range(nv):
        s0, s1 = start[lo], start[lo + 1]
        for e in range(s0 + 1, s1):           # insertion sort by hi, ties in edge order
            x, y = hi[e], edge[e]
            j = e - 1
            while j >= s0 and hi[j] > x:
                hi[j + 1] = hi[j]
                edge[j + 1] = edge[j]
                j -= 1
            hi[j + 1] = x
            edge[j + 1] = y
        for e in range(s0, s1):
            if e > s0 and hi[e] == hi[e - 1]:
                inverse[edge[e]] = r - 1
            else:
                ends[r, 0] = lo
                ends[r, 1] = hi[e]
                inverse[edge[e]] = r
                r += 1
    out_v = np.empty((nv + r, 3))
    out_v[:nv] = v
    for q in range(r):
        a, b = ends[q, 0], ends[q, 1]
        x = v[a, 0] + v[b, 0]
        y = v[a, 1] + v[b, 1]
        z = v[a, 2] + v[b, 2]
        n = math.sqrt(x * x + y * y + z * z)
        out_v[nv + q, 0] = x / n
        out_v[nv + q, 1] = y / n
        out_v[nv + q, 2] = z / n
    out_f = np.empty((4 * m, 3), np.int64)
    for i in range(m):
        a, b, c = f[i, 0], f[i, 1], f[i, 2]
        ab, bc, ca = inverse[i] + nv, inverse[m + i] + nv, inverse[2 * m + i] + nv
        out_f[4 * i, 0], out_f[4 * i, 1], out_f[4 * i, 2] = a, ab, ca
        out_f[4 * i + 1, 0], out_f[4 * i + 1, 1], out_f[4 * i + 1, 2] = b, bc, ab
        out_f[4 * i + 2, 0], out_f[4 * i + 2, 1], out_f[4 * i + 2, 2] = c, ca, bc
        out_f[4 * i + 3, 0], out_f[4 * i + 3, 1], out_f[4 * i + 3, 2] = ab, bc, ca
    return out_v, out_f


def icosphere(subdivisions: int = 3):
    """Unit icosphere, canonical form of the ``sphere`` shape.

    Parameters
    ----------
    subdivisions : int
        Levels of 1-to-4 subdivision (0 = icosahedron).

    Returns
    -------
    vertices : (10 * 4**k + 2, 3) float64
        On the unit sphere: ``|v| == 1`` to within 1 ulp-ish round-off.
    faces : (20 * 4**k, 3) int64
        Counter-clockwise seen from outside.
    face_polygon : (20 * 4**k,) int64
        ``arange``: every triangle is its own polygon.
    """
    if subdivisions < 0:
        raise ValueError("subdivisions must be >= 0")
    v, f = icosahedron()
    for _ in range(int(subdivisions)):
        v, f = _subdivide(v, f)
    return v, f, np.arange(len(f), dtype=np.int64)


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
