"""What the tests share: their tolerances, scene builders, cameras, ray-cast oracles and
closed forms, in one module (``from tests.helpers import ...``; pyproject's pytest
``pythonpath`` puts the repository root on ``sys.path``).

Geometry and cameras are built directly, independent of the geometry builder and of the
config schema on purpose: the visibility and shading stages are checked against plain
numpy ray/triangle intersection and the illumination model written out from its formulas.
"""

from __future__ import annotations

import math
import os
import types
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import renderlab
from renderlab.config.loader import scene_dir, scene_from_dict
from renderlab.config.schema import Scene
from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.samples import sample_offsets
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import CameraModel, camera_from_config
from renderlab.scene.geometry import Geometry
from renderlab.scene.lights import LightTable, MaterialTable
from renderlab.tolerances import TOL

ROOT = Path(__file__).resolve().parent.parent

#: ``make stress`` (``STRESS=1``): every property at its full count of hypothesis examples,
#: and the large cases marked ``slow`` (``make test`` skips them).
STRESS = os.environ.get("STRESS", "") not in ("", "0")


def examples_in_suite(full: int) -> int:
    """A property's hypothesis examples: ``full`` under ``make stress``, a quarter of it (at
    least 5) in ``make test``."""
    return full if STRESS else max(5, full // 4)
#: The example scenes, every test's shared real-world input.
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


# --------------------------------------------------------------------------- tolerances
@dataclass(frozen=True)
class TestTolerances:
    """The tests' tolerances, each with the reason for its value (``tol`` below)."""

    __test__ = False  # not a test class

    #: float64 results exact but for a few roundings of O(1) values (eps = 2.2e-16).
    ulp: float = 1e-15
    #: float64 results after some tens of roundings (a normalization, a short sum).
    f64_short: float = 1e-14
    #: float64 results reached by a different but equivalent route (a kernel against the
    #: formula, sums over a mesh): hundreds of roundings.
    f64: float = 1e-12
    #: float64 results of a different algorithm (block evaluators against the closed form,
    #: split-piece corners against their reprojection), with cancellation near ties.
    f64_loose: float = 1e-9
    #: About one float32 rounding of a value <= 1 (alpha, coverage; eps32 = 1.2e-7).
    f32_ulp: float = 1e-7
    #: float32 buffers (depth, barycentrics, images) against their float64 truth: the
    #: float32 rounding and a few roundings of the float64 arithmetic before it.
    f32: float = 1e-6
    #: Values computed in float32 arithmetic (Mitsuba's references) against ours: a few
    #: float32 ulps of values <= 1.
    f32_arith: float = 1e-5
    #: Depth and barycentrics of depth-sort split pieces against the unsplit face's:
    #: float32 values interpolated from the pieces' new corners, themselves interpolated.
    split_piece: float = 1e-5
    #: Shaded intensities at pixel centres against the closed form: the buffer's
    #: barycentrics are float32, and interpolated positions and normals carry that error
    #: through the illumination model.
    shade: float = 1e-5
    #: Barycentric margin: samples this close to an edge (or to the near plane) may go
    #: either way between the rasterizer's edge functions and the ray caster.
    edge: float = 1e-7
    #: The shading oracle's inside test accepts barycentrics this far outside, so rays
    #: through a shared edge hit one of its two triangles.
    inside: float = 1e-12
    #: The shading oracle ignores triangles whose ray determinant is below this (ray in
    #: the triangle's plane).
    parallel: float = 1e-15
    #: An absolute floor far below any real value: only underflow passes under it (and
    #: the visibility oracle inverts every ray determinant above it).
    tiny: float = 1e-300
    #: Floor of the denominator of :func:`rel_err` (values near zero compare absolutely).
    rel_floor: float = 1e-12
    #: The library's own: vertex merging, relative to the bounding-box diagonal.
    merge_vertices: float = TOL.merge_vertices
    #: The library's own: the depth sort's split-line tolerance, in pixels.
    split_line: float = TOL.split_line


tol = TestTolerances()


# --------------------------------------------------------------------------- meshes
def mesh(vertices, faces, normals=None, polygons=None, materials=None, smooth=True) -> Geometry:
    """Geometry of one object from (nv, 3) vertices and (nf, 3) faces (any winding).

    Face normals are zero for degenerate faces. Vertex normals default to the normal of
    the last face using the vertex. ``polygons`` groups faces into source polygons (area-
    weighted centroids, normalized summed normals); by default each face is its own.
    ``materials``: per-face material index (names ``m0``, ``m1``, ...).
    """
    v = np.ascontiguousarray(vertices, np.float64).reshape(-1, 3)
    f = np.ascontiguousarray(faces, np.int32).reshape(-1, 3)
    nf = len(f)
    cr = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]) if nf else np.zeros((0, 3))
    ln = np.linalg.norm(cr, axis=1, keepdims=True)
    fn = np.where(ln > 0, cr / np.where(ln > 0, ln, 1.0), 0.0)
    if normals is None:
        normals = np.zeros_like(v)
        for i, tri in enumerate(f):
            normals[tri] = fn[i]
    if polygons is None:
        poly = np.arange(nf)
        cent = v[f].mean(axis=1) if nf else np.zeros((0, 3))
        pn = fn
    else:
        poly = np.asarray(polygons)
        npoly = int(poly.max()) + 1
        cent = np.zeros((npoly, 3))
        pn = np.zeros((npoly, 3))
        w_all = ln[:, 0]
        for p in range(npoly):
            sel = poly == p
            w = w_all[sel]
            cent[p] = (v[f[sel]].mean(axis=1) * w[:, None]).sum(0) / w.sum()
            s = cr[sel].sum(0)
            pn[p] = s / np.linalg.norm(s)
    mat = np.zeros(nf, np.int32) if materials is None else np.asarray(materials, np.int32)
    n_mat = int(mat.max()) + 1 if nf else 1
    return Geometry(vertices=v, normals=np.asarray(normals, np.float64), faces=f,
                    face_normals=fn, face_object=np.zeros(nf, np.int32), face_material=mat,
                    face_polygon=poly.astype(np.int32), polygon_centroids=cent,
                    polygon_normals=pn, object_names=("obj",),
                    object_closed=np.zeros(1, bool), object_smooth=np.array([smooth]),
                    material_names=tuple(f"m{i}" for i in range(n_mat)))


