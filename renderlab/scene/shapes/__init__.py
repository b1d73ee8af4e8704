"""Object-space triangle meshes of the scene's shapes: one module per primitive, one registry.

Every builder produces the shape's canonical form (``docs/scene-format.md``):
``(vertices (n, 3) float64, faces (m, 3) int64, face_polygon (m,) int64)``, faces
counter-clockwise seen from outside (outward normals by the right-hand rule), and
``face_polygon`` numbering the source polygons ``0 .. npoly - 1`` locally (a primitive's
quad, a cap, a written-out polygon: its triangles share one id).

A builder may hand over its mesh already merged, as the geometry stage's vertex merge would
leave it, with a :class:`Weld` saying how to check that from the object's transform (the UV
sphere: its seam merged); the stage then skips the merge and the closedness check, and
falls back to ``Weld.canonical()`` where the check fails.

``SHAPE_BUILDERS`` maps each ``shape.type`` of the schema to a function
``(shape_model, ShapeContext) -> ShapeMesh``; :func:`build_shape` dispatches.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple, Optional

import numpy as np

from renderlab.scene.shapes.cone import cone
from renderlab.scene.shapes.cube import cube
from renderlab.scene.shapes.cylinder import cylinder
from renderlab.scene.shapes.icosphere import icosphere
from renderlab.scene.shapes.meshfile import load_mesh
from renderlab.scene.shapes.plane import plane
from renderlab.scene.shapes.polygons import polygon_problems, polygons
from renderlab.scene.shapes.torus import torus
from renderlab.scene.shapes.uv_sphere import uv_sphere, uv_sphere_separation, uv_sphere_welded

__all__ = ["ShapeMesh", "Weld", "ShapeContext", "SHAPE_BUILDERS", "build_shape", "icosphere",
           "uv_sphere", "cube", "plane", "cylinder", "cone", "torus", "polygons",
           "polygon_problems", "load_mesh"]


class ShapeMesh(NamedTuple):
    """One shape in object space.

    Attributes
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64 or int32
        Counter-clockwise seen from outside.
    face_polygon : (m,) int64 or int32
        Local source-polygon id of each face, ``0 .. npoly - 1``.
    weld : Weld or None
        Set when the mesh is already merged (the vertices and faces are what the geometry
        stage's merge would leave of the canonical form): see :class:`Weld`.
    """

    vertices: np.ndarray
    faces: np.ndarray
    face_polygon: np.ndarray
    weld: Optional["Weld"] = None


@dataclass(frozen=True)
class Weld:
    """A builder's claim that its mesh is already merged (``ShapeMesh.weld``).

    The claim: merging the canonical form's vertices (``scene/normals.py:
    merge_vertices``) joins each seam vertex to its partner and nothing else, which leaves
    exactly ``ShapeMesh.vertices`` and ``faces``. Whether that holds in world space depends
    on the transform; ``build.py`` checks it from these numbers and falls back to
    ``canonical()`` where it cannot show it. A builder that sets ``weld`` hands over
    arrays of its own making, held by nothing else: the stage transforms the vertices in
    place.

    Attributes
    ----------
    separation : float
        A lower bound on the distance between two of the mesh's vertices (object space).
    extent : float
        A bound on the magnitude of every object-space coordinate.
    seam_vertices : (k, 3) float64
        The canonical form's vertices that merging removes.
    seam_partner : (k,) int64
        The mesh vertex each of them merges into.
    closed : bool
        The merged faces are closed and consistently oriented (``normals.is_closed``), and
        every vertex is a corner of some face. False claims nothing.
    canonical : callable
        ``() -> ShapeMesh``: the shape's canonical (unmerged) form.
    """

    separation: float
    extent: float
    seam_vertices: np.ndarray
    seam_partner: np.ndarray
    closed: bool
    canonical: Callable[[], "ShapeMesh"]


def _uv_sphere(shape, ctx: "ShapeContext") -> ShapeMesh:
    """The UV sphere with its seam merged (:func:`uv_sphere_welded`), closed."""
    v, f, p, seam, partner = uv_sphere_welded(shape.stacks, shape.slices)
    weld = Weld(separation=uv_sphere_separation(shape.stacks, shape.slices), extent=1.0,
                seam_vertices=seam, seam_partner=partner, closed=True,
                canonical=lambda: ShapeMesh(*uv_sphere(shape.stacks, shape.slices)))
    return ShapeMesh(v, f, p, weld)


@dataclass
class ShapeContext:
    """What a builder may need beyond its shape model.

    Attributes
    ----------
    base_dir : Path or None
        Folder mesh paths are relative to (the scene file's); None: the current directory.
    where : str
        The object's field path, ``"objects[3]"``, for messages.
    warnings : list of str
        Builders append one line per problem that does not stop the build.
    """

    base_dir: Optional[Path] = None
    where: str = "objects[?]"
    warnings: list = field(default_factory=list)


def _list_ids(ids, limit=5):
    shown = ", ".join(f"faces[{i}]" for i in ids[:limit])
    return shown + (f" and {len(ids) - limit} more" if len(ids) > limit else "")


def _polygons(shape, ctx: ShapeContext) -> ShapeMesh:
    mesh = ShapeMesh(*polygons(shape.vertices, shape.faces))
    nonplanar, nonconvex = polygon_problems(shape.vertices, shape.faces)
    for mask, what in ((nonplanar, "not planar"), (nonconvex, "not convex")):
        ids = np.flatnonzero(mask).tolist()
        if ids:
            ctx.warnings.append(
                f"{ctx.where}.shape: {_list_ids(ids)} {'is' if len(ids) == 1 else 'are'} "
                f"{what}; fan-triangulated from the first vertex anyway, which may not match "
                f"the intended polygon: split {'it' if len(ids) == 1 else 'each'} into convex "
                f"planar polygons")
    return mesh


def _torus(shape, ctx: ShapeContext) -> ShapeMesh:
    if shape.minor >= shape.major:
        ctx.warnings.append(f"{ctx.where}.shape: torus minor ({shape.minor}) >= major "
                            f"({shape.major}): the tube passes through the axis and the "
                            f"surface intersects itself")
    return ShapeMesh(*torus(shape.major, shape.minor, shape.segments, shape.rings))


#: shape.type -> builder(shape_model, ctx) -> ShapeMesh
SHAPE_BUILDERS: dict[str, Callable[..., ShapeMesh]] = {
    "sphere": lambda s, ctx: ShapeMesh(*icosphere(s.subdivisions)),
    "uv_sphere": _uv_sphere,
    "cube": lambda s, ctx: ShapeMesh(*cube()),
    "plane": lambda s, ctx: ShapeMesh(*plane(s.size)),
    "cylinder": lambda s, ctx: ShapeMesh(*cylinder(s.segments, s.caps)),
    "cone": lambda s, ctx: ShapeMesh(*cone(s.segments, s.cap)),
    "torus": _torus,
    "polygons": _polygons,
    "mesh": lambda s, ctx: ShapeMesh(*load_mesh(s.path, ctx.base_dir,
                                                where=f"{ctx.where}.shape.path")),
}


def build_shape(shape, ctx: Optional[ShapeContext] = None) -> ShapeMesh:
    """Object-space mesh of one validated shape model (``SceneObject.shape``).

    Parameters
    ----------
    shape : pydantic shape model
        Any member of ``renderlab.config.schema.Shape``.
    ctx : ShapeContext, optional

    Returns
    -------
    ShapeMesh

    Raises
    ------
    RenderlabError
        From mesh files (missing, unreadable, empty).
    """
    ctx = ctx or ShapeContext()
    try:
        builder = SHAPE_BUILDERS[shape.type]
    except KeyError:
        raise ValueError(f"no builder for shape type {shape.type!r}") from None
    return builder(shape, ctx)
