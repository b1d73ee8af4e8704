"""A mesh file is a scene too: the default scene around one OBJ / PLY / STL / glTF file.

``renderlab render model.obj`` (and every command that takes a scene) loads
:func:`mesh_scene_data` of the file: one object with a grey material, a perspective
camera framed on the mesh's bounding sphere (``camera.fit: true``, so overrides that move
or scale the object, or change the image's aspect, stay framed), a key point light above
and to the left of the camera, and an ambient light. ``renderlab render model.obj
--print-scene`` prints the same data as YAML to start a scene file from.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

__all__ = ["mesh_scene_data", "is_mesh_path", "looks_curved", "scene_yaml",
           "SMOOTH_MIN_FACES"]

#: Meshes with at least this many triangles whose creases are few get smooth normals
#: (a scanned or tessellated curved surface); others (a house of quads, a box, a
#: low-poly model) stay faceted.
SMOOTH_MIN_FACES = 64
#: A crease: adjacent triangles whose normals differ by more than this (degrees).
_CREASE_DEG = 35.0
#: At most this fraction of the non-coplanar edges may be creases for smooth normals.
_CREASE_FRACTION = 0.05
#: Direction from the target to the camera: in front (+z), a little right and above.
_VIEW = np.array([0.45, 0.35, 1.0])
_FOV = 40.0
_WIDTH, _HEIGHT = 640, 480


def is_mesh_path(path) -> bool:
    """True when ``path``'s suffix is a mesh format the ``mesh`` shape reads."""
    from renderlab.scene.shapes.meshfile import MESH_SUFFIXES

    return Path(path).suffix.lower() in MESH_SUFFIXES


def _round(x, digits: int = 6):
    """Numbers a person can read and edit: 6 significant digits."""
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_round(v, digits) for v in x]
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return 0.0
    return float(f"{x:.{digits}g}")


