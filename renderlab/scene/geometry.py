"""Triangle meshes in world space: what the geometry stage hands to every later stage."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Geometry"]


@dataclass(frozen=True)
class Geometry:
    """All objects of a scene merged into one indexed triangle mesh, in world space; its
    arrays are read-only.

    Vertices of smooth objects are shared between faces and carry the smoothed vertex
    normal; vertices of faceted objects (``smooth: false``) are split per source polygon
    and carry its face normal, so interpolating vertex normals is right for both.

    Attributes
    ----------
    vertices : (nv, 3) float64
        World-space positions.
    normals : (nv, 3) float64
        Unit shading normals per vertex.
    faces : (nf, 3) int32
        Vertex indices, counter-clockwise seen from the front.
    face_normals : (nf, 3) float64
        Unit geometric normals (right-hand rule on ``faces``); zero for degenerate faces.
    face_object : (nf,) int32
        Index into ``object_names`` (and into ``Scene.objects``).
    face_material : (nf,) int32
        Index into ``material_names``.
    face_polygon : (nf,) int32
        Global index of the source polygon (a fan-triangulated polygon or a primitive's quad
        shares one); flat shading lights each polygon once.
    polygon_centroids : (npoly, 3) float64
        Area-weighted centroid of each source polygon.
    polygon_normals : (npoly, 3) float64
        Unit normal of each source polygon.
    object_names : tuple of str
        One per scene object (``name`` or ``"object<i>"``).
    object_closed : (nobj,) bool
        True where the object's mesh is closed (watertight, consistently wound).
    object_smooth : (nobj,) bool
        The object's ``smooth`` flag.
    material_names : tuple of str
    degenerate_faces : int
        Zero-area faces dropped while building (reported in the run record).
    object_bounds : (nobj, 2, 3) float64 or None
        Lower and upper corner of each object's bounding box (lower > upper for an object
        with no vertices); None when not computed (hand-built geometry).
    vertex_normals : bool
        False when the build skipped smooth objects' vertex normals (no shading method of
        the scene reads them: ``plan.py``); their ``normals`` are then zeros.
    """

    vertices: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    face_normals: np.ndarray
    face_object: np.ndarray
    face_material: np.ndarray
    face_polygon: np.ndarray
    polygon_centroids: np.ndarray
    polygon_normals: np.ndarray
    object_names: tuple
    object_closed: np.ndarray
    object_smooth: np.ndarray
    material_names: tuple
    degenerate_faces: int = 0
    object_bounds: np.ndarray | None = None
    vertex_normals: bool = True

    def __post_init__(self):
        # Read-only, whatever built it: a single object's arrays are the geometry cache's
        # own (shared by later renders), and numba compiles a kernel once per argument
        # type, read-only being one; one type for every path means the warm-up's kernels
        # serve every scene (else a cached 1M-face sphere paid a compile on first use).
        # Views, so that the arrays a caller passed stay writable for the caller.
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                view = value.view()
                view.flags.writeable = False
                object.__setattr__(self, name, view)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    def object_faces(self, index: int) -> np.ndarray:
        """(k,) int: indices of the faces of object ``index``."""
        return np.flatnonzero(self.face_object == index)