def make_geometry(parts, material_names=None) -> Geometry:
    """Geometry of several objects, ``parts`` = [(vertices, faces, smooth, normals or None,
    material name)]: faceted parts are split per face and carry the face normal, smooth
    ones share vertices with the given normals (default: the normalized sum of the unit
    normals of the faces around each vertex)."""
    objects, mats = [], list(material_names or [])
    for v, f, smooth, n, mat in parts:
        g = mesh(v, f)
        v, f, fn = g.vertices, g.faces, g.face_normals
        if not smooth:
            v = v[f.ravel()]
            n = np.repeat(fn, 3, axis=0)
            f = np.arange(len(v)).reshape(-1, 3)
        elif n is None:
            n = np.zeros_like(v)
            np.add.at(n, f.ravel(), np.repeat(fn, 3, axis=0))
            n /= np.linalg.norm(n, axis=1, keepdims=True)
        if mat not in mats:
            mats.append(mat)
        objects.append((mesh(v, f, normals=n), smooth, mats.index(mat)))
    cat = {key: np.concatenate([getattr(g, key) for g, _, _ in objects])
           for key in ("vertices", "normals", "face_normals", "polygon_centroids",
                       "polygon_normals")}
    offsets = np.cumsum([0] + [len(g.vertices) for g, _, _ in objects])
    nf = sum(len(g.faces) for g, _, _ in objects)
    faces = np.concatenate([g.faces + o for (g, _, _), o in zip(objects, offsets)])
    return Geometry(faces=faces.astype(np.int32),
                    face_object=np.concatenate([np.full(len(g.faces), i, np.int32)
                                                for i, (g, _, _) in enumerate(objects)]),
                    face_material=np.concatenate([np.full(len(g.faces), m, np.int32)
                                                  for g, _, m in objects]),
                    face_polygon=np.arange(nf, dtype=np.int32),
                    object_names=tuple(f"object{i}" for i in range(len(objects))),
                    object_closed=np.zeros(len(objects), bool),
                    object_smooth=np.array([s for _, s, _ in objects], bool),
                    material_names=tuple(mats), **cat)


def stack(*parts):
    """(vertices, faces) of several (vertices, faces) parts, faces renumbered."""
    vs = [np.asarray(v, np.float64).reshape(-1, 3) for v, _ in parts]
    offsets = np.cumsum([0] + [len(v) for v in vs])
    return np.vstack(vs), np.vstack([np.asarray(f).reshape(-1, 3) + o
                                     for (_, f), o in zip(parts, offsets)])


#: Corners of the cube [-1, 1]^3, index 4 x + 2 y + z over x, y, z in (-1, 1).
CUBE_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
#: Its six faces, counter-clockwise seen from outside.
CUBE_QUADS = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4],
                       [1, 5, 7, 3]])


def cube_faces(interleaved=True):
    """The cube's 12 triangles: each quad's two in turn, or all first halves first."""
    first, second = CUBE_QUADS[:, [0, 1, 2]], CUBE_QUADS[:, [0, 2, 3]]
    if interleaved:
        return np.stack([first, second], axis=1).reshape(-1, 3)
    return np.concatenate([first, second])


