"""The ``mesh`` shape: a triangle mesh from an OBJ, PLY, STL or glTF/GLB file, via trimesh.

Loaded with ``process=False``: trimesh keeps the file's vertices and faces as they are (no
merging, no reordering, no removal); the geometry stage does its own merging, degenerate
removal and closedness check, so a file's split vertices (per-face normals, STL's
unshared triangles) are handled once, the same way as every primitive. A glTF scene of
several meshes is concatenated with its node transforms applied. Polygons with more than
three sides are triangulated by trimesh, which does not say which triangles came from one
face; so coplanar neighbouring triangles (trimesh's ``facets``) are joined back into one
polygon, and flat shading lights a quad wall once, not as two differently lit triangles.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from renderlab.errors import RenderlabError

__all__ = ["load_mesh", "MESH_SUFFIXES"]

#: File suffixes of the formats the scene format documents.
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".gltf", ".glb")


def load_mesh(path, base_dir=None, where: str = "shape.path"):
    """Read a mesh file.

    Parameters
    ----------
    path : str or os.PathLike
        As written in the scene: relative paths are relative to ``base_dir``.
    base_dir : str or os.PathLike, optional
        The scene file's folder; the current directory when None.
    where : str
        The scene field, for error messages (``"objects[3].shape.path"``).

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
        As in the file (counter-clockwise is the file's convention too).
    face_polygon : (m,) int64
        ``arange(m)``.

    Raises
    ------
    RenderlabError
        One line naming ``where``, the resolved path and the fix: missing file, unsupported
        suffix, unreadable or corrupt file, a file without faces, non-finite coordinates or
        face indices out of range.
    """
    import trimesh  # heavy import, only when a scene has a mesh

    resolved = Path(path).expanduser()
    if not resolved.is_absolute():
        resolved = Path(base_dir if base_dir is not None else os.getcwd()) / resolved
    resolved = resolved.resolve()
    shown = f"{where}: {str(path)!r} -> {resolved}"
    if not resolved.is_file():
        hint = ("it is a folder, not a file" if resolved.is_dir()
                else "no such file")
        raise RenderlabError(f"{shown}: {hint}; relative paths are relative to the scene "
                             f"file's folder ({Path(base_dir or os.getcwd()).resolve()}): fix "
                             f"the path or put the mesh there")
    suffix = resolved.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise RenderlabError(f"{shown}: unsupported mesh format {suffix or '(no suffix)'!r}; "
                             f"convert it to one of {', '.join(MESH_SUFFIXES)}")
    try:
        mesh = trimesh.load(str(resolved), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for corrupt files
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise RenderlabError(f"{shown}: cannot read the {suffix[1:].upper()} file ({detail}); "
                             f"re-export it from the modelling tool") from exc
    faces = getattr(mesh, "faces", None)
    vertices = getattr(mesh, "vertices", None)
    if faces is None or vertices is None or len(faces) == 0:
        raise RenderlabError(f"{shown}: the file has no triangles (points or lines only, or "
                             f"empty); export the surface as faces")
    vertices = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.array(faces, dtype=np.int64).reshape(-1, 3)
    if not np.isfinite(vertices).all():
        raise RenderlabError(f"{shown}: {int((~np.isfinite(vertices).all(1)).sum())} vertices "
                             f"have NaN or infinite coordinates; repair the file")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise RenderlabError(f"{shown}: face indices out of range (the file has "
                             f"{len(vertices)} vertices); repair the file")
    return vertices, faces, _facet_polygons(trimesh, vertices, faces)


def _facet_polygons(trimesh, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) int64 polygon id per face: one id per group of coplanar adjacent faces."""
    merged = trimesh.Trimesh(vertices, faces, process=False)
    merged.merge_vertices()
    polygon = np.full(len(faces), -1, np.int64)
    for k, group in enumerate(merged.facets):
        polygon[group] = k
    lone = polygon < 0
    polygon[lone] = len(merged.facets) + np.arange(int(lone.sum()))
    # renumber densely in face order, as every builder does
    _, dense = np.unique(polygon, return_inverse=True)
    return dense.astype(np.int64)

