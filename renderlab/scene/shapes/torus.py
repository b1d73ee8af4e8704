"""The ``torus`` primitive: tube of radius ``minor`` about a circle of radius ``major`` in the
xz-plane, centred at the origin, axis +y. Quads, one polygon each, no seam duplicates.

Counts: ``segments * rings`` vertices and polygons, ``2 * segments * rings`` faces.
"""

from __future__ import annotations

import numpy as np

from renderlab.scene.shapes._mesh import grid_quads, quads_to_triangles

__all__ = ["torus"]


def torus(major: float = 1.0, minor: float = 0.25, segments: int = 32, rings: int = 16):
    """The canonical torus.

    Parameters
    ----------
    major : float
        Radius of the centre circle of the tube.
    minor : float
        Radius of the tube (``minor >= major`` self-intersects; allowed, as a spindle torus).
    segments : int
        Divisions around the major circle (about +y), >= 3.
    rings : int
        Divisions around the tube, >= 3.

    Returns
    -------
    vertices : (rings * segments, 3) float64
        Row ``k`` (tube angle ``theta_k = 2 pi k / rings``, starting at the outer equator
        and going down) holds ``segments`` vertices counter-clockwise about +y.
    faces : (2 * rings * segments, 3) int64
        Counter-clockwise seen from outside the tube.
    face_polygon : (2 * rings * segments,) int64
    """
    if segments < 3 or rings < 3:
        raise ValueError("torus needs segments >= 3 and rings >= 3")
    theta = 2.0 * np.pi * np.arange(rings) / rings
    phi = 2.0 * np.pi * np.arange(segments) / segments
    rho = (major + minor * np.cos(theta))[:, None]
    y = np.broadcast_to((-minor * np.sin(theta))[:, None], (rings, segments))
    vertices = np.stack([rho * np.cos(phi), y, -rho * np.sin(phi)], axis=-1).reshape(-1, 3)
    grid = np.arange(rings * segments).reshape(rings, segments)
    grid = np.concatenate([grid, grid[:1]], axis=0)               # close the tube
    faces, polygon = quads_to_triangles(grid_quads(grid, wrap_columns=True))
    return vertices, faces, polygon
