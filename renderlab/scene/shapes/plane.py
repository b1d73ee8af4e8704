"""The ``plane`` primitive: a rectangle in the xz-plane facing +y, one polygon."""

from __future__ import annotations

import numpy as np

from renderlab.scene.shapes._mesh import quads_to_triangles

__all__ = ["plane"]


def plane(size=(2.0, 2.0)):
    """The canonical plane, spanning +-size/2.

    Parameters
    ----------
    size : (float, float)
        Extent along x and along z.

    Returns
    -------
    vertices : (4, 3) float64
        ``(+-sx/2, 0, +-sz/2)``.
    faces : (2, 3) int64
        Counter-clockwise seen from +y (normal +y).
    face_polygon : (2,) int64
        Both 0: the rectangle is one polygon.
    """
    hx, hz = 0.5 * float(size[0]), 0.5 * float(size[1])
    vertices = np.array([[-hx, 0.0, -hz], [-hx, 0.0, hz], [hx, 0.0, hz], [hx, 0.0, -hz]])
    faces, polygon = quads_to_triangles(np.array([[0, 1, 2, 3]]))
    return vertices, faces, polygon
