"""The clipping of :mod:`renderlab.raster.pixel_area` as a student reads it: plain Python,
one polygon at a time (slow; tested equal to the kernel).

Sutherland-Hodgman: walk the polygon's edges S -> E against one boundary; keep E when it is
inside, and where the edge crosses the boundary keep the crossing point. After the four
sides of the pixel square what remains is the triangle's part inside the pixel; its area
is the shoelace formula ``|sum x_k y_{k+1} - x_{k+1} y_k| / 2``.
"""

from __future__ import annotations

__all__ = ["clip", "shoelace", "pixel_polygon", "pixel_coverage"]


def clip(polygon, inside):
    """The part of ``polygon`` (list of (x, y)) where ``inside(x, y) >= 0``.

    ``inside`` is an affine function, so the crossing on an edge is found by linear
    interpolation of its two values.
    """
    out = []
    for k, end in enumerate(polygon):
        start = polygon[k - 1]
        fs, fe = inside(*start), inside(*end)
        if (fs >= 0) != (fe >= 0):
            u = fs / (fs - fe)
            out.append((start[0] + u * (end[0] - start[0]), start[1] + u * (end[1] - start[1])))
        if fe >= 0:
            out.append(end)
    return out


def shoelace(polygon) -> float:
    """Area of a simple polygon (either winding)."""
    n = len(polygon)
    return abs(sum(polygon[k][0] * polygon[(k + 1) % n][1]
                   - polygon[(k + 1) % n][0] * polygon[k][1] for k in range(n))) / 2


def pixel_polygon(triangle, i, j):
    """``triangle`` ((3, 2) raster corners) cut to the square of pixel (i, j): columns
    ``j..j+1``, rows ``i..i+1``."""
    poly = [(float(x), float(y)) for x, y in triangle]
    for inside in (lambda x, y: x - j, lambda x, y: j + 1 - x,
                   lambda x, y: y - i, lambda x, y: i + 1 - y):
        poly = clip(poly, inside)
    return poly


def pixel_coverage(triangle, i, j) -> float:
    """The fraction of pixel (i, j) that ``triangle`` covers: its clipped area."""
    return shoelace(pixel_polygon(triangle, i, j))
