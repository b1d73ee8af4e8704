"""Homogeneous clipping (Sutherland-Hodgman) of the few triangles that need it.

Clip space is OpenGL's (``CameraModel.clip_matrix``): a point (x, y, z, w) is inside the
view volume's depth range when ``-w <= z <= w`` (near plane at depth ``near``, far plane at
depth ``far``, for both camera kinds). Besides the near and far planes a triangle is clipped
against a *guard band* ``|x| <= G w``, ``|y| <= G w`` (``G = TOL.guard_band``), far outside
the viewport, only so that raster coordinates stay bounded; the viewport's own edges are
left to the rasterizer's bounding box and edge functions.

Every plane is a half-space ``dist(v) >= 0`` with ``dist`` linear in the clip coordinates:

======  ===============  =======
plane   dist             outcode
======  ===============  =======
near    ``z + w``        16
far     ``w - z``        32
left    ``G w + x``      1
right   ``G w - x``      2
bottom  ``G w + y``      4
top     ``G w - y``      8
======  ===============  =======

Outcode bits 64..512 mark the outside of the viewport itself (``x < -w``, ``x > w``,
``y < -w``, ``y > w``): a triangle all of whose vertices share a bit is invisible and is
rejected without clipping.

Polygons are carried as rows of 9 float64 values: clip ``x, y, z, w``, the barycentric
coordinates ``b0, b1, b2`` of the point in the ORIGINAL triangle, its view depth, and the
index of the original mesh vertex (``-1`` for a vertex made by clipping). Clip coordinates,
barycentrics and depth are all affine in the world-space point, so linear interpolation in
clip space gives each new vertex its exact original barycentrics.

Watertightness across clipped edges: the intersection of an edge with a plane is always
computed from the lexicographically smaller endpoint (by clip coordinates), so two
triangles sharing an edge that crosses a plane make bitwise-identical new vertices, and
the rasterizer's canonical edge functions then agree on the shared sub-edge.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["OUT_NEAR", "OUT_FAR", "OUT_CLIP", "OUT_VIEW", "clip_dist", "outcode",
           "clip_polygon", "clip_triangle"]

#: Outcode bits of the clipping planes (near, far, guard band).
OUT_LEFT, OUT_RIGHT, OUT_BOTTOM, OUT_TOP, OUT_NEAR, OUT_FAR = 1, 2, 4, 8, 16, 32
#: All bits of planes a triangle is clipped against.
OUT_CLIP = 63
#: Bits of the viewport's own sides (reject only, never clipped against).
OUT_VIEW = 64 | 128 | 256 | 512

#: Components of one polygon vertex row.
NCOMP = 9
#: A triangle clipped by 6 planes has at most 3 + 6 vertices.
MAX_POLY = 9


@njit(cache=True)
def clip_dist(x, y, z, w, plane, guard):
    """Signed distance (inside >= 0) of a clip-space point from plane ``plane``.

    Parameters
    ----------
    x, y, z, w : float
        Clip coordinates.
    plane : int
        0 left, 1 right, 2 bottom, 3 top, 4 near, 5 far (bit ``1 << plane`` of the outcode).
    guard : float
        Guard-band factor G.
    """
    if plane == 0:
        return guard * w + x
    if plane == 1:
        return guard * w - x
    if plane == 2:
        return guard * w + y
    if plane == 3:
        return guard * w - y
    if plane == 4:
        return z + w
    return w - z


@njit(cache=True)
def outcode(x, y, z, w, guard):
    """Outcode of one clip-space point: bit ``1 << p`` set where ``clip_dist(p) < 0``,
    plus the viewport bits 64 (x < -w), 128 (x > w), 256 (y < -w), 512 (y > w)."""
    c = 0
    for p in range(6):
        if clip_dist(x, y, z, w, p, guard) < 0.0:
            c |= 1 << p
    if x < -w:
        c |= 64
    if x > w:
        c |= 128
    if y < -w:
        c |= 256
    if y > w:
        c |= 512
    return c


@njit(cache=True)
def _lex_less(a, b):
    for k in range(4):
        if a[k] < b[k]:
            return True
        if a[k] > b[k]:
            return False
    return False


@njit(cache=True)
def clip_polygon(src, n, plane, guard, dst):
    """Clip a convex polygon against one plane (one Sutherland-Hodgman pass).

    Parameters
    ----------
    src : (MAX_POLY, NCOMP) float64
        Input vertices (rows ``0..n-1``).
    n : int
        Number of input vertices.
    plane : int
        Plane index (see :func:`clip_dist`).
    guard : float
        Guard-band factor G.
    dst : (MAX_POLY, NCOMP) float64
        Output vertices, written in place.

    Returns
    -------
    int
        Number of output vertices (0 when the polygon is entirely outside).
    """
    m = 0
    if n == 0:
        return 0
    for k in range(n):
        a = src[k]
        b = src[(k + 1) % n]
        da = clip_dist(a[0], a[1], a[2], a[3], plane, guard)
        db = clip_dist(b[0], b[1], b[2], b[3], plane, guard)
        ina = da >= 0.0
        if ina:
            dst[m, :] = a
            m += 1
        if ina != (db >= 0.0):
            # canonical endpoint order: both triangles sharing this edge make the same vertex
            if _lex_less(a, b):
                p, q, dp, dq = a, b, da, db
            else:
                p, q, dp, dq = b, a, db, da
            t = dp / (dp - dq)
            for c in range(NCOMP - 1):
                dst[m, c] = p[c] + t * (q[c] - p[c])
            dst[m, NCOMP - 1] = -1.0
            m += 1
    return m


@njit(cache=True)
def clip_triangle(tri, planes, guard, out):
    """Clip one triangle against the planes whose outcode bits are set in ``planes``.

    Parameters
    ----------
    tri : (3, NCOMP) float64
        The triangle's vertices (clip x, y, z, w, original barycentrics, depth, vertex id).
    planes : int
        Outcode bits of the planes to clip against (others cannot cut it).
    guard : float
        Guard-band factor G.
    out : (MAX_POLY, NCOMP) float64
        The clipped convex polygon, written in place.

    Returns
    -------
    int
        Number of polygon vertices (0, or 3..9).
    """
    a = np.empty((MAX_POLY, NCOMP))
    b = np.empty((MAX_POLY, NCOMP))
    a[:3, :] = tri
    n = 3
    for p in (4, 5, 0, 1, 2, 3):
        if planes & (1 << p):
            n = clip_polygon(a, n, p, guard, b)
            a, b = b, a
            if n < 3:
                return 0
    out[:n, :] = a[:n, :]
    return n


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