def cube(centre, size, rotation, interleaved=True):
    """(vertices, faces) of the cube scaled by ``size`` (scalar or per axis), rotated and
    moved to ``centre``."""
    return CUBE_CORNERS * size @ np.asarray(rotation).T + centre, cube_faces(interleaved)


def box(lo, hi):
    """(vertices, faces) of the axis-aligned box [lo, hi] (corners exactly lo, hi)."""
    v = np.where(CUBE_CORNERS > 0, np.asarray(hi, float), np.asarray(lo, float))
    return v, cube_faces()


def grid(x0, y0, x1, y1, n, alternate=True):
    """A square grid of n x n cells over [x0, x1] x [y0, y1], two triangles per cell, the
    diagonal alternating from cell to cell (or always the same): (points (k, 2), faces)."""
    xs, ys = np.linspace(x0, x1, n + 1), np.linspace(y0, y1, n + 1)
    pts = np.array([[x, y] for y in ys for x in xs])
    tris = []
    for r in range(n):
        for c in range(n):
            a, b = r * (n + 1) + c, r * (n + 1) + c + 1
            d, e = a + n + 1, b + n + 1
            if alternate and (r + c) % 2:
                tris += [(a, b, e), (a, e, d)]
            else:
                tris += [(a, b, d), (b, e, d)]
    return pts, np.array(tris)


def interpenetrating_pair():
    """Two triangles that cut through each other, (3, 3) corners each."""
    return (np.array([[-2.0, -1.5, -1.0], [2.0, -1.2, 1.0], [0.1, 2.0, 0.2]]),
            np.array([[-2.0, 1.4, 0.8], [-1.6, -1.9, -0.5], [2.1, 0.3, -0.6]]))


