"""The ``cube`` primitive: [-1, 1]^3 (as Mitsuba's), 8 vertices, 6 square polygons."""

from __future__ import annotations

import numpy as np

from renderlab.scene.shapes._mesh import quads_to_triangles

__all__ = ["cube"]

# Corner k has coordinates (bit0, bit1, bit2) of k mapped 0 -> -1, 1 -> +1.
_CORNERS = np.array([[(k >> a & 1) * 2.0 - 1.0 for a in range(3)] for k in range(8)])
# Each square counter-clockwise seen from outside: -x, +x, -y, +y, -z, +z.
_QUADS = np.array([[0, 4, 6, 2], [1, 3, 7, 5],
                   [0, 1, 5, 4], [2, 6, 7, 3],
                   [0, 2, 3, 1], [4, 5, 7, 6]], dtype=np.int64)


def cube():
    """The canonical cube.

    Returns
    -------
    vertices : (8, 3) float64
        The corners of [-1, 1]^3, shared by the faces that meet there.
    faces : (12, 3) int64
        Counter-clockwise seen from outside.
    face_polygon : (12,) int64
        Face pair ``2k, 2k+1`` is square ``k`` (order -x, +x, -y, +y, -z, +z).
    """
    faces, polygon = quads_to_triangles(_QUADS)
    return _CORNERS.copy(), faces, polygon
