"""The ``sphere`` primitive: a subdivided icosahedron on the unit sphere.

Level 0 is the icosahedron (12 vertices, 20 faces); each level splits every triangle into
four at its edge midpoints and pushes the new vertices out onto the sphere, so level k has
``10 * 4**k + 2`` vertices, ``30 * 4**k`` edges and ``20 * 4**k`` faces, all vertices at
radius 1 (to round-off). Each triangle is its own polygon. Vectorized: one ``np.unique``
over the edges per level, no per-triangle Python (level 8, 1.3M faces, in ~0.3 s).
"""

from __future__ import annotations

import numpy as np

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


def _subdivide(v: np.ndarray, f: np.ndarray):
    """One 1-to-4 split; new midpoints projected onto the unit sphere."""
    nv = len(v)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])   # (3m, 2): ab, bc, ca
    lo = np.minimum(e[:, 0], e[:, 1])
    hi = np.maximum(e[:, 0], e[:, 1])
    keys, first, inverse = np.unique(lo * nv + hi, return_index=True, return_inverse=True)
    ends_lo, ends_hi = lo[first], hi[first]
    mid = v[ends_lo] + v[ends_hi]
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    m = len(f)
    mids = (inverse.reshape(3, m) + nv).T                            # (m, 3): ab, bc, ca
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    ab, bc, ca = mids[:, 0], mids[:, 1], mids[:, 2]
    new_f = np.empty((4 * m, 3), dtype=np.int64)
    new_f[0::4] = np.stack([a, ab, ca], axis=1)
    new_f[1::4] = np.stack([b, bc, ab], axis=1)
    new_f[2::4] = np.stack([c, ca, bc], axis=1)
    new_f[3::4] = np.stack([ab, bc, ca], axis=1)
    return np.concatenate([v, mid]), new_f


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