def raster_to_world(xy, width: int, height: int, z=0.0) -> np.ndarray:
    """(n, 2) raster points -> (n, 3) world points for :func:`pixel_ortho`."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    out = np.empty((len(xy), 3))
    out[:, 0] = xy[:, 0] - width / 2.0
    out[:, 1] = height / 2.0 - xy[:, 1]
    out[:, 2] = z
    return out


def raster_quad(pts, z, width, height):
    """(vertices, faces) of the raster-space quad ``pts`` (4, 2) at world z."""
    return raster_to_world(pts, width, height, z), np.array([[0, 1, 2], [0, 2, 3]])


def raster_square(x0, y0, x1, y1, z, width, height):
    """The raster-space square [x0, x1] x [y0, y1], counter-clockwise seen from +z."""
    return raster_quad([[x0, y1], [x1, y1], [x1, y0], [x0, y0]], z, width, height)


def xz_quad(x0=-1.0, x1=1.0, z0=-1.0, z1=1.0, y=0.0):
    """(vertices, faces) of the rectangle [x0, x1] x [z0, z1] in the plane y, facing +y."""
    v = np.array([(x0, y, z1), (x1, y, z1), (x1, y, z0), (x0, y, z0)], float)
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def quad_mesh(x0=-1.0, x1=1.0, z0=-1.0, z1=1.0, normals=None) -> Geometry:
    """Two triangles in the plane y = 0 facing +y, one source polygon."""
    v, f = xz_quad(x0, x1, z0, z1)
    return mesh(v, f, normals=normals, polygons=[0, 0])


def quad(size=2.0, y=0.0):
    """A square in the xz-plane facing +y: (vertices (4, 3), faces (2, 3)), its diagonal
    from (-size/2, -size/2) to (size/2, size/2)."""
    h = size / 2
    v, f = xz_quad(-h, h, -h, h, y)
    return np.roll(v, 1, axis=0), f


# --------------------------------------------------------------------------- scenes
def polygon_object(v, f, material="m", smooth=False, name=None):
    """A scene-file object of shape ``polygons``."""
    d = {"shape": {"type": "polygons", "vertices": np.asarray(v).tolist(),
                   "faces": np.asarray(f).tolist()}, "material": material, "smooth": smooth}
    if name:
        d["name"] = name
    return d


def make_scene(objects, materials=None, lights=None, camera=None, width=32, height=24,
               **extra) -> Scene:
    """A validated Scene (no YAML: the loader is tested separately) of ``objects`` (one
    scene-file object or a list; the material defaults to the first of ``materials``)."""
    materials = materials or {"m": {}}
    objects = [objects] if isinstance(objects, dict) else objects
    d = {"name": "t", "image": {"width": width, "height": height},
         "camera": camera or {"type": "perspective", "origin": [0, 0, 10], "target": [0, 0, 0]},
         "materials": materials,
         "objects": [dict({"material": next(iter(materials))}, **o) for o in objects]}
    if lights is not None:
        d["lights"] = lights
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


def plane_reference(folder):
    """A 24 x 18 Mitsuba reference (4 spp) of a plane under one point light, made in
    ``folder``: small enough for any test that needs a real reference folder."""
    from renderlab.reference.cache import load_reference, make_reference

    scene, geo = plane_scene([{"type": "point", "position": [0.3, 2, 0.2],
                               "intensity": [2, 2, 2]}], width=24, height=18,
                             reference={"spp": 4})
    return load_reference(make_reference(scene, geo, folder).path)


def config_view(path, width, height, *overrides):
    """A config scene at ``width`` x ``height``: (scene, geometry, camera)."""
    scene = renderlab.load_scene(path, [f"image.width={width}", f"image.height={height}",
                                        *overrides])
    return (scene, build_geometry(scene, scene_dir(scene)),
            camera_from_config(scene.camera, width, height))


#: The lit-plane closed-form scene (tests/test_02, tests/test_05): a big plane under an
#: ambient light and ``lights``, its material and cameras.
PLANE_KA, PLANE_KD, PLANE_KS, PLANE_SHININESS, PLANE_IA = 0.5, 0.6, 0.3, 10.0, 0.1
PLANE_ORTHO = {"type": "orthographic", "origin": [0.2, 5, 0.1], "target": [0.2, 0, 0.1],
               "up": [0, 0, -1], "height": 3}
PLANE_PERSP = {"type": "perspective", "origin": [0.5, 3, 4], "target": [0, 0, 0], "fov": 40}
PLANE_DIRECTIONAL = {"type": "directional", "direction": [-1, -2, -0.5], "intensity": 0.7}


def lit_plane_scene(camera, lights, specular="phong", size=(24, 16)):
    """The lit plane through the loader, Phong-shaded."""
    return scene_from_dict({
        "image": {"width": size[0], "height": size[1]},
        "camera": camera,
        "materials": {"m": {"ka": PLANE_KA, "kd": PLANE_KD, "ks": PLANE_KS,
                            "shininess": PLANE_SHININESS}},
        "objects": [{"shape": {"type": "plane", "size": [40, 40]}, "material": "m"}],
        "lights": [{"type": "ambient", "intensity": PLANE_IA}] + lights,
        "render": {"shading": "phong", "specular": specular},
    })


def lit_plane_points(camera):
    """World points where the pixel-centre rays meet the plane y = 0, and unit view
    vectors there."""
    o, d = sample_rays(camera)
    p = ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))[0][:, :, 0]
    if camera.perspective:
        to_eye_ = camera.eye - p
    else:
        to_eye_ = np.broadcast_to(-camera.forward, p.shape)
    return p, to_eye_ / np.linalg.norm(to_eye_, axis=-1, keepdims=True)


def lit_plane_closed_form(p, v, lights, specular, ks=PLANE_KS):
    """One channel of the lit plane's intensity at points ``p`` with view vectors ``v``."""
    return illumination(p, (0.0, 1.0, 0.0), v, PLANE_KA, PLANE_KD, ks, PLANE_SHININESS,
                        PLANE_IA, *_dict_lights(lights), blinn=specular != "phong")[..., 0]


# --------------------------------------------------------------------------- cameras
def pixel_ortho(width: int, height: int, eye_z: float = 10.0, near: float = 0.5,
                far: float = 100.0) -> CameraModel:
    """Orthographic camera where world (x, y) = raster (X - W/2, H/2 - Y), exactly.

    Looks down -z from (0, 0, eye_z); one world unit is one pixel. With power-of-two
    sizes every step of the projection is exact in float64.
    """
    return CameraModel(kind="orthographic", eye=np.array([0.0, 0.0, eye_z]),
                       forward=np.array([0.0, 0.0, -1.0]), right=np.array([1.0, 0.0, 0.0]),
                       up=np.array([0.0, 1.0, 0.0]), width=width, height=height,
                       half_width=width / 2.0, half_height=height / 2.0, near=near, far=far)


def look_at(origin, target, up=(0.0, 1.0, 0.0), fov=60.0, width=64, height=64, near=0.1,
            far=100.0, kind="perspective", ortho_height=2.0) -> CameraModel:
    """A CameraModel like ``camera_from_config`` (fov in degrees along y)."""
    eye = np.asarray(origin, np.float64)
    fwd = np.asarray(target, np.float64) - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    upv = np.cross(right, fwd)
    aspect = width / height
    if kind == "perspective":
        hh = math.tan(math.radians(fov) / 2.0)
    else:
        hh = ortho_height / 2.0
    return CameraModel(kind=kind, eye=eye, forward=fwd, right=right, up=upv, width=width,
                       height=height, half_width=hh * aspect, half_height=hh, near=near,
                       far=far)


