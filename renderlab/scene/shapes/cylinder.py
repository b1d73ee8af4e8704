"""The ``cylinder`` primitive: radius 1 about +y, y in [-1, 1], optional end caps.

The side is ``segments`` quads (one polygon each); each cap is one polygon, fan-triangulated
from its first rim vertex (``segments - 2`` triangles, no centre vertex). Rim vertices are
shared by side and cap. Counts: ``2 * segments`` vertices; ``2 * segments`` side faces plus
``2 * (segments - 2)`` cap faces; ``segments + 2`` polygons with caps, ``segments`` without.
"""

from __future__ import annotations

import numpy as np

from renderlab.scene.shapes._mesh import fan, grid_quads, quads_to_triangles

__all__ = ["cylinder", "ring"]


def ring(segments: int, y: float) -> np.ndarray:
    """(segments, 3) float64: unit circle at height ``y``, counter-clockwise about +y."""
    phi = 2.0 * np.pi * np.arange(segments) / segments
    return np.stack([np.cos(phi), np.full(segments, float(y)), -np.sin(phi)], axis=1)


def cylinder(segments: int = 32, caps: bool = True):
    """The canonical cylinder.

    Parameters
    ----------
    segments : int
        Sides of the polygonal cross-section, >= 3.
    caps : bool
        Close both ends with a cap polygon.

    Returns
    -------
    vertices : (2 * segments, 3) float64
        Top rim (y = +1) then bottom rim (y = -1).
    faces : (4 * segments - 4, 3) or (2 * segments, 3) int64
        Counter-clockwise seen from outside: side, then top cap, then bottom cap.
    face_polygon : int64, one per face
        Side quad ``j`` is polygon ``j``; top cap ``segments``, bottom cap ``segments + 1``.
    """
    if segments < 3:
        raise ValueError("cylinder needs segments >= 3")
    s = int(segments)
    vertices = np.concatenate([ring(s, 1.0), ring(s, -1.0)])
    grid = np.arange(2 * s).reshape(2, s)
    faces, polygon = quads_to_triangles(grid_quads(grid, wrap_columns=True))
    if caps:
        top = fan(grid[0])                  # ccw about +y: seen from above
        bottom = fan(grid[1][::-1])         # reversed: ccw seen from below
        faces = np.concatenate([faces, top, bottom])
        polygon = np.concatenate([polygon, np.full(len(top), s), np.full(len(bottom), s + 1)])
    return vertices, faces, polygon.astype(np.int64)
