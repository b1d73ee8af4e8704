"""The raster core: which samples a screen triangle covers, and its depth there.

Every visible-surface method must decide coverage and depth exactly as the depth buffer
does, or their images differ at edges and where surfaces meet. These helpers are that
decision, written once:

- :func:`triangle_table`: per triangle, its three canonical edge functions
  ``E(p) = A (py - oy) - B (px - ox)`` (inside positive; the origin is the edge's
  lexicographically smaller endpoint, so the two triangles sharing an edge evaluate it with
  the same arithmetic, :func:`renderlab.raster.rasterize.edge_setup`), the top-left flag
  of each edge (a sample exactly on an edge belongs to the triangle whose edge is a top or
  left one, never to both), and ``1 / (2 |area|)``;
- :func:`covers`: the inside test of one triangle at one sample point, with the fill
  rule;
- :func:`depth_at`: the NDC depth there, ``(e0 z0 + e1 z1 + e2 z2) / (2 |area|)``, the
  screen-affine interpolation the course's incremental ``z' = z - A/C`` computes.

The depth buffer keeps the sample's nearest triangle and, on equal depth, the first
submitted; a method that finds the nearest another way takes the lowest triangle index on
ties (triangles are listed in submission order, :mod:`renderlab.raster.triangles`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from renderlab.raster.rasterize import edge_setup
from renderlab.raster.setup import canonical_area2

__all__ = ["triangle_table", "table_of", "covers", "depth_at", "nearer"]


@njit(cache=True, parallel=True)
def triangle_table(xy, E, TL, inva, valid):
    """Fill the per-triangle edge table.

    Parameters
    ----------
    xy : (m, 3, 2) float64
        Raster corners (x column, y row down).
    E : (m, 3, 4) float64
        Out: edge k (opposite corner k): ``A, B, ox, oy``.
    TL : (m, 3) bool
        Out: whether edge k is a top or left edge (samples on it are inside).
    inva : (m,) float64
        Out: ``1 / (2 |area|)``; 0 for a degenerate triangle.
    valid : (m,) bool
        Out: False for zero-area (or non-finite) triangles, which cover nothing.
    """
    for t in prange(xy.shape[0]):
        x0, y0 = xy[t, 0, 0], xy[t, 0, 1]
        x1, y1 = xy[t, 1, 0], xy[t, 1, 1]
        x2, y2 = xy[t, 2, 0], xy[t, 2, 1]
        area = canonical_area2(x0, y0, x1, y1, x2, y2)
        valid[t] = area != 0.0 and np.isfinite(area)
        inva[t] = 0.0
        if not valid[t]:
            for k in range(3):
                for c in range(4):
                    E[t, k, c] = 0.0
                TL[t, k] = False
            continue
        sign = 1.0 if area > 0.0 else -1.0
        inva[t] = 1.0 / (sign * area)
        a0, b0, ox0, oy0, t0 = edge_setup(x1, y1, x2, y2, sign)
        a1, b1, ox1, oy1, t1 = edge_setup(x2, y2, x0, y0, sign)
        a2, b2, ox2, oy2, t2 = edge_setup(x0, y0, x1, y1, sign)
        E[t, 0, 0], E[t, 0, 1], E[t, 0, 2], E[t, 0, 3], TL[t, 0] = a0, b0, ox0, oy0, t0
        E[t, 1, 0], E[t, 1, 1], E[t, 1, 2], E[t, 1, 3], TL[t, 1] = a1, b1, ox1, oy1, t1
        E[t, 2, 0], E[t, 2, 1], E[t, 2, 2], E[t, 2, 3], TL[t, 2] = a2, b2, ox2, oy2, t2


def table_of(tris):
    """The table of a :class:`~renderlab.raster.triangles.TriangleList`.

    Returns
    -------
    E : (m, 3, 4) float64
    TL : (m, 3) bool
    inva : (m,) float64
    valid : (m,) bool
        See :func:`triangle_table`.
    z : (m, 3) float64
        The corners' NDC z (for :func:`depth_at`).
    """
    from renderlab._threads import threads_for

    m = len(tris)
    E, TL = np.empty((m, 3, 4)), np.empty((m, 3), np.bool_)
    inva, valid = np.empty(m), np.empty(m, np.bool_)
    if m:
        with threads_for(m):  # one thread for a few triangles: no pause to wake the others
            triangle_table(tris.xy, E, TL, inva, valid)
    return E, TL, inva, valid, np.ascontiguousarray(tris.z, np.float64)


@njit(cache=True, inline="always")
def covers(E, TL, t, px, py):
    """Whether triangle ``t`` covers the sample point ``(px, py)``, and its edge values.

    Returns
    -------
    inside : bool
        Every edge value positive, or zero on a top-left edge.
    e0, e1, e2 : float
        The three edge functions at the point (for :func:`depth_at`).
    """
    e0 = E[t, 0, 0] * (py - E[t, 0, 3]) - E[t, 0, 1] * (px - E[t, 0, 2])
    e1 = E[t, 1, 0] * (py - E[t, 1, 3]) - E[t, 1, 1] * (px - E[t, 1, 2])
    e2 = E[t, 2, 0] * (py - E[t, 2, 3]) - E[t, 2, 1] * (px - E[t, 2, 2])
    inside = (((e0 > 0.0) | ((e0 == 0.0) & TL[t, 0]))
              & ((e1 > 0.0) | ((e1 == 0.0) & TL[t, 1]))
              & ((e2 > 0.0) | ((e2 == 0.0) & TL[t, 2])))
    return inside, e0, e1, e2


@njit(cache=True, inline="always")
def depth_at(z, inva, t, e0, e1, e2):
    """NDC depth of triangle ``t`` where its edge values are ``e0, e1, e2``.

    ``z`` is the (m, 3) NDC z of the corners; smaller is nearer.
    """
    return (e0 * z[t, 0] + e1 * z[t, 1] + e2 * z[t, 2]) * inva[t]


@njit(cache=True, inline="always")
def nearer(z, t, best_z, best_t):
    """Whether a hit of triangle ``t`` at depth ``z`` replaces the best so far: nearer, or
    as near and listed earlier (the depth buffer keeps the first submitted)."""
    return (z < best_z) | ((z == best_z) & (best_t >= 0) & (t < best_t))


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