def _config_camera(size, **cam):
    """``camera_from_config`` of a square image from camera fields (near 0.1, far 100)."""
    return camera_from_config(types.SimpleNamespace(near=0.1, far=100.0, **cam), size, size)


def ortho_down(size=16, height=2.0):
    """Orthographic camera 5 above the origin looking straight down; image up = -z."""
    return _config_camera(size, type="orthographic", origin=(0.0, 5.0, 0.0),
                          target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), height=height)


def ortho_up(size=16, height=2.0):
    """Orthographic camera 5 below the origin looking straight up."""
    return _config_camera(size, type="orthographic", origin=(0.0, -5.0, 0.0),
                          target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), height=height)


def perspective_view(origin=(0.4, 2.5, 0.7), target=(0.0, 0.0, 0.0), size=24, fov=50.0):
    """Perspective camera at ``origin`` looking at ``target`` (up +y, or -z from above)."""
    return _config_camera(size, type="perspective", origin=origin, target=target,
                          up=(0.0, 1.0, 0.0) if abs(origin[0]) + abs(origin[2]) > 0
                          else (0.0, 0.0, -1.0), fov=fov, fov_axis="y")


# --------------------------------------------------------------------------- rays, oracles
def sample_rays(camera: CameraModel, offsets=((0.5, 0.5),), unit=False):
    """Rays through every sample: origins and directions (H, W, S, 3); directions have
    dir.forward = 1, or unit length with ``unit``."""
    offsets = np.asarray(offsets, np.float64)
    h, w = camera.height, camera.width
    jj, ii = np.meshgrid(np.arange(w), np.arange(h))
    px = jj[..., None] + offsets[:, 0]
    py = ii[..., None] + offsets[:, 1]
    nx = 2.0 * px / w - 1.0
    ny = 1.0 - 2.0 * py / h
    sx = (nx * camera.half_width)[..., None]
    sy = (ny * camera.half_height)[..., None]
    if camera.perspective:
        d = camera.forward + sx * camera.right + sy * camera.up
        o = np.broadcast_to(camera.eye, d.shape)
    else:
        o = camera.eye + sx * camera.right + sy * camera.up
        d = np.broadcast_to(camera.forward, o.shape)
    if unit:
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.ascontiguousarray(o), np.ascontiguousarray(d)


def pixel_rays(camera):
    """Origins and unit directions (H, W, 3) of the pixel-centre rays of ``camera``."""
    o, d = sample_rays(camera, unit=True)
    return o[:, :, 0], d[:, :, 0]


def ray_plane(o, d, point, normal):
    """Hit points and ray parameters of rays (..., 3) with the plane (point, normal)."""
    n = np.asarray(normal, float)
    t = ((np.asarray(point, float) - o) @ n) / (d @ n)
    return o + t[..., None] * d, t


def plane_hits(camera, point, normal, half=None, center=None, axes=None):
    """Hit points (H, W, 3) and mask (H, W) of pixel-centre rays with the plane (point, normal).

    ``half``/``center``/``axes``: optionally limit to the rectangle center + a*axes[0] +
    b*axes[1], |a|, |b| <= half (axes unit).
    """
    p, t = ray_plane(*pixel_rays(camera), point, normal)
    mask = t > 0
    if half is not None:
        rel = p - np.asarray(center, float)
        for ax in axes:
            mask &= np.abs(rel @ np.asarray(ax, float)) <= half
    return p, mask


def ground_hits(camera, samples=1, y=0.0):
    """Where each sample ray meets the plane y = const, analytically: (H, W, S, 3)."""
    o, d = sample_rays(camera, sample_offsets(samples), unit=True)
    return ray_plane(o, d, (0.0, y, 0.0), (0.0, 1.0, 0.0))[0]


def to_eye(camera, points):
    """Unit view vectors from points (..., 3) towards the eye."""
    points = np.asarray(points, np.float64)
    if camera.perspective:
        v = camera.eye - points
        return v / np.linalg.norm(v, axis=-1, keepdims=True)
    return np.broadcast_to(-camera.forward, points.shape)


def _triangle_hits(o, d, p0, p1, p2):
    """Moller-Trumbore of rays (n, 3) against one triangle: determinant, barycentrics
    (b1, b2) and ray parameter (zero where the determinant is zero)."""
    e1, e2 = p1 - p0, p2 - p0
    pv = np.cross(d, e2)
    det = pv @ e1
    ok = np.abs(det) > tol.tiny
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tv = o - p0
    u = np.einsum("ij,ij->i", tv, pv) * inv
    qv = np.cross(tv, e1)
    w = np.einsum("ij,ij->i", qv, d) * inv
    return det, u, w, (qv @ e2) * inv


