"""Small scenes and hand-built Geometry for the reference tests."""

from __future__ import annotations

import numpy as np

from renderlab.config.schema import Scene
from renderlab.scene.geometry import Geometry


def _face_normals(v, f):
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def make_geometry(parts, material_names=None):
    """Merge ``parts`` = [(vertices (k, 3), faces (m, 3), smooth, normals or None, material)]."""
    vs, ns, fs, fo, fm = [], [], [], [], []
    mats = list(material_names or [])
    off = 0
    for i, (v, f, smooth, n, mat) in enumerate(parts):
        v, f = np.asarray(v, float), np.asarray(f, np.int64)
        fn = _face_normals(v, f)
        if not smooth:  # split per face, carry the face normal
            v = v[f.ravel()]
            n = np.repeat(fn, 3, axis=0)
            f = np.arange(len(v)).reshape(-1, 3)
        elif n is None:
            n = np.zeros_like(v)
            np.add.at(n, f.ravel(), np.repeat(fn, 3, axis=0))
            n /= np.linalg.norm(n, axis=1, keepdims=True)
        if mat not in mats:
            mats.append(mat)
        vs.append(v); ns.append(np.asarray(n, float)); fs.append(f + off)
        fo.append(np.full(len(f), i)); fm.append(np.full(len(f), mats.index(mat)))
        off += len(v)
    faces = np.concatenate(fs).astype(np.int32)
    verts = np.concatenate(vs)
    fn = _face_normals(verts, faces)
    nf = len(faces)
    return Geometry(vertices=verts, normals=np.concatenate(ns), faces=faces, face_normals=fn,
                    face_object=np.concatenate(fo).astype(np.int32),
                    face_material=np.concatenate(fm).astype(np.int32),
                    face_polygon=np.arange(nf, dtype=np.int32),
                    polygon_centroids=verts[faces].mean(1), polygon_normals=fn,
                    object_names=tuple(f"object{i}" for i in range(len(parts))),
                    object_closed=np.zeros(len(parts), bool),
                    object_smooth=np.array([p[2] for p in parts], bool),
                    material_names=tuple(mats))


def quad(size=2.0, y=0.0):
    """A square in the xz-plane facing +y: (vertices (4, 3), faces (2, 3))."""
    h = size / 2
    v = np.array([[-h, y, -h], [-h, y, h], [h, y, h], [h, y, -h]], float)
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def polygon_object(v, f, material="m", smooth=False, name=None):
    d = {"shape": {"type": "polygons", "vertices": np.asarray(v).tolist(),
                   "faces": np.asarray(f).tolist()}, "material": material, "smooth": smooth}
    if name:
        d["name"] = name
    return d


def make_scene(objects, materials, lights, camera, width=32, height=24, **extra):
    d = {"name": "t", "image": {"width": width, "height": height}, "camera": camera,
         "materials": materials, "objects": objects, "lights": lights}
    d.update(extra)
    return Scene.model_validate(d)


def plane_scene(lights, material=None, camera=None, width=32, height=24, size=4.0, **extra):
    """A lone faceted plane (y = 0, facing +y) seen from above, and its Geometry."""
    v, f = quad(size)
    mat = material or {"kd": [0.6, 0.5, 0.4], "ka": [0.0, 0.0, 0.0]}
    cam = camera or {"type": "perspective", "origin": [0.3, 3.0, 2.0], "target": [0, 0, 0],
                     "fov": 60}
    scene = make_scene([polygon_object(v, f)], {"m": mat}, lights, cam, width, height, **extra)
    return scene, make_geometry([(v, f, False, None, "m")])
