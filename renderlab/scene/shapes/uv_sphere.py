"""The ``uv_sphere`` primitive: latitude-longitude unit sphere, one pole vertex each end.

``stacks`` bands from the +y pole to the -y pole, ``slices`` segments around +y. The poles
are single vertices with a fan of ``slices`` triangles each (no zero-area pole triangles);
the bands between are quads, one polygon of two triangles each. Like a texture-mapped UV
sphere the seam is kept: column ``slices`` (longitude 2 pi) repeats column 0 as separate
vertices, equal to round-off; the geometry stage merges coincident vertices before it
smooths normals or checks closedness, so the seam is smooth and the sphere closed.

Counts: ``2 + (stacks - 1) * (slices + 1)`` vertices, ``2 * slices * (stacks - 1)`` faces,
``slices * stacks`` polygons.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["uv_sphere"]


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
    v[0, 0], v[0, 1], v[0, 2] = 0.0, 1.0, 0.0
    v[1, 0], v[1, 1], v[1, 2] = 0.0, -1.0, 0.0
    for i in range(stacks - 1):
        for j in range(cols):
            k = 2 + i * cols + j
            v[k, 0] = st[i] * cp[j]
            v[k, 1] = ct[i]
            v[k, 2] = -st[i] * sp[j]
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
