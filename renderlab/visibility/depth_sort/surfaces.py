"""The surfaces the readable depth sort (:mod:`.reference`) orders: triangles in screen
space with their depth extent and plane, the two side tests the chapter's tests 3 to 5
need (against a plane, against an edge's line) and the cut that splits one in two.
"""

from __future__ import annotations

import numpy as np

from renderlab.raster.setup import canonical_area2, triangle_sample_box
from renderlab.raster.triangles import TriangleList
from renderlab.tolerances import TOL

__all__ = ["Surface", "cut", "as_triangle_list"]


class Surface:
    """A triangle of the list: ``v`` (3, 8) float64, per corner x, y, NDC z, 1/w, view
    depth and barycentrics in its face; its depth extent, depth gradient and ``box``, the
    pixel rows and columns (i0, i1, j0, j1) its samples may lie in. ``rows`` lists every
    surface made (``row`` is the index there)."""

    def __init__(self, v, face, src, screen, rows):
        self.v, self.face, self.src, self.row = v, int(face), int(src), len(rows)
        self.moved = self.tied = False
        rows.append(self)
        (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = v[:, :3].tolist()
        self.zmin, self.zmax = min(z0, min(z1, z2)), max(z0, max(z1, z2))
        area = canonical_area2(x0, y0, x1, y1, x2, y2)
        self.gx = ((z1 - z0) * (y2 - y0) - (z2 - z0) * (y1 - y0)) / area if area else 0.0
        self.gy = ((x1 - x0) * (z2 - z0) - (x2 - x0) * (z1 - z0)) / area if area else 0.0
        self.box = triangle_sample_box(x0, y0, x1, y1, x2, y2, *screen)
        self.on_screen = self.box[0] <= self.box[1] and self.box[2] <= self.box[3]

    def behind(self, s):
        """How far each corner of ``s`` lies behind this surface's plane (in z), and the
        tolerances: two lists of 3."""
        out = []
        for x, y, z in s.v[:, :3].tolist():
            a, b, z0 = self.gx * (x - self.v[0, 0]), self.gy * (y - self.v[0, 1]), self.v[0, 2]
            out.append((z - (z0 + a + b),
                        TOL.plane_side * (1.0 + abs(z0) + abs(a) + abs(b) + abs(z))))
        return tuple(zip(*out))

    def edge_line(self, e, s):
        """Each corner of ``s`` against the line of edge ``e`` in the view plane, and the
        tolerances (as :meth:`behind`)."""
        (ax, ay), (bx, by) = self.v[e, :2].tolist(), self.v[(e + 1) % 3, :2].tolist()
        dx, dy = bx - ax, by - ay
        return ([dx * (y - ay) - dy * (x - ax) for x, y in s.v[:, :2].tolist()],
                [TOL.split_line * (abs(dx) + abs(dy))] * 3)


def cut(s, values, screen, rows):
    """The pieces of ``s`` on either side of where ``values`` (at its corners) is 0."""
    d, eps = values
    sign = [1 if v > e else -1 if v < -e else 0 for v, e in zip(d, eps)]
    if 1 not in sign or -1 not in sign:
        return []
    sides = ([], [])
    for i, j in ((0, 1), (1, 2), (2, 0)):
        for side, keep in zip(sides, (sign[i] >= 0, sign[i] <= 0)):
            if keep:
                side.append(s.v[i])
        if sign[i] * sign[j] < 0:                     # the edge crosses: its zero point
            t, va, vb = d[i] / (d[i] - d[j]), s.v[i], s.v[j]
            p = np.empty(8)
            p[:4] = va[:4] + t * (vb[:4] - va[:4])    # screen-affine: x, y, z, 1/w
            p[4:] = va[4:] + t * vb[3] / p[3] * (vb[4:] - va[4:])  # perspective-correct
            sides[0].append(p)
            sides[1].append(p)
    return [Surface(np.array([c[0], c[k], c[k + 1]]), s.face, s.src, screen, rows)
            for c in sides for k in range(1, len(c) - 1)]


def as_triangle_list(surfaces, tris):
    """``surfaces`` as a TriangleList (for the raster core and the fragments)."""
    v = np.array([s.v for s in surfaces]).reshape(-1, 3, 8)
    return TriangleList(face=np.array([s.face for s in surfaces], np.int32).reshape(-1),
                        xy=v[:, :, :2].copy(), z=v[:, :, 2].copy(), invw=v[:, :, 3].copy(),
                        depth=v[:, :, 4].copy(), bary=v[:, :, 5:].copy(), width=tris.width,
                        height=tris.height, offsets=tris.offsets, stats=tris.stats)