def raycast(geometry: Geometry, camera: CameraModel, offsets=((0.5, 0.5),)):
    """Nearest hit per sample, brute force over all triangles (numpy, Moller-Trumbore).

    Only hits with depth in [near, far] count (the view volume's depth range).

    Returns
    -------
    prim : (H, W, S) int
        -1 where nothing is hit.
    depth : (H, W, S) float64
        Depth along forward (inf for none).
    bary : (H, W, S, 2) float64
        (b1, b2) of the hit.
    margin : (H, W, S) float64
        min(b0, b1, b2) of the hit triangle (how far inside; for tie-tolerant comparison),
        and for misses the largest min-barycentric over triangles hit in depth range
        (negative: how far outside).
    """
    o, d = sample_rays(camera, offsets)
    shp = o.shape[:-1]
    o = o.reshape(-1, 3)
    d = d.reshape(-1, 3)
    n = len(o)
    best_t = np.full(n, np.inf)
    prim = np.full(n, -1)
    bary = np.zeros((n, 2))
    margin = np.full(n, -np.inf)
    v = geometry.vertices
    for f, (a, b, c) in enumerate(geometry.faces):
        det, u, w, t = _triangle_hits(o, d, v[a], v[b], v[c])
        depth = t * (d @ camera.forward)
        inrange = (np.abs(det) > tol.tiny) & (depth >= camera.near) & (depth <= camera.far)
        m = np.minimum(np.minimum(u, w), 1.0 - u - w)
        margin = np.where(inrange & (prim < 0), np.maximum(margin, m), margin)
        hit = inrange & (m >= 0) & (t < best_t)
        best_t = np.where(hit, t, best_t)
        prim = np.where(hit, f, prim)
        bary[hit, 0] = u[hit]
        bary[hit, 1] = w[hit]
        margin = np.where(hit, m, margin)
    depth = np.where(prim >= 0, best_t * (d @ camera.forward), np.inf)
    return (prim.reshape(shp), depth.reshape(shp), bary.reshape(shp + (2,)),
            margin.reshape(shp))


def fragments(geom, camera, samples=1) -> FragmentBuffer:
    """A FragmentBuffer by brute-force ray casting of every sample against every face
    (unit rays, any hit in front of the eye, shared edges hit within ``tol.inside``)."""
    o, d = sample_rays(camera, sample_offsets(samples), unit=True)
    shape = o.shape[:3]
    of, df = o.reshape(-1, 3), d.reshape(-1, 3)
    prim = np.full(of.shape[0], -1, np.int32)
    best = np.full(of.shape[0], np.inf)
    bary = np.zeros((of.shape[0], 2))
    eps = tol.inside
    for fi, tri in enumerate(geom.faces):
        det, b1, b2, t = _triangle_hits(of, df, *geom.vertices[tri])
        hit = ((np.abs(det) > tol.parallel) & (b1 >= -eps) & (b2 >= -eps)
               & (b1 + b2 <= 1 + eps) & (t > 0) & (t < best))
        prim[hit] = fi
        best[hit] = t[hit]
        bary[hit, 0] = b1[hit]
        bary[hit, 1] = b2[hit]
    prim, best, bary = prim.reshape(shape), best.reshape(shape), bary.reshape(shape + (2,))
    depth = np.where(prim >= 0, np.einsum("...k,k", o - camera.eye, camera.forward)
                     + best * (d @ camera.forward), np.inf)
    return FragmentBuffer(prim=prim, depth=depth.astype(np.float32),
                          bary=bary.astype(np.float32), offsets=sample_offsets(samples))


def point_in_triangles_count(points, tris2d):
    """Reference coverage count of (n, 2) points by (m, 3, 2) triangles with the
    perturbation model of the top-left rule: p counts as inside when p + (e, e * eta)
    is strictly inside, for infinitesimal e > 0 and 0 < eta << 1: a point on an edge counts
    when the edge's direction (inside on the left of the positive orientation) has
    dy < 0, or dy == 0 and dx > 0. Exact for inputs where float arithmetic is exact
    (small dyadic coordinates)."""
    pts = np.asarray(points, np.float64)
    cnt = np.zeros(len(pts), np.int64)
    for tri in np.asarray(tris2d, np.float64):
        area = ((tri[1, 0] - tri[0, 0]) * (tri[2, 1] - tri[0, 1])
                - (tri[1, 1] - tri[0, 1]) * (tri[2, 0] - tri[0, 0]))
        if area == 0:
            continue
        if area < 0:
            tri = tri[[0, 2, 1]]
        inside = np.ones(len(pts), bool)
        for k in range(3):
            a, b = tri[k], tri[(k + 1) % 3]
            dx, dy = b[0] - a[0], b[1] - a[1]
            e = dx * (pts[:, 1] - a[1]) - dy * (pts[:, 0] - a[0])
            # derivative of e along (1, eta): dx * eta - dy
            tie_in = (dy < 0) or (dy == 0 and dx > 0)
            inside &= (e > 0) | ((e == 0) & tie_in)
        cnt += inside
    return cnt


