"""Small helpers shared by the primitive builders (index grids, fans, quads)."""

from __future__ import annotations

import numpy as np

__all__ = ["quads_to_triangles", "grid_quads", "fan"]


def quads_to_triangles(quads: np.ndarray, first_polygon: int = 0):
    """Split quads (a, b, c, d) into triangles (a, b, c), (a, c, d), one polygon per quad.

    Parameters
    ----------
    quads : (q, 4) int
        Counter-clockwise vertex indices.
    first_polygon : int
        Polygon id of the first quad.

    Returns
    -------
    faces : (2q, 3) int64
    face_polygon : (2q,) int64
        Both triangles of quad ``k`` carry ``first_polygon + k``.
    """
    quads = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    faces = np.empty((2 * len(quads), 3), dtype=np.int64)
    faces[0::2] = quads[:, [0, 1, 2]]
    faces[1::2] = quads[:, [0, 2, 3]]
    polygon = np.repeat(np.arange(len(quads), dtype=np.int64) + first_polygon, 2)
    return faces, polygon


def grid_quads(row_index: np.ndarray, wrap_columns: bool) -> np.ndarray:
    """Quads of a (rows, cols) grid of vertex indices.

    Quad (i, j) is ``(g[i, j], g[i+1, j], g[i+1, j+1], g[i, j+1])``: counter-clockwise when
    rows run down the profile's outside and columns run counter-clockwise about +y.

    Parameters
    ----------
    row_index : (rows, cols) int
        Vertex index of each grid point.
    wrap_columns : bool
        Also join the last column to the first.

    Returns
    -------
    (q, 4) int64
    """
    g = np.asarray(row_index, dtype=np.int64)
    if wrap_columns:
        g = np.concatenate([g, g[:, :1]], axis=1)
    a = g[:-1, :-1]
    b = g[1:, :-1]
    c = g[1:, 1:]
    d = g[:-1, 1:]
    return np.stack([a, b, c, d], axis=-1).reshape(-1, 4)


def fan(ring: np.ndarray) -> np.ndarray:
    """Fan-triangulate one convex polygon from its first vertex.

    Parameters
    ----------
    ring : (k,) int
        Vertex indices in counter-clockwise order, k >= 3.

    Returns
    -------
    (k - 2, 3) int64
        Triangles ``(ring[0], ring[t], ring[t + 1])`` for t = 1 .. k-2.
    """
    ring = np.asarray(ring, dtype=np.int64)
    t = np.arange(1, len(ring) - 1)
    return np.stack([np.full(len(t), ring[0]), ring[t], ring[t + 1]], axis=1)

