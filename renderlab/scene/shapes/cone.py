"""The ``cone`` primitive: apex (0, 1, 0), base circle radius 1 at y = -1, optional base cap.

Side triangles (apex, rim j, rim j+1) are one polygon each (no degenerate apex quads); the
cap is one polygon fan-triangulated from its first rim vertex. Counts: ``segments + 1``
vertices; ``segments`` side faces plus ``segments - 2`` cap faces; ``segments + 1``
polygons with the cap, ``segments`` without.
"""

from __future__ import annotations

import numpy as np

from renderlab.scene.shapes._mesh import fan
from renderlab.scene.shapes.cylinder import ring

__all__ = ["cone"]


def cone(segments: int = 32, cap: bool = True):
    """The canonical cone.

    Parameters
    ----------
    segments : int
        Sides of the base polygon, >= 3.
    cap : bool
        Close the base with a cap polygon.

    Returns
    -------
    vertices : (segments + 1, 3) float64
        Apex first, then the base rim counter-clockwise about +y.
    faces : (2 * segments - 2, 3) or (segments, 3) int64
        Counter-clockwise seen from outside: side, then cap.
    face_polygon : int64, one per face
        Side triangle ``j`` is polygon ``j``; the cap is polygon ``segments``.
    """
    if segments < 3:
        raise ValueError("cone needs segments >= 3")
    s = int(segments)
    vertices = np.concatenate([[[0.0, 1.0, 0.0]], ring(s, -1.0)])
    rim = 1 + np.arange(s)
    faces = np.stack([np.zeros(s, np.int64), rim, np.roll(rim, -1)], axis=1)
    polygon = np.arange(s)
    if cap:
        base = fan(rim[::-1])               # ccw seen from below
        faces = np.concatenate([faces, base])
        polygon = np.concatenate([polygon, np.full(len(base), s)])
    return vertices, faces, polygon.astype(np.int64)