# --------------------------------------------------------------------------- closed forms
def make_materials(ka=(0.2, 0.3, 0.4), kd=(0.6, 0.5, 0.4), ks=(0.5, 0.4, 0.3),
                   shininess=16.0) -> MaterialTable:
    """A MaterialTable of one material per row of ka, kd, ks (names m0, m1, ...)."""
    ka, kd, ks = (np.atleast_2d(np.asarray(x, np.float64)) for x in (ka, kd, ks))
    sh = np.atleast_1d(np.asarray(shininess, np.float64))
    return MaterialTable(ka=ka, kd=kd, ks=ks, shininess=sh, opacity=np.ones(len(sh)),
                         names=tuple(f"m{i}" for i in range(len(sh))))


def make_lights(ambient=(0.1, 0.1, 0.1), points=(), dirs=()) -> LightTable:
    """points: (position, intensity[, attenuation[, emitter normal]]); dirs: (dir, I)."""
    pp, pi, pa, pn = [], [], [], []
    for p in points:
        pp.append(p[0])
        pi.append(p[1])
        pa.append(p[2] if len(p) > 2 else (0.0, 0.0, 1.0))
        pn.append(p[3] if len(p) > 3 else (0.0, 0.0, 0.0))
    dd = [np.asarray(d[0], float) / np.linalg.norm(d[0]) for d in dirs]
    di = [d[1] for d in dirs]

    def arr(x):
        return np.asarray(x, np.float64).reshape(-1, 3)

    return LightTable(ambient=np.asarray(ambient, np.float64), point_position=arr(pp),
                      point_intensity=arr(pi), point_attenuation=arr(pa),
                      point_normal=arr(pn), dir_direction=arr(dd), dir_intensity=arr(di))


