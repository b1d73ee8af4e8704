"""Does a triangle mesh read as a curved surface? The default scene's smooth-or-flat rule.

A tessellated curved surface (a sphere, a torus, the Utah teapot) bends a little at almost
every edge; a faceted shape (a box, a house, an icosahedron, a cylinder with its caps)
bends sharply where it bends at all. So the rule looks at the distribution of the
dihedral angles, the angle between the normals of the two triangles that share an edge:

- edges where the two triangles are coplanar (below :data:`COPLANAR_DEG`: a flat face cut
  into triangles) say nothing and are left out;
- the mesh is curved when at least :data:`SMOOTH_FRACTION` of the remaining, bending
  edges bend less than :data:`GENTLE_DEG` degrees, and at least :data:`MIN_BENDS` edges
  bend (a folded sheet is not a curved surface).

A few creases (where a teapot's bottom meets its side, its lid's rim, the tip of its
spout) do not change the verdict. No triangle count enters: an icosphere of 80 triangles
bending 20 degrees at each edge is curved, a box cut into thousands of triangles is not.
Vertices are welded first (an STL's triangles share none); triangles of zero area (at a
tessellated pole) and repeated triangles are dropped, and only edges shared by exactly
two triangles count (a boundary edge or a non-manifold one has no single dihedral angle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from renderlab.tolerances import TOL

__all__ = ["Curvature", "curvature", "GENTLE_DEG", "SMOOTH_FRACTION", "MIN_BENDS",
           "COPLANAR_DEG"]

#: An edge bends gently below this angle between its triangles' normals (degrees): a
#: circle cut into 12 or more segments.
GENTLE_DEG = 30.0
#: Smooth normals when at least this fraction of the bending edges bend gently.
SMOOTH_FRACTION = 0.75
#: Fewer bending edges than this are not a curved surface (a sheet folded a few times).
MIN_BENDS = 12
#: Triangles closer to coplanar than this (degrees) do not bend: one flat face. Far below
#: a fine tessellation's bends (an icosphere of 330k triangles bends 0.34 deg at each
#: edge), far above the float32 rounding of a file's flat face (~0.003 deg for triangles
#: 1/1000 of a size-1 mesh).
COPLANAR_DEG = 0.05


@dataclass(frozen=True)
class Curvature:
    """The verdict of :func:`curvature` and the numbers behind it."""

    #: True: smooth vertex normals (and Phong shading) suit the mesh.
    smooth: bool
    #: Edges shared by exactly two triangles.
    edges: int
    #: Of them, those whose triangles are not coplanar.
    bending: int
    #: Of those, the ones bending less than :data:`GENTLE_DEG`.
    gentle: int
    #: The median bend of the bending edges (degrees; 0 when none bends).
    median_deg: float

    @property
    def reason(self) -> str:
        """The numbers behind the verdict, in one clause."""
        if self.bending < MIN_BENDS:
            return (f"only {self.bending:,} of {self.edges:,} edges bend (between triangles "
                    f"not coplanar); a curved surface needs {MIN_BENDS}")
        share = math.floor(100.0 * self.gentle / self.bending)     # 74.6% is not 75%
        return (f"{share}% of the {self.bending:,} bending edges (of {self.edges:,}) bend "
                f"less than {GENTLE_DEG:g} deg (median "
                f"{self.median_deg:.0f} deg; smooth needs {SMOOTH_FRACTION:.0%})")


def curvature(vertices, faces) -> Curvature:
    """Judge whether a mesh reads as a curved surface (see the module docstring).

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Returns
    -------
    Curvature
    """
    bends = dihedral_angles(vertices, faces)
    bending = bends[bends >= COPLANAR_DEG]
    gentle = int((bending < GENTLE_DEG).sum())
    smooth = len(bending) >= MIN_BENDS and gentle >= SMOOTH_FRACTION * len(bending)
    median = float(np.median(bending)) if len(bending) else 0.0
    return Curvature(bool(smooth), len(bends), len(bending), gentle, median)


def dihedral_angles(vertices, faces) -> np.ndarray:
    """(e,) float64: the angle in degrees between the normals of the two triangles at each
    edge shared by exactly two triangles, after welding coincident vertices (those in one
    cell of a 2^20 grid over the bounding box: closer than ~1e-6 of its size) and dropping
    triangles of zero area and repeated ones."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    if not len(f):
        return np.zeros(0)
    low = v.min(axis=0)
    size = float((v.max(axis=0) - low).max()) or 1.0
    # one int64 key per grid cell (20 bits an axis): a 1-d unique, far faster than rows
    cell = np.minimum(((v - low) * ((_CELLS - 1) / size)).round().astype(np.int64),
                      _CELLS - 1)
    _, first, merged = np.unique((cell[:, 0] << 40) | (cell[:, 1] << 20) | cell[:, 2],
                                 return_index=True, return_inverse=True)
    f, v = merged.reshape(-1)[f], v[first]
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1)
    keep = length > TOL.degenerate_area * size * size
    f, n = f[keep], n[keep] / length[keep, None]
    corners = np.sort(f, axis=1)
    order = np.lexsort(corners.T[::-1])
    repeat = np.zeros(len(f), bool)
    repeat[order[1:]] = (np.diff(corners[order], axis=0) == 0).all(axis=1)
    f, n = f[~repeat], n[~repeat]
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(f)), 3)
    key = edges[:, 0] * (len(v) + 1) + edges[:, 1]
    order = np.argsort(key)
    key, owner = key[order], owner[order]
    bounds = np.flatnonzero(np.r_[True, key[1:] != key[:-1], True])
    start, count = bounds[:-1], np.diff(bounds)
    two = start[count == 2]
    cos = (n[owner[two]] * n[owner[two + 1]]).sum(axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


#: Grid cells per axis for welding (20 bits each, three in one int64 key).
_CELLS = 1 << 20
