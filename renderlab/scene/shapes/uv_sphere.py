"""The ``uv_sphere`` primitive: latitude-longitude unit sphere, one pole vertex each end.

``stacks`` bands from the +y pole to the -y pole, ``slices`` segments around +y. The poles
are single vertices with a fan of ``slices`` triangles each (no zero-area pole triangles);
the bands between are quads, one polygon of two triangles each. Like a texture-mapped UV
sphere the seam is kept: column ``slices`` (longitude 2 pi) repeats column 0 as separate
vertices, equal to round-off; the geometry stage merges coincident vertices before it
smooths normals or checks closedness, so the seam is smooth and the sphere closed.

Counts: ``2 + (stacks - 1) * (slices + 1)`` vertices, ``2 * slices * (stacks - 1)`` faces,
``slices * stacks`` polygons.
"""

from __future__ import annotations

import numpy as np

from renderlab.scene.shapes._mesh import grid_quads, quads_to_triangles

__all__ = ["uv_sphere"]


def uv_sphere(stacks: int = 16, slices: int = 32):
    """Unit UV sphere at the origin, poles on the y axis.

    Parameters
    ----------
    stacks : int
        Bands from pole to pole, >= 2.
    slices : int
        Segments around the y axis, >= 3.

    Returns
    -------
    vertices : (2 + (stacks-1)*(slices+1), 3) float64
        Vertex 0 is the +y pole, vertex 1 the -y pole, then rings from the top down,
        each ring ``slices + 1`` vertices counter-clockwise about +y (the last repeats the
        first, at longitude 2 pi).
    faces : (2*slices*(stacks-1), 3) int64
        Counter-clockwise seen from outside.
    face_polygon : (2*slices*(stacks-1),) int64
        Pole triangles are one polygon each, band quads one polygon per two triangles.
    """
    if stacks < 2 or slices < 3:
        raise ValueError("uv_sphere needs stacks >= 2 and slices >= 3")
    theta = np.pi * np.arange(1, stacks) / stacks               # polar angle of each ring
    phi = 2.0 * np.pi * np.arange(slices + 1) / slices          # longitude, seam repeated
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), np.broadcast_to(ct, (stacks - 1, slices + 1)),
                     -st * np.sin(phi)], axis=-1).reshape(-1, 3)  # (x, y, -z) is ccw about +y
    vertices = np.concatenate([[[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]], ring])
    grid = 2 + np.arange((stacks - 1) * (slices + 1)).reshape(stacks - 1, slices + 1)
    j = np.arange(slices)
    top = np.stack([np.zeros(slices, np.int64), grid[0, j], grid[0, j + 1]], axis=1)
    bottom = np.stack([grid[-1, j], np.ones(slices, np.int64), grid[-1, j + 1]], axis=1)
    band_faces, band_polygon = quads_to_triangles(grid_quads(grid, wrap_columns=False),
                                                  first_polygon=slices)
    faces = np.concatenate([top, band_faces, bottom])
    polygon = np.concatenate([np.arange(slices), band_polygon,
                              slices * (stacks - 1) + np.arange(slices)]).astype(np.int64)
    return vertices, faces, polygon