def illumination(P, N, V, ka, kd, ks, shininess, ambient, points=(), dirs=(), blinn=False):
    """The course's model at points P (..., 3) with unit N, V, straight from the formulas:
    I = Ia ka + sum fatt IL (kd N.L + ks spec), spec = max(R.V, 0)^n (or max(N.H, 0)^n with
    ``blinn``; 0^0 = 1), no light where N.L <= 0.

    ``points``: (position, intensity, attenuation (a0, a1, a2), emitter normal or None;
    a non-zero one weighs by the emitter's cosine); ``dirs``: (direction of travel,
    intensity).
    """
    P = np.asarray(P, np.float64)
    N = np.broadcast_to(np.asarray(N, np.float64), P.shape)
    V = np.broadcast_to(np.asarray(V, np.float64), P.shape)
    out = np.broadcast_to(np.asarray(ambient, np.float64) * ka, P.shape).copy()

    def add(L, IL, w):
        ndl = np.sum(N * L, axis=-1)
        if blinn:
            H = L + V
            H = H / np.linalg.norm(H, axis=-1, keepdims=True)
            c = np.sum(N * H, axis=-1)
        else:
            R = 2.0 * ndl[..., None] * N - L
            c = np.sum(R * V, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            spec = np.maximum(c, 0.0) ** shininess  # numpy: 0.0 ** 0.0 == 1.0
        spec = np.where(ndl > 0, spec, 0.0)
        diff = np.maximum(ndl, 0.0)
        return w[..., None] * IL * (kd * diff[..., None] + ks * spec[..., None])

    for pos, IL, att, ne in points:
        Lv = pos - P
        d = np.linalg.norm(Lv, axis=-1)
        L = Lv / d[..., None]
        w = 1.0 / (att[0] + att[1] * d + att[2] * d * d)
        if ne is not None and np.any(ne != 0):
            w = w * np.maximum(0.0, np.sum(ne * (P - pos), axis=-1) / d)
        out += add(L, np.asarray(IL, np.float64), w)
    for dr, IL in dirs:
        dr = np.asarray(dr, np.float64)
        L = np.broadcast_to(-dr / np.linalg.norm(dr), P.shape)
        out += add(L, np.asarray(IL, np.float64), np.ones(P.shape[:-1]))
    return out


def closed_form(P, N, V, mats, lts, m=0, blinn=False):
    """:func:`illumination` with material ``m`` of a MaterialTable and a LightTable."""
    return illumination(P, N, V, mats.ka[m], mats.kd[m], mats.ks[m], mats.shininess[m],
                        lts.ambient,
                        zip(lts.point_position, lts.point_intensity, lts.point_attenuation,
                            lts.point_normal),
                        zip(lts.dir_direction, lts.dir_intensity), blinn)


def _dict_lights(lights):
    """(points, dirs) for :func:`illumination` from scene-file point / directional lights."""
    points = [(np.asarray(li["position"], float), li["intensity"],
               li.get("attenuation", (0, 0, 1)), None)
              for li in lights if li["type"] == "point"]
    dirs = [(li["direction"], li["intensity"]) for li in lights if li["type"] != "point"]
    return points, dirs


def textbook(p, n, eye_or_forward, kd, ks, shin, lights, perspective=True, specular="phong",
             ia=(0, 0, 0), ka=(0, 0, 0), geo_normal=None):
    """I = Ia Ka + sum fatt IL (kd N.L + ks spec) for points p (..., 3), shading normal n
    ((3,) or (..., 3)); the two-sided flip is decided by ``geo_normal`` (default n).

    ``lights``: dicts as in the scene format (point with attenuation, directional).
    """
    n = np.broadcast_to(np.asarray(n, float), p.shape)
    geo_n = n if geo_normal is None else np.broadcast_to(np.asarray(geo_normal, float), p.shape)
    if perspective:
        v = np.asarray(eye_or_forward, float) - p
    else:
        v = -np.broadcast_to(np.asarray(eye_or_forward, float), p.shape)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    n = np.where(np.sum(geo_n * v, -1, keepdims=True) < 0, -n, n)  # two-sided, per face
    return illumination(p, n, v, np.asarray(ka, float), np.asarray(kd, float),
                        np.asarray(ks, float), shin, np.asarray(ia, float),
                        *_dict_lights(lights), blinn=specular != "phong")


def rel_err(a, b):
    """Largest relative difference of a from b (absolute where |b| < ``tol.rel_floor``)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), tol.rel_floor))


def random_triangles(seed, n) -> Geometry:
    """``n`` random triangles around the view axis, some crossing the near plane."""
    rng = np.random.default_rng(seed)
    c = rng.uniform([-2, -2, -6], [2, 2, 1.5], (n, 1, 3))
    v = c + rng.normal(0, 1.2, (n, 3, 3))
    return mesh(v.reshape(-1, 3), np.arange(3 * n).reshape(n, 3))


def random_cubes(seed, n) -> Geometry:
    """``n`` randomly sized, rotated and placed cubes (they may cut through each other)."""
    rng = np.random.default_rng(seed)
    cubes = []
    for _ in range(n):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        size = rng.uniform(0.3, 1.2, 3)
        cubes.append(cube(rng.uniform([-2, -2, -5], [2, 2, 0]), size, q, interleaved=False))
    return mesh(*stack(*cubes))


def cyclic_bars() -> Geometry:
    """Three bars each over the next and under the one before: no depth order exists."""
    bars = []
    for k in range(3):
        a = 2 * np.pi * k / 3
        rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        v = np.array([[-1.6, -0.25, 0.3], [1.6, -0.25, -0.3], [1.6, 0.25, -0.3],
                      [-1.6, 0.25, 0.3]]) @ rot.T + rot @ [0, 0.5, 0]
        bars.append((v, np.array([[0, 1, 2], [0, 2, 3]])))
    return mesh(*stack(*bars))


#: A square pyramid as OBJ text: a quad base (one polygon of two triangles) and four sides.
PYRAMID_OBJ = """v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0.5 0.5 1
f 1 4 3 2
f 1 2 5
f 2 3 5
f 3 4 5
f 4 1 5
"""


# ---------------------------------------------------------------- a lamp over a floor
#: A 1 x 0.5 emissive panel at height LAMP_H, wound to face -y (a light from_object), an
#: 8 x 8 floor, a box between them, a camera below the lamp looking at the floor, and the
#: area light taken from the lamp (materials ``glow`` and ``m`` are the test's own).
LAMP_H = 2.0
LAMP = {"name": "lamp", "material": "glow",
        "shape": {"type": "polygons", "faces": [[0, 1, 2, 3]],
                  "vertices": [[-0.5, LAMP_H, -0.25], [0.5, LAMP_H, -0.25],
                               [0.5, LAMP_H, 0.25], [-0.5, LAMP_H, 0.25]]}}
LAMP_FLOOR = {"name": "floor", "shape": {"type": "plane", "size": [8, 8]}, "material": "m"}
#: From the floor's origin it hides the whole lamp.
LAMP_BOX = {"name": "box", "shape": {"type": "cube"}, "material": "m",
            "transform": {"scale": 0.3, "translate": [0, 1.0, 0]}}
LAMP_CAMERA = {"origin": [0.3, 1.2, 3.5], "target": [0.0, 0.0, 0.2], "fov": 55}
LAMP_LIGHT = {"type": "area", "from_object": "lamp", "samples": 16}
