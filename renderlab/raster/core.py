"""The raster core: which samples a screen triangle covers, and its depth there.

Every visible-surface method must decide coverage and depth exactly as the depth buffer
does, or their images differ at edges and where surfaces meet. These helpers are that
decision, written once:

- :func:`triangle_table`: per triangle, its three canonical edge functions
  ``E(p) = A (py - oy) - B (px - ox)`` (inside positive; the origin is the edge's
  lexicographically smaller endpoint, so the two triangles sharing an edge evaluate it with
  the same arithmetic, :func:`edge_setup`), the top-left flag of each edge (a sample
  exactly on an edge belongs to the triangle whose edge is a top or left one, never to
  both), and ``1 / (2 |area|)``;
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

from renderlab.raster.setup import canonical_area2

__all__ = ["triangle_table", "table_of", "covers", "depth_at", "nearer", "edge_setup",
           "triangle_setup", "edge_inside", "plane_depth"]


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
        (ok, inv, a0, b0, ox0, oy0, t0, a1, b1, ox1, oy1, t1, a2, b2, ox2, oy2,
         t2) = triangle_setup(xy[t, 0, 0], xy[t, 0, 1], xy[t, 1, 0], xy[t, 1, 1], xy[t, 2, 0],
                              xy[t, 2, 1])
        valid[t] = ok
        inva[t] = inv
        if not ok:
            for k in range(3):
                for c in range(4):
                    E[t, k, c] = 0.0
                TL[t, k] = False
            continue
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


@njit(cache=True)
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
    inside = edge_inside(e0, TL[t, 0]) & edge_inside(e1, TL[t, 1]) & edge_inside(e2, TL[t, 2])
    return inside, e0, e1, e2


@njit(cache=True)
def depth_at(z, inva, t, e0, e1, e2):
    """NDC depth of triangle ``t`` where its edge values are ``e0, e1, e2``.

    ``z`` is the (m, 3) NDC z of the corners; smaller is nearer.
    """
    return plane_depth(e0, e1, e2, z[t, 0], z[t, 1], z[t, 2], inva[t])


@njit(cache=True)
def nearer(z, t, best_z, best_t):
    """Whether a hit of triangle ``t`` at depth ``z`` replaces the best so far: nearer, or
    as near and listed earlier (the depth buffer keeps the first submitted)."""
    return (z < best_z) | ((z == best_z) & (best_t >= 0) & (t < best_t))


# ---------------------------------------------------------------------- scalar forms
# The same decisions on scalars, for kernels that keep the edge values in registers (the
# rasterizer hoists each row's term out of its column loop) or their own tables.

@njit(cache=True)
def edge_setup(xa, ya, xb, yb, sign):
    """Canonical edge a -> b: ``E(p) = A (py - oy) - B (px - ox)``, inside positive.

    Parameters
    ----------
    xa, ya, xb, yb : float
        Raster endpoints in the triangle's order.
    sign : float
        +1 or -1: the triangle's orientation (sign of its canonical doubled area).

    Returns
    -------
    A, B, ox, oy : float
        Coefficients and canonical origin (the lexicographically smaller endpoint).
    topleft : bool
        Whether samples with E == 0 belong to this triangle: a top edge (``B == 0``,
        inside below it, ``A > 0``) or a left edge (``B < 0``).
    """
    # selects, not branches: the endpoint order is a coin flip per edge
    sw = (xa > xb) | ((xa == xb) & (ya > yb))
    ox = xb if sw else xa
    oy = yb if sw else ya
    dx = (xa - xb) if sw else (xb - xa)
    dy = (ya - yb) if sw else (yb - ya)
    s = -sign if sw else sign
    a = s * dx
    b = s * dy
    return a, b, ox, oy, (b < 0.0) | ((b == 0.0) & (a > 0.0))


@njit(cache=True)
def triangle_setup(x0, y0, x1, y1, x2, y2):
    """One row of :func:`triangle_table` from the raster corners.

    Returns
    -------
    valid : bool
        False for a zero-area (or non-finite) triangle, which covers nothing.
    inva : float
        ``1 / (2 |area|)``; 0 when not valid.
    a0, b0, ox0, oy0, t0, a1, ..., t2 : float and bool
        :func:`edge_setup` of the edges opposite corners 0, 1 and 2.
    """
    area = canonical_area2(x0, y0, x1, y1, x2, y2)
    ok = area != 0.0 and np.isfinite(area)
    sign = 1.0 if area > 0.0 else -1.0
    inva = 1.0 / (sign * area) if ok else 0.0
    a0, b0, ox0, oy0, t0 = edge_setup(x1, y1, x2, y2, sign)
    a1, b1, ox1, oy1, t1 = edge_setup(x2, y2, x0, y0, sign)
    a2, b2, ox2, oy2, t2 = edge_setup(x0, y0, x1, y1, sign)
    return (ok, inva, a0, b0, ox0, oy0, t0, a1, b1, ox1, oy1, t1, a2, b2, ox2, oy2, t2)


@njit(cache=True)
def edge_inside(e, topleft):
    """The fill rule on one edge value: inside when positive, or zero on a top-left edge."""
    return (e > 0.0) | ((e == 0.0) & topleft)


@njit(cache=True)
def plane_depth(e0, e1, e2, z0, z1, z2, inva):
    """NDC depth from the three edge values and the corners' NDC z (see :func:`depth_at`)."""
    return (e0 * z0 + e1 * z1 + e2 * z2) * inva

from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
