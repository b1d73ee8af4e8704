"""Exact pixel coverage: a screen triangle clipped to a pixel square, and its area.

The A-buffer's ``render.coverage: exact`` (:mod:`renderlab.visibility.abuffer`) gives each
fragment the area of its triangle inside its pixel instead of the fraction of samples it
covers. The clipping is Sutherland-Hodgman: the triangle, a convex polygon, is cut by the
four half-planes of the square ``[j, j+1] x [i, i+1]`` one after the other (each cut keeps a
convex polygon and adds at most one vertex), and the area of what remains is the
shoelace formula. Coordinates are taken relative to the pixel's corner, so the square is
``[0, 1]^2`` and a vertex cut at a side lies on it exactly.

:func:`clip_by_triangle` cuts a polygon by a triangle's three edges the same way: the
overlap of two fragments of one pixel (the compositing of exact coverage,
:mod:`renderlab.shading.exact_coverage`).

:mod:`renderlab.raster.pixel_area_reference` is the same in plain Python, tested equal.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["MAX_VERTICES", "clip_halfplane", "clip_to_pixel", "clip_by_triangle",
           "polygon_area", "pixel_area", "fragment_areas"]

#: Room for a clipped polygon: a triangle cut by the 4 sides (7 vertices) and then by up to
#: 8 triangles (3 more each).
MAX_VERTICES = 32


@njit(cache=True)
def clip_halfplane(px, py, n, a, b, c, axis, value, qx, qy):
    """Sutherland-Hodgman step: the part of polygon ``(px, py)[:n]`` where
    ``a x + b y + c >= 0``, written to ``(qx, qy)``.

    ``axis`` 0 (1): the boundary is the line ``x = value`` (``y = value``), and a cut vertex
    is put on it exactly; -1: any line. Returns the new vertex count.
    """
    m = 0
    if n == 0:
        return 0
    sx, sy = px[n - 1], py[n - 1]
    fs = a * sx + b * sy + c
    for k in range(n):
        ex, ey = px[k], py[k]
        fe = a * ex + b * ey + c
        if (fe >= 0.0) != (fs >= 0.0):
            # the edge crosses the line: its crossing point, interpolated from the inside end
            u = fs / (fs - fe)
            x = sx + u * (ex - sx)
            y = sy + u * (ey - sy)
            if axis == 0:
                x = value
            elif axis == 1:
                y = value
            qx[m], qy[m] = x, y
            m += 1
        if fe >= 0.0:
            qx[m], qy[m] = ex, ey
            m += 1
        sx, sy, fs = ex, ey, fe
    return m


@njit(cache=True)
def polygon_area(px, py, n):
    """|shoelace area| of polygon ``(px, py)[:n]`` (any winding)."""
    s = 0.0
    for k in range(n):
        k1 = k + 1 if k + 1 < n else 0
        s += px[k] * py[k1] - px[k1] * py[k]
    return abs(0.5 * s)


@njit(cache=True)
def clip_to_pixel(xy, t, i, j, px, py, qx, qy):
    """Triangle ``t`` of ``xy`` (m, 3, 2) clipped to pixel (i, j), in pixel coordinates
    (the corner at 0): the polygon in ``(px, py)``, its vertex count returned; ``qx, qy``:
    scratch (all (MAX_VERTICES,) float64)."""
    for c in range(3):
        px[c] = xy[t, c, 0] - j
        py[c] = xy[t, c, 1] - i
    n = clip_halfplane(px, py, 3, 1.0, 0.0, 0.0, 0, 0.0, qx, qy)         # x >= 0
    n = clip_halfplane(qx, qy, n, -1.0, 0.0, 1.0, 0, 1.0, px, py)        # x <= 1
    n = clip_halfplane(px, py, n, 0.0, 1.0, 0.0, 1, 0.0, qx, qy)         # y >= 0
    n = clip_halfplane(qx, qy, n, 0.0, -1.0, 1.0, 1, 1.0, px, py)        # y <= 1
    return n


@njit(cache=True)
def clip_by_triangle(px, py, n, xy, t, i, j, qx, qy):
    """Polygon ``(px, py)[:n]`` (pixel (i, j)'s coordinates) cut by the three edges of
    triangle ``t`` of ``xy``; the result back in ``(px, py)``, its vertex count returned.
    A degenerate triangle (no inside) leaves nothing."""
    x0, y0 = xy[t, 0, 0] - j, xy[t, 0, 1] - i
    x1, y1 = xy[t, 1, 0] - j, xy[t, 1, 1] - i
    x2, y2 = xy[t, 2, 0] - j, xy[t, 2, 1] - i
    area2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if not area2 != 0.0:
        return 0
    sg = 1.0 if area2 > 0.0 else -1.0
    for e in range(3):
        ax, ay, bx, by = ((x0, y0, x1, y1) if e == 0 else
                          (x1, y1, x2, y2) if e == 1 else (x2, y2, x0, y0))
        # inside: to the left of a -> b for a positive (raster) winding, mirrored otherwise
        a = -sg * (by - ay)
        b = sg * (bx - ax)
        c = -(a * ax + b * ay)
        m = clip_halfplane(px, py, n, a, b, c, -1, 0.0, qx, qy)
        for k in range(m):
            px[k], py[k] = qx[k], qy[k]
        n = m
    return n


@njit(cache=True)
def _inside_closed(x0, y0, x1, y1, x2, y2, x, y):
    """(x, y) inside or on the triangle (either winding)."""
    d0 = (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0)
    d1 = (x2 - x1) * (y - y1) - (y2 - y1) * (x - x1)
    d2 = (x0 - x2) * (y - y2) - (y0 - y2) * (x - x2)
    return (d0 >= 0.0 and d1 >= 0.0 and d2 >= 0.0) or (d0 <= 0.0 and d1 <= 0.0 and d2 <= 0.0)


@njit(cache=True)
def pixel_area(xy, t, i, j, px, py, qx, qy):
    """Area of triangle ``t`` inside pixel (i, j), in [0, 1]; a pixel wholly inside the
    triangle is exactly 1 (its four corners are inside: a convex set holds the square).
    The clipped polygon is left in ``(px, py)``; returns (area, vertex count)."""
    x0, y0 = xy[t, 0, 0] - j, xy[t, 0, 1] - i
    x1, y1 = xy[t, 1, 0] - j, xy[t, 1, 1] - i
    x2, y2 = xy[t, 2, 0] - j, xy[t, 2, 1] - i
    if (_inside_closed(x0, y0, x1, y1, x2, y2, 0.0, 0.0)
            and _inside_closed(x0, y0, x1, y1, x2, y2, 1.0, 0.0)
            and _inside_closed(x0, y0, x1, y1, x2, y2, 0.0, 1.0)
            and _inside_closed(x0, y0, x1, y1, x2, y2, 1.0, 1.0)
            and (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0) != 0.0):
        px[0], py[0], px[1], py[1] = 0.0, 0.0, 1.0, 0.0
        px[2], py[2], px[3], py[3] = 1.0, 1.0, 0.0, 1.0
        return 1.0, 4
    n = clip_to_pixel(xy, t, i, j, px, py, qx, qy)
    return min(1.0, polygon_area(px, py, n)), n


@njit(cache=True, parallel=True)
def fragment_areas(pixel_start, frag_tri, xy, width, out):
    """``out[k]``: the area of fragment ``k``'s triangle (``frag_tri[k]`` of ``xy``) inside
    its pixel, for every pixel's list (``pixel_start`` (H*W + 1,), CSR)."""
    npix = pixel_start.shape[0] - 1
    for p in prange(npix):
        i = p // width
        j = p - i * width
        px = np.empty(MAX_VERTICES)
        py = np.empty(MAX_VERTICES)
        qx = np.empty(MAX_VERTICES)
        qy = np.empty(MAX_VERTICES)
        for k in range(pixel_start[p], pixel_start[p + 1]):
            out[k] = pixel_area(xy, frag_tri[k], i, j, px, py, qx, qy)[0]


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
