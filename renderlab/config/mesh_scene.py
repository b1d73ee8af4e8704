"""A mesh file is a scene too: the default scene around one OBJ / PLY / STL / glTF file.

``renderlab render model.obj`` (and every command that takes a scene) loads
:func:`mesh_scene_data` of the file: one object with a grey material, a perspective
camera framed on the mesh's bounding sphere (``camera.fit: true``, so overrides that move
or scale the object, or change the image's aspect, stay framed), a key point light above
and to the left of the camera, and an ambient light. Two choices depend on the mesh:
smooth normals and Phong shading when it reads as a curved surface, else faceted and flat
(``config/mesh_curvature.py``), and which of its axes is up, turned to renderlab's +y by
the object's rotation (``--up``, else the file's word or a base it rests on:
``config/mesh_up.py``). :func:`default_scene` returns why, for run.json's
``stats.mesh_scene``. ``renderlab render model.obj --print-scene`` prints the same data as
YAML, the choices as comments, to start a scene file from.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

__all__ = ["mesh_scene_data", "default_scene", "is_mesh_path", "looks_curved",
           "scene_yaml", "note_lines"]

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
    """True when a mesh reads as a curved surface: most of the edges where adjacent
    triangles are not coplanar bend gently (``config/mesh_curvature.py``)."""
    from renderlab.config.mesh_curvature import curvature

    return curvature(vertices, faces).smooth


def mesh_scene_data(path, relative_to=None, up=None) -> dict:
    """The default scene of one mesh file, as the YAML would hold it: the first item of
    :func:`default_scene`."""
    return default_scene(path, relative_to, up)[0]


def default_scene(path, relative_to=None, up=None) -> tuple[dict, dict]:
    """The default scene of one mesh file, and why it looks as it does.

    Parameters
    ----------
    path : str or Path
        The mesh file (any suffix of ``renderlab.scene.shapes.meshfile.MESH_SUFFIXES``).
    relative_to : str or Path, optional
        The folder the object's ``shape.path`` is written relative to: the mesh's own
        folder by default (the scene's ``base_dir`` when loaded from the mesh); the
        current folder for ``--print-scene``, so the printed scene works saved there.
    up : {"x", "y", "z"}, optional
        The mesh's up axis (``--up``); unset, the file's word or a base it rests on
        decides, else y (``config/mesh_up.py``).

    Returns
    -------
    data : dict
        ``name`` (the file's stem), ``image`` 640 x 480, ``camera`` (perspective, fov 40,
        ``fit: true``, origin and target already fitted for the file's vertices, y-up),
        ``materials.grey``, one object named after the stem (``smooth`` and Phong shading
        when the mesh :func:`looks_curved`, else faceted and flat; its
        ``transform.rotate`` turns the up axis to +y unless that is y), a point light of
        intensity (2 r)^2 * 0.8 at 3 r from the centre (about 0.8 on the lit side) and an
        ambient light of 0.12.
    note : dict
        run.json's ``stats.mesh_scene``: ``smooth`` (bool), ``up`` ("x", "y" or "z"),
        ``up_from`` ("option", "file", "detected" or "default") and ``reason``: ``smooth``
        and ``up``, one sentence each with the numbers.

    Raises
    ------
    renderlab.scene.shapes.meshfile.MeshFileError
        The file cannot be used (one line naming it and the fix).
    ValueError
        ``up`` is not x, y or z.
    """
    from renderlab.config.mesh_curvature import curvature
    from renderlab.config.mesh_up import choose_up
    from renderlab.config.schema import PerspectiveCamera
    from renderlab.scene.camera import bounding_sphere, fit_camera
    from renderlab.scene.shapes.meshfile import load_mesh

    path = Path(path)
    vertices, faces, _ = load_mesh(path.name, path.parent, where=str(path))
    used = vertices[np.unique(faces)] if len(faces) else vertices
    key = _file_key(path, up)
    if key not in _JUDGED:    # a sweep or --print-scene loads a file many times
        while len(_JUDGED) >= 8:
            _JUDGED.pop(next(iter(_JUDGED)))
        _JUDGED[key] = (choose_up(path, vertices, faces, up), curvature(vertices, faces))
    upright, shape = _JUDGED[key]
    centre, radius = bounding_sphere(used @ upright.matrix.T)
    smooth = shape.smooth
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
    obj = {"name": path.stem, "shape": {"type": "mesh", "path": shown}, "material": "grey",
           "smooth": bool(smooth)}
    if upright.rotation is not None:
        obj["transform"] = {"rotate": upright.rotation}
    data = {
        "name": path.stem,
        "image": {"width": _WIDTH, "height": _HEIGHT, "background": [0.05, 0.05, 0.06]},
        "camera": {"type": "perspective", "origin": _round(cam.origin),
                   "target": _round(cam.target), "up": [0.0, 1.0, 0.0], "fov": _FOV,
                   "fit": True},
        "materials": {"grey": {"kd": 0.7, "ks": 0.25, "shininess": 40}},
        "objects": [obj],
        "lights": [
            {"type": "ambient", "intensity": 0.12},
            _key_light(key, radius),
        ],
        "render": {"visibility": "zbuffer", "shading": "phong" if smooth else "flat"},
    }
    look = "smooth normals, Phong" if smooth else "faceted, flat shading"
    turned = (f"; objects[0].transform.rotate turns +{upright.axis} to +y"
              if upright.rotation is not None else "")
    note = {"smooth": bool(smooth), "up": upright.axis, "up_from": upright.source,
            "reason": {"smooth": f"{look}: {shape.reason}",
                       "up": upright.reason + turned}}
    return data, note


#: (file, its mtime and size, up) -> (UpChoice, Curvature): judged once per file version.
_JUDGED: dict = {}


def _file_key(path: Path, up):
    stat = path.resolve().stat()
    return (str(path.resolve()), stat.st_mtime_ns, stat.st_size, up)


def note_lines(note: dict) -> list[str]:
    """The default scene's choices as short lines (printed, and the YAML's comment)."""
    return [f"up: {note['reason']['up']}", f"look: {note['reason']['smooth']}"]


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


def scene_yaml(data: dict, mesh=None, note=None) -> str:
    """``data`` as block YAML (lists of numbers in flow style), with a comment header when
    it is a mesh's default scene (and its choices, from ``note``, when given)."""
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
    if mesh is None:
        return text
    head = _HEADER.format(mesh=mesh)
    if note is not None:
        head += "".join(f"# {line}\n" for line in note_lines(note))
    return head + text
