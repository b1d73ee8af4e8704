"""The geometry stage: a validated Scene to one world-space triangle mesh (``Geometry``).

Per object, in order:

1. build the shape's canonical object-space mesh (``renderlab.scene.shapes``);
2. transform to world space (``transform.py``), swapping two vertices of every face under
   a mirror so faces stay counter-clockwise seen from outside;
3. merge coincident vertices (``TOL.merge_vertices`` of the object's bounding-box
   diagonal): a UV sphere's seam, a mesh file's split vertices, an STL's unshared
   triangles all become one vertex. A builder may hand over its mesh already merged
   (``shapes.Weld``: the UV sphere); where the transform provably keeps its vertices
   further apart than the merge distance and its seam within it
   (``normals.merges_only_seam``), the merge is skipped, else the canonical form is merged;
4. drop zero-area faces (``TOL.degenerate_area``, including faces that merging collapsed)
   and count them; source polygons left without faces are dropped and the rest renumbered;
5. closedness: every merged edge shared by two oppositely oriented faces (a builder's
   merged mesh says so itself, where no face was dropped), and not inside out (signed
   volume not negative: ``normals.volume_surely_positive`` decides most without the
   volume's temporaries);
6. normals, from world-space positions: face normals by the right-hand rule (for an
   affine map this equals the inverse-transpose map of the object-space normals); polygon
   normals and area-weighted centroids; for a smooth object, the merged vertices carry
   angle- or area-weighted vertex normals (``normal_weighting``), and a face corner whose
   vertex normal points against its face (faces wound both ways sharing a vertex) gets its
   own vertex with the smooth normal of the faces on its side (warned); for a faceted object,
   vertices are split per source polygon and carry its normal.

Each object's build goes through ``geometry_cache.py``: an unchanged object (same config,
mesh file content and build code) is reused from this process's memory or from the disk
cache instead of being built again (``build_geometry_report(..., sources=)`` says which).

Objects are concatenated with vertex, face and polygon offsets. The whole-mesh passes are
numba kernels or vectorized numpy (no per-face Python): an icosphere of level 8 (1.3M
triangles) builds in about a second of CPU (``python -m benchmarks.geometry_time``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for as _threads
from renderlab.errors import RenderlabError
from renderlab.scene.geometry import Geometry
from renderlab.scene.normals import (bounds, face_geometry, is_closed, merge_vertices,
                                     merges_only_seam, polygon_normals_centroids, signed_volume,
                                     split_against_face, split_by_polygon,
                                     volume_surely_positive)
from renderlab.scene.normals import vertex_normals as _vertex_normals
from renderlab.scene.shapes import ShapeContext, build_shape
from renderlab.scene.transform import flips_winding, transform_matrix, transform_points
from renderlab.tolerances import TOL

__all__ = ["build_geometry", "build_geometry_report", "geometry_key", "ObjectMesh",
           "build_object", "describe_sources"]

_INT32_MAX = np.iinfo(np.int32).max
#: World-space coordinates of a valid scene stay below this: a vertex and a scale each
#: within TOL.max_magnitude, rotated and translated (a margin of 4). Only a Scene built
#: around the loader can pass it; float32's 3.4e38 is still far above.
_WORLD_LIMIT = 4.0 * TOL.max_magnitude ** 2


@dataclass
class ObjectMesh:
    """One object in world space, ready to concatenate (indices local to the object).

    Attributes
    ----------
    vertices, normals : (nv, 3) float64
    faces : (nf, 3) int32
    face_normals : (nf, 3) float64
    face_polygon : (nf,) int32
        Local polygon ids ``0 .. npoly - 1``, every id used.
    polygon_normals, polygon_centroids : (npoly, 3) float64
    closed : bool
    degenerate : int
        Faces dropped as zero-area.
    """

    vertices: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    face_normals: np.ndarray
    face_polygon: np.ndarray
    polygon_normals: np.ndarray
    polygon_centroids: np.ndarray
    closed: bool
    degenerate: int


def build_object(obj, index: int, base_dir=None, warnings: Optional[list] = None,
                 vertex_normals: bool = True) -> ObjectMesh:
    """World-space mesh of one scene object.

    Parameters
    ----------
    obj : renderlab.config.schema.SceneObject
    index : int
        Position in ``Scene.objects`` (for messages).
    base_dir : str or os.PathLike, optional
        Folder mesh paths are relative to.
    warnings : list of str, optional
        Appended to: problems that do not stop the build.
    vertex_normals : bool
        Compute a smooth object's vertex normals. False when no shading method of the
        scene reads them (every object flat-shaded, the plan's ``vertex_normals`` step):
        a smooth object's ``normals`` are then zeros, everything else is the same.

    Returns
    -------
    ObjectMesh
    """
    warnings = [] if warnings is None else warnings
    where = f"objects[{index}]"
    label = f"{where} ({obj.name})" if obj.name else where
    ctx = ShapeContext(base_dir=None if base_dir is None else Path(base_dir), where=where,
                       warnings=warnings)
    shape = build_shape(obj.shape, ctx)
    matrix = transform_matrix(obj.transform)
    weld = shape.weld
    with np.errstate(all="ignore"):
        # a merged mesh is built afresh for this object (Weld): transformed in place
        world, faces = _to_world(matrix, shape.vertices, shape.faces, weld is not None)
        seam = None if weld is None else transform_points(matrix, weld.seam_vertices)
    _check_world(world, where)
    if seam is not None:
        _check_world(seam, where)
    if weld is not None and not _weld_holds(matrix, world, seam, weld):
        shape, weld = weld.canonical(), None        # not shown in world space: merge it
        with np.errstate(all="ignore"):
            world, faces = _to_world(matrix, shape.vertices, shape.faces)
    polygon = shape.face_polygon
    del shape, seam              # the object-space vertices and faces are not needed again

    if weld is not None:
        positions = world        # merging would join the seam and nothing else (checked)
    else:
        merged_of, representative = merge_vertices(world)
        positions = world[representative]
        del representative
        faces = merged_of[faces]
        del merged_of
    del world
    cross, area2, bad = face_geometry(positions, faces)
    n_bad = int(bad.sum())
    if n_bad:
        keep = ~bad
        faces, cross, area2, polygon = faces[keep], cross[keep], area2[keep], polygon[keep]
        warnings.append(f"{label}: dropped {n_bad} zero-area triangle{'s' * (n_bad != 1)} "
                        f"(repeated, coincident or collinear vertices)")
    if len(faces) == 0:
        warnings.append(f"{label}: no triangles with area left; the object is invisible")
    n_poly = int(polygon.max()) + 1 if len(polygon) else 0
    if n_bad or (len(polygon) and np.bincount(polygon, minlength=n_poly).min() == 0):
        used_polygons, polygon = np.unique(polygon, return_inverse=True)   # renumber densely
        n_poly = len(used_polygons)
        polygon = polygon.astype(np.int64).ravel()

    # A builder's merged mesh is closed by construction where nothing was dropped.
    closed = weld.closed if weld is not None and not n_bad else is_closed(faces)
    if closed and not volume_surely_positive(positions, faces, cross):
        volume = signed_volume(positions, faces, cross)
        if volume < 0:
            closed = False
            warnings.append(f"{label}: the closed mesh is inside out (its faces are clockwise "
                            f"seen from outside, volume {volume:.6g}); treated as open, so "
                            f"backface_culling: auto keeps its faces: reverse the face "
                            f"winding in the file")

    pnormals, pcentroids = polygon_normals_centroids(positions, faces, polygon, n_poly,
                                                     cross, area2)
    if obj.smooth:
        corners, n_split = faces, 0
        if vertex_normals:
            vnormals = _vertex_normals(positions, faces, obj.normal_weighting, cross, area2)
            source, extra, corners, n_split = split_against_face(
                positions, faces, vnormals, obj.normal_weighting, cross, area2)
            if n_split:
                positions = np.concatenate([positions, positions[source]])
                vnormals = np.concatenate([vnormals, extra])
                warnings.append(
                    f"{label}: {n_split} corner{'s' * (n_split != 1)} had a vertex normal "
                    f"against their face (faces wound both ways share vertices); split "
                    f"into {len(source)} new vertices with the smooth normal of the faces "
                    f"on their side")
        else:
            vnormals = np.zeros_like(positions)
        if weld is not None and weld.closed and not n_bad and not n_split:
            used = np.zeros(0, bool)                  # Weld.closed: every vertex used
        else:
            used = _used_vertices(corners, len(positions))
        if len(used) == 0:                            # every vertex used
            out_v, out_n, out_f = positions, vnormals, corners
        else:
            new_id = np.cumsum(used) - 1
            out_v, out_n, out_f = positions[used], vnormals[used], new_id[corners]
    else:
        # One vertex per (source polygon, merged vertex) pair, carrying the polygon normal.
        source, owner, out_f = split_by_polygon(faces, polygon, len(positions))
        out_v, out_n = positions[source], pnormals[owner]
    # Face normals in place of the cross products (their last use was above): no zero
    # areas are left; the same quotients as ``cross / area2[:, None]``. Where every polygon
    # is one triangle with area (icospheres, mesh files), the polygon normals are already
    # those quotients (``_triangle_polygons``): one array serves both (never written to).
    if (len(pnormals) == len(faces) and len(faces) and area2.min() > 0
            and polygon[-1] == len(faces) - 1 and _is_identity(polygon)):
        fnormals = pnormals
    else:
        fnormals = np.divide(cross, area2[:, None], out=cross)
    if len(out_v) > _INT32_MAX or len(out_f) > _INT32_MAX:
        raise RenderlabError(f"{where}: the object has {len(out_v)} vertices and {len(out_f)} "
                             f"faces, more than int32 indices allow; lower the subdivision "
                             f"or mesh resolution")
    # int32, as the Geometry holds them: one object's arrays are the Geometry's own.
    return ObjectMesh(vertices=out_v, normals=out_n, faces=out_f.astype(np.int32, copy=False),
                      face_normals=fnormals,
                      face_polygon=polygon.astype(np.int32, copy=False),
                      polygon_normals=pnormals, polygon_centroids=pcentroids,
                      closed=bool(closed), degenerate=n_bad)


@njit(cache=True)
def _used_vertices(faces, n):
    """(n,) bool: the vertices ``faces`` uses; a zero-length array when it uses all."""
    used = np.zeros(n, np.bool_)
    count = 0
    for i in range(faces.shape[0]):
        for k in range(3):
            p = faces[i, k]
            if not used[p]:
                used[p] = True
                count += 1
    if count == n:
        return np.zeros(0, np.bool_)
    return used


@njit(cache=True, parallel=True)
def _affine_kernel(m, p, out):
    """``transform.transform_points``' arithmetic, row by row: the same numbers (``out``
    may be ``p``: each row is read before it is written)."""
    for i in prange(p.shape[0]):
        x, y, z = p[i, 0], p[i, 1], p[i, 2]
        for r in range(3):
            out[i, r] = x * m[r, 0] + y * m[r, 1] + z * m[r, 2] + m[r, 3]


def _to_world(matrix, vertices, faces, in_place=False):
    """``transform.transform_mesh`` in one compiled pass over the vertices; ``in_place``:
    into ``vertices`` itself (a builder's fresh array that nothing else holds)."""
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    world = v if in_place and np.may_share_memory(v, vertices) else np.empty_like(v)
    with _threads(len(v)):
        _affine_kernel(np.ascontiguousarray(matrix, dtype=np.float64), v, world)
    if flips_winding(matrix):
        faces = np.asarray(faces)[:, [0, 2, 1]]
    return world, faces


def _check_world(world, where):
    """Refuse world-space coordinates beyond :data:`_WORLD_LIMIT` (or NaN)."""
    if len(world) and not np.abs(bounds(world)).max() <= _WORLD_LIMIT:     # also NaN
        raise RenderlabError(f"{where}.transform: the object's world-space coordinates reach "
                             f"{np.abs(world).max():.3g}, beyond {_WORLD_LIMIT:.0e}, where the "
                             f"renderer's products overflow; scale it down (every scene number "
                             f"must be within +-{TOL.max_magnitude:.0e})")


#: Unit round-off of float64.
_U = 2.0 ** -53


def _weld_holds(matrix, world, seam, weld) -> bool:
    """True when merging the canonical form's world-space vertices would leave the
    builder's merged mesh (``Weld``): ``normals.merges_only_seam`` with a lower bound on
    the distance between two world-space vertices.

    Two object-space vertices at least ``weld.separation`` apart map at least
    ``sigma_min * separation`` apart (``sigma_min``: the linear part's smallest singular
    value, less the SVD's error of about u sigma_max); each stored world coordinate is
    within ``err`` of the exact image (three products and three sums, each rounded:
    ``4 u`` times the terms' magnitudes, bounded here with a factor 4 to spare).
    """
    lin = matrix[:3, :3]
    sv = np.linalg.svd(lin, compute_uv=False)
    sigma = float(sv[-1] - 1e-12 * sv[0])
    if not sigma > 0.0:
        return False
    err = 16.0 * _U * float(np.abs(lin).sum(1).max() * weld.extent
                            + np.abs(matrix[:3, 3]).max())
    min_distance = sigma * weld.separation * (1.0 - 1e-9) - 4.0 * 3.0 ** 0.5 * err
    return merges_only_seam(world, seam, weld.seam_partner, min_distance)


@njit(cache=True)
def _is_identity(index):
    """True when ``index[i] == i`` for every i (no temporary ``arange``)."""
    for i in range(index.shape[0]):
        if index[i] != i:
            return False
    return True


def _cached_object(obj, index, base_dir, warnings, vertex_normals, sources, cache):
    """:func:`build_object` through the geometry cache (``geometry_cache.py``); appends
    ``{"object", "faces", "source", "disk"}`` to ``sources`` (source: built / memory /
    disk; disk: the build was written to the disk cache)."""
    from renderlab.scene import geometry_cache

    name = obj.name or f"object{index}"
    if not cache:
        mesh = build_object(obj, index, base_dir, warnings, vertex_normals)
        sources.append({"object": name, "faces": len(mesh.faces), "source": "built",
                        "disk": False})
        return mesh
    key, is_mesh = geometry_cache.object_key(obj, index, base_dir, vertex_normals)
    hit = geometry_cache.lookup(key)
    if hit is not None:
        mesh, found, source = hit
        warnings.extend(found)
        sources.append({"object": name, "faces": len(mesh.faces), "source": source,
                        "disk": False})
        return mesh
    dropped = geometry_cache.take_rejection(key)
    if dropped:
        label = f"objects[{index}] ({obj.name})" if obj.name else f"objects[{index}]"
        warnings.append(f"{label}: its geometry cache file was unusable ({dropped}); "
                        f"dropped and rebuilt")
    mine: list[str] = []
    mesh = build_object(obj, index, base_dir, mine, vertex_normals)
    warnings.extend(mine)
    written = geometry_cache.store(key, mesh, mine, is_mesh)
    sources.append({"object": name, "faces": len(mesh.faces), "source": "built",
                    "disk": written})
    return mesh


def describe_sources(sources) -> str:
    """The plan's geometry note on where each object's mesh came from (one line)."""
    built = [s["object"] for s in sources if s["source"] == "built"]
    parts = []
    for where in ("memory", "disk"):
        names = [f"{s['object']} ({s['faces']} faces)" for s in sources
                 if s["source"] == where]
        if names:
            parts.append(f"reused from the {where} cache: {', '.join(names)}")
    if built:
        saved = [s["object"] for s in sources if s["disk"]]
        parts.append(f"built: {', '.join(built)}"
                     + (f" (saved to the disk cache: {', '.join(saved)})" if saved else ""))
    return "; ".join(parts)


@njit(cache=True)
def _bounds(vertices):
    """(2, 3) lower and upper corner of (n, 3) points; +inf / -inf when n = 0. One pass
    (numpy's ``min(axis=0)`` over 3 columns is several times slower)."""
    out = np.empty((2, 3))
    out[0, :] = np.inf
    out[1, :] = -np.inf
    for i in range(vertices.shape[0]):
        for c in range(3):
            x = vertices[i, c]
            if x < out[0, c]:
                out[0, c] = x
            if x > out[1, c]:
                out[1, c] = x
    return out


def build_geometry_report(scene, base_dir=None, *, vertex_normals: bool = True,
                          sources: Optional[list] = None, cache: bool = True):
    """Build the scene's geometry and say what was worth a warning.

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
    base_dir : str or os.PathLike, optional
        The scene file's folder (mesh paths are relative to it); the current directory
        when None.
    vertex_normals : bool
        Compute smooth objects' vertex normals (see :func:`build_object`); the Geometry's
        ``vertex_normals`` says which.
    sources : list, optional
        Appended to, per object: where its mesh came from (:func:`describe_sources`).
    cache : bool
        Reuse unchanged objects' builds (``scene/geometry_cache.py``); False builds all.

    Returns
    -------
    geometry : Geometry
    warnings : list of str
        One line each: dropped zero-area triangles, non-planar or non-convex polygons,
        inside-out closed meshes, self-intersecting tori.

    Raises
    ------
    RenderlabError
        Mesh files missing, unreadable or empty; more than 2**31 - 1 vertices or faces.
    """
    warnings: list[str] = []
    material_names = tuple(scene.materials)
    material_index = {name: i for i, name in enumerate(material_names)}
    sources = [] if sources is None else sources
    parts = [_cached_object(obj, i, base_dir, warnings, vertex_normals, sources, cache)
             for i, obj in enumerate(scene.objects)]

    nv = np.array([len(p.vertices) for p in parts], dtype=np.int64)
    nf = np.array([len(p.faces) for p in parts], dtype=np.int64)
    npoly = np.array([len(p.polygon_normals) for p in parts], dtype=np.int64)
    if nv.sum() > _INT32_MAX or nf.sum() > _INT32_MAX:
        raise RenderlabError(f"objects: the scene has {int(nv.sum())} vertices and "
                             f"{int(nf.sum())} faces, more than int32 indices allow; "
                             f"lower the subdivision or mesh resolution")
    v_off = np.concatenate([[0], np.cumsum(nv)[:-1]])
    p_off = np.concatenate([[0], np.cumsum(npoly)[:-1]])

    def cat(arrays, shape, dtype):
        if not arrays:
            return np.zeros(shape, dtype)
        joined = arrays[0] if len(arrays) == 1 else np.concatenate(arrays)
        return np.ascontiguousarray(joined, dtype=dtype)

    faces = cat([p.faces + o if o else p.faces for p, o in zip(parts, v_off)], (0, 3),
                np.int32)
    geometry = Geometry(
        vertices=cat([p.vertices for p in parts], (0, 3), np.float64),
        normals=cat([p.normals for p in parts], (0, 3), np.float64),
        faces=faces.reshape(-1, 3),
        face_normals=cat([p.face_normals for p in parts], (0, 3), np.float64).reshape(-1, 3),
        face_object=np.repeat(np.arange(len(parts), dtype=np.int32), nf),
        face_material=np.repeat(np.array([material_index[o.material] for o in scene.objects],
                                         dtype=np.int32), nf),
        face_polygon=cat([p.face_polygon + o if o else p.face_polygon
                          for p, o in zip(parts, p_off)], (0,), np.int32),
        polygon_centroids=cat([p.polygon_centroids for p in parts], (0, 3), np.float64),
        polygon_normals=cat([p.polygon_normals for p in parts], (0, 3), np.float64),
        object_names=tuple(o.name or f"object{i}" for i, o in enumerate(scene.objects)),
        object_closed=np.array([p.closed for p in parts], dtype=bool),
        object_smooth=np.array([o.smooth for o in scene.objects], dtype=bool),
        material_names=material_names,
        degenerate_faces=int(sum(p.degenerate for p in parts)),
        vertex_normals=bool(vertex_normals) or not any(o.smooth for o in scene.objects),
        object_bounds=np.array([_bounds(p.vertices) for p in parts],
                               np.float64).reshape(-1, 2, 3),
    )
    return geometry, warnings


def geometry_key(scene, base_dir=None) -> str:
    """What the geometry of ``scene`` depends on, as a string: two scenes with the same key
    build the same :class:`Geometry` (scenes differing in methods, samples, lights, camera,
    image or output share it; sweeps reuse one build).

    That is the objects (names, shapes, transforms, ``smooth``, ``normal_weighting`` and
    material: not ``shading``), the order of the material names (face material indices)
    and the folder mesh paths resolve against (``base_dir``, default ``scene.base_dir``).
    A mesh file is identified by its path, size and modification time.
    """
    import json

    objects = []
    for obj in scene.objects:
        d = obj.model_dump(mode="json")
        d.pop("shading", None)
        objects.append(d)
    folder = Path(base_dir if base_dir is not None else scene.base_dir)
    files = []
    for obj in scene.objects:
        if getattr(obj.shape, "type", None) == "mesh":
            p = (folder / obj.shape.path)
            try:
                st = p.stat()
                files.append([str(p.resolve()), st.st_size, st.st_mtime_ns])
            except OSError:
                files.append([str(p), None, None])
    return json.dumps({"objects": objects, "materials": list(scene.materials),
                       "base_dir": str(folder.resolve()), "files": files}, sort_keys=True)


def build_geometry(scene, base_dir=None) -> Geometry:
    """World-space geometry of a validated scene (see :func:`build_geometry_report`).

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
    base_dir : str or os.PathLike, optional
        The scene file's folder; the current directory when None.

    Returns
    -------
    Geometry
    """
    return build_geometry_report(scene, base_dir)[0]


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