def looks_curved(vertices, faces) -> bool:
    """True when a mesh reads as a curved surface: at least :data:`SMOOTH_MIN_FACES`
    triangles, and among the edges where adjacent triangles are not coplanar, at most
    :data:`_CREASE_FRACTION` are creases sharper than :data:`_CREASE_DEG` degrees.
    Vertices are merged first (an STL's triangles share none)."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    if len(f) < SMOOTH_MIN_FACES:
        return False
    diag = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) or 1.0
    _, first, merged = np.unique(np.round(v / (diag * 1e-7)), axis=0, return_index=True,
                                 return_inverse=True)
    f, v = merged.reshape(-1)[f], v[first]
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1)
    keep = length > 0
    f, n = f[keep], n[keep] / length[keep, None]
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(f)), 3)
    key = edges[:, 0] * (int(merged.max()) + 1) + edges[:, 1]
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    pair = np.flatnonzero(key[1:] == key[:-1])
    cos = (n[owner[pair]] * n[owner[pair + 1]]).sum(axis=1)
    bent = cos < math.cos(math.radians(1.0))
    creases = cos < math.cos(math.radians(_CREASE_DEG))
    return bool(bent.any()) and creases.sum() <= _CREASE_FRACTION * bent.sum()


def mesh_scene_data(path, relative_to=None) -> dict:
    """The default scene of one mesh file, as the YAML would hold it.

    Parameters
    ----------
    path : str or Path
        The mesh file (any suffix of ``renderlab.scene.shapes.meshfile.MESH_SUFFIXES``).
    relative_to : str or Path, optional
        The folder the object's ``shape.path`` is written relative to: the mesh's own
        folder by default (the scene's ``base_dir`` when loaded from the mesh); the
        current folder for ``--print-scene``, so the printed scene works saved there.

    Returns
    -------
    dict
        ``name`` (the file's stem), ``image`` 640 x 480, ``camera`` (perspective, fov 40,
        ``fit: true``, origin and target already fitted for the file's vertices),
        ``materials.grey``, one object named after the stem (``smooth`` and Phong shading
        when the mesh :func:`looks_curved`, else faceted and flat), a point light of intensity (2 r)^2 * 0.8 at 3 r from the centre (about
        0.8 on the lit side) and an ambient light of 0.12.

    Raises
    ------
    renderlab.scene.shapes.meshfile.MeshFileError
        The file cannot be used (one line naming it and the fix).
    """
    from renderlab.config.schema import PerspectiveCamera
    from renderlab.scene.camera import bounding_sphere, fit_camera
    from renderlab.scene.shapes.meshfile import load_mesh

    path = Path(path)
    vertices, faces, _ = load_mesh(path.name, path.parent, where=str(path))
    used = vertices[np.unique(faces)] if len(faces) else vertices
    centre, radius = bounding_sphere(used)
    smooth = looks_curved(vertices, faces)
    view = _VIEW / np.linalg.norm(_VIEW)
    cam = fit_camera(PerspectiveCamera(origin=tuple(centre + view), target=tuple(centre),
                                       fov=_FOV), centre, radius, _WIDTH, _HEIGHT)
    # the key light: above and to the left of the camera, 3 radii from the centre
    forward = -view
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    key = -forward * 1.0 + np.array([0.0, 1.0, 0.0]) * 0.9 - right * 0.6
    key = centre + key / np.linalg.norm(key) * 3.0 * radius
    if relative_to is None:
        shown = path.name
    elif path.is_absolute():
        shown = str(path)
    else:
        shown = os.path.relpath(path.absolute(), Path(relative_to).absolute())
    return {
        "name": path.stem,
        "image": {"width": _WIDTH, "height": _HEIGHT, "background": [0.05, 0.05, 0.06]},
        "camera": {"type": "perspective", "origin": _round(cam.origin),
                   "target": _round(cam.target), "up": [0.0, 1.0, 0.0], "fov": _FOV,
                   "fit": True},
        "materials": {"grey": {"kd": 0.7, "ks": 0.25, "shininess": 40}},
        "objects": [{"name": path.stem, "shape": {"type": "mesh", "path": shown},
                     "material": "grey", "smooth": bool(smooth)}],
        "lights": [
            {"type": "ambient", "intensity": 0.12},
            _key_light(key, radius),
        ],
        "render": {"visibility": "zbuffer", "shading": "phong" if smooth else "flat"},
    }


def _key_light(position, radius: float) -> dict:
    """A point light giving about 0.8 at distance 2 r: intensity (2 r)^2 * 0.8 under the
    inverse square law; for a mesh so large that this passes the scene format's number
    limit, intensity 0.8 and the attenuation scaled instead (the same light)."""
    from renderlab.tolerances import TOL

    intensity = (2.0 * radius) ** 2 * 0.8
    if intensity <= 1e-3 * TOL.max_magnitude:
        return {"type": "point", "position": _round(position),
                "intensity": _round(intensity, 4), "attenuation": [0, 0, 1]}
    return {"type": "point", "position": _round(position), "intensity": 0.8,
            "attenuation": [0, 0, _round(1.0 / (2.0 * radius) ** 2, 4)]}


_HEADER = """\
# renderlab's default scene for {mesh} (renderlab render MESH --print-scene).
# camera.fit: true frames the objects' bounding sphere at render time, keeping the view
# direction and fov: set it to false to place the camera by hand. Relative paths
# (objects[0].shape.path) resolve against this file's folder.
"""


def scene_yaml(data: dict, mesh=None) -> str:
    """``data`` as block YAML (lists of numbers in flow style), with a comment header when
    it is a mesh's default scene."""
    import yaml

    class _Dumper(yaml.SafeDumper):
        pass

    def _list(dumper, value):
        flow = all(isinstance(v, (int, float, str)) and not isinstance(v, bool) for v in value)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", value, flow_style=flow)

    _Dumper.add_representer(list, _list)
    _Dumper.add_representer(tuple, _list)
    text = yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=100)
    return (_HEADER.format(mesh=mesh) if mesh is not None else "") + text
